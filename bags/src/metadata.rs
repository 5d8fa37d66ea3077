//! `metadata.yaml`, rosbag2's description of a bag (format version 9).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::BagError;
use crate::qos::QosProfile;

/// The file name rosbag2 gives it.
pub const FILE_NAME: &str = "metadata.yaml";

/// Nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Nanoseconds {
    /// The span.
    pub nanoseconds: u64,
}

/// A point in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Since {
    /// Nanoseconds since the Unix epoch.
    pub nanoseconds_since_epoch: u64,
}

/// One topic's description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicMetadata {
    /// Topic name.
    pub name: String,
    /// ROS type, e.g. `geometry_msgs/msg/PoseStamped`.
    #[serde(rename = "type")]
    pub type_name: String,
    /// Always `cdr` here.
    pub serialization_format: String,
    /// The QoS profiles its publishers offered.
    pub offered_qos_profiles: Vec<QosProfile>,
    /// `RIHS01_...`, or empty when unknown.
    pub type_description_hash: String,
}

/// A topic and how many messages it has.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicWithCount {
    /// The topic.
    pub topic_metadata: TopicMetadata,
    /// Messages recorded on it.
    pub message_count: u64,
}

/// One `.mcap` file of the bag.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileInfo {
    /// File name, relative to the bag folder.
    pub path: String,
    /// First message's log time.
    pub starting_time: Since,
    /// Last minus first log time.
    pub duration: Nanoseconds,
    /// Messages in the file.
    pub message_count: u64,
}

/// The body of `metadata.yaml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BagInfo {
    /// Metadata format version (9).
    pub version: u32,
    /// `mcap`.
    pub storage_identifier: String,
    /// The files, in order.
    pub relative_file_paths: Vec<String>,
    /// Last minus first log time.
    pub duration: Nanoseconds,
    /// First log time.
    pub starting_time: Since,
    /// Messages in all files.
    pub message_count: u64,
    /// Every topic.
    pub topics_with_message_count: Vec<TopicWithCount>,
    /// Empty: chunks are compressed inside MCAP, not whole files.
    pub compression_format: String,
    /// Empty, as above.
    pub compression_mode: String,
    /// Per-file details.
    pub files: Vec<FileInfo>,
    /// Free-form key/values (we record the writer).
    pub custom_data: std::collections::BTreeMap<String, String>,
    /// ROS distribution the bag targets.
    pub ros_distro: String,
}

/// `metadata.yaml` as a whole.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metadata {
    /// The one top-level key.
    pub rosbag2_bagfile_information: BagInfo,
}

impl Metadata {
    /// The YAML text of `metadata.yaml`.
    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(self).unwrap_or_default()
    }
}

/// What we need from a `metadata.yaml` written by anyone (rosbag2 of any recent
/// distribution, `rosbags`, us): the file list and the topics' offered QoS, read
/// leniently because versions differ (QoS is a YAML string before version 9).
#[derive(Debug, Clone, PartialEq)]
pub struct ForeignMetadata {
    /// Format version.
    pub version: u64,
    /// Storage plugin, e.g. `mcap` or `sqlite3`.
    pub storage_identifier: String,
    /// Files, relative to the bag folder.
    pub relative_file_paths: Vec<String>,
    /// Total messages, as the metadata claims.
    pub message_count: u64,
}

/// Reads the essentials of `path` (a `metadata.yaml`).
pub fn read_foreign(path: &Path) -> Result<ForeignMetadata, BagError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| BagError::io(path, "reading the bag's metadata", e))?;
    parse_foreign(&text, path)
}

/// Parses the essentials of a `metadata.yaml` text; `path` names it in errors.
pub fn parse_foreign(text: &str, path: &Path) -> Result<ForeignMetadata, BagError> {
    let bad = |problem: String| BagError::Metadata {
        path: path.to_path_buf(),
        problem,
    };
    let doc: serde_yaml::Value =
        serde_yaml::from_str(text).map_err(|e| bad(format!("not YAML ({e})")))?;
    let info = doc
        .get("rosbag2_bagfile_information")
        .ok_or_else(|| bad("no `rosbag2_bagfile_information` key".into()))?;
    let version = info
        .get("version")
        .and_then(serde_yaml::Value::as_u64)
        .ok_or_else(|| bad("`version` is missing or not a number".into()))?;
    let storage_identifier = info
        .get("storage_identifier")
        .and_then(serde_yaml::Value::as_str)
        .ok_or_else(|| bad("`storage_identifier` is missing".into()))?
        .to_string();
    let relative_file_paths = info
        .get("relative_file_paths")
        .and_then(serde_yaml::Value::as_sequence)
        .ok_or_else(|| bad("`relative_file_paths` is missing or not a list".into()))?
        .iter()
        .map(|v| {
            v.as_str()
                .map(str::to_string)
                .ok_or_else(|| bad("`relative_file_paths` holds a non-string".into()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let message_count = info
        .get("message_count")
        .and_then(serde_yaml::Value::as_u64)
        .unwrap_or(0);
    Ok(ForeignMetadata {
        version,
        storage_identifier,
        relative_file_paths,
        message_count,
    })
}
