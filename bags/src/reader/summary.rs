//! Totalling a bag: messages per topic, time span and size, as `bag info`
//! shows them.

use std::collections::HashMap;
use std::path::PathBuf;

use super::{Bag, Damage};
use crate::error::BagError;

/// Per-topic totals of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicSummary {
    /// Topic.
    pub topic: String,
    /// ROS type.
    pub type_name: String,
    /// Message encoding.
    pub encoding: String,
    /// Messages.
    pub count: u64,
}

/// What `bag info` shows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagSummary {
    /// Files.
    pub files: Vec<PathBuf>,
    /// Bytes on disk.
    pub size_bytes: u64,
    /// Messages.
    pub messages: u64,
    /// First log time, ns.
    pub start_ns: Option<u64>,
    /// Last log time, ns.
    pub end_ns: Option<u64>,
    /// Topics, sorted by name.
    pub topics: Vec<TopicSummary>,
}

impl Bag {
    /// Reads the whole bag and totals it.
    pub fn summary(&self) -> Result<BagSummary, BagError> {
        let mut topics: HashMap<(String, String), (String, u64)> = HashMap::new();
        let (mut start, mut end): (Option<u64>, Option<u64>) = (None, None);
        let report = self.read(Damage::Refuse, |m| {
            let entry = topics
                .entry((m.channel.topic.clone(), m.channel.type_name.clone()))
                .or_insert_with(|| (m.channel.encoding.clone(), 0));
            entry.1 += 1;
            start = Some(start.map_or(m.log_time_ns, |s| s.min(m.log_time_ns)));
            end = Some(end.map_or(m.log_time_ns, |e| e.max(m.log_time_ns)));
            Ok(())
        })?;
        let mut topics: Vec<TopicSummary> = topics
            .into_iter()
            .map(|((topic, type_name), (encoding, count))| TopicSummary {
                topic,
                type_name,
                encoding,
                count,
            })
            .collect();
        topics.sort_by(|a, b| a.topic.cmp(&b.topic).then(a.type_name.cmp(&b.type_name)));
        let size_bytes = self
            .files
            .iter()
            .filter_map(|f| std::fs::metadata(f).ok())
            .map(|m| m.len())
            .sum();
        Ok(BagSummary {
            files: self.files.clone(),
            size_bytes,
            messages: report.messages,
            start_ns: start,
            end_ns: end,
            topics,
        })
    }
}
