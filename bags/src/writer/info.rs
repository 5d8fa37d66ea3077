//! The bag's description as `metadata.yaml` and each file's `rosbag2` metadata
//! record hold it.

use std::collections::BTreeMap;

use super::BagWriter;
use crate::metadata::{BagInfo, Nanoseconds, Since, TopicMetadata, TopicWithCount};

/// The start and duration of the log times `first..=last` (0 and 0 when
/// nothing was written).
pub(super) fn span(first: Option<u64>, last: u64) -> (Since, Nanoseconds) {
    let start = first.unwrap_or(0);
    (
        Since {
            nanoseconds_since_epoch: start,
        },
        Nanoseconds {
            nanoseconds: last.saturating_sub(start),
        },
    )
}

impl BagWriter {
    /// The bag as `metadata.yaml` describes it, as it stands.
    pub(super) fn info(&self) -> BagInfo {
        let (starting_time, duration) = span(self.first_ns, self.last_ns);
        BagInfo {
            version: 9,
            storage_identifier: "mcap".into(),
            relative_file_paths: self.files.iter().map(|f| f.path.clone()).collect(),
            duration,
            starting_time,
            message_count: self.message_count(),
            topics_with_message_count: self
                .topics
                .iter()
                .map(|t| TopicWithCount {
                    topic_metadata: TopicMetadata {
                        name: t.name.clone(),
                        type_name: t.type_name.clone(),
                        serialization_format: "cdr".into(),
                        offered_qos_profiles: t.qos.clone(),
                        type_description_hash: t.type_hash.clone(),
                    },
                    message_count: t.count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            files: self.files.clone(),
            custom_data: BTreeMap::from([(
                "writer".to_string(),
                concat!("swarmtwin ", env!("CARGO_PKG_VERSION")).to_string(),
            )]),
            ros_distro: "kilted".into(),
        }
    }
}
