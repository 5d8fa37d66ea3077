//! One error type for bags: what went wrong, in which file, and what to do.

use std::path::PathBuf;

/// A bag that cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// A file or folder could not be read or written.
    #[error("{path}: {action}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What we were doing.
        action: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP layer refused a file (bad magic, CRC, truncation, ...).
    #[error("{path}: not a readable MCAP file{at} (a recording cut short reads so: `swarmtwin bag recover` saves its intact records)", at = offset.map_or(String::new(), |o| format!(" (near byte {o})")))]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Roughly where, when known.
        offset: Option<u64>,
        /// The cause.
        #[source]
        source: mcap::McapError,
    },
    /// Writing an MCAP file failed (a full disk, a vanished folder, ...).
    #[error("{path}: writing failed")]
    McapWrite {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: mcap::McapError,
    },
    /// `metadata.yaml` is missing a field or is not YAML.
    #[error("{path}: broken rosbag2 metadata: {problem}; remove it to read the .mcap files alone")]
    Metadata {
        /// The metadata file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// Not a bag at all.
    #[error("{path}: {problem}")]
    NotABag {
        /// What was given.
        path: PathBuf,
        /// Why it is not a bag.
        problem: String,
    },
    /// The bag would overwrite something already recorded.
    #[error(
        "{path} already exists; choose another output or remove it first (nothing was overwritten)"
    )]
    Exists {
        /// The existing path.
        path: PathBuf,
    },
    /// A message that cannot be encoded or decoded as its type.
    #[error("{topic}: message {index} is not a valid {type_name}: {problem}")]
    Message {
        /// Topic.
        topic: String,
        /// Index of the message on its topic.
        index: u64,
        /// ROS type.
        type_name: String,
        /// What is wrong.
        problem: String,
    },
    /// A robot topic whose messages are not of the type its name promises.
    #[error(
        "{path}: topic {topic} carries {found}, but robot poses there must be {expected}; name the robots' topics with a pattern that matches only {expected} topics"
    )]
    WrongType {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Its type in the bag.
        found: String,
        /// The type we read there.
        expected: String,
    },
    /// The writer was used wrongly (unknown topic, finished bag).
    #[error("{0}")]
    Usage(String),
}

impl BagError {
    /// An I/O error on `path` while doing `action`.
    pub fn io(path: impl Into<PathBuf>, action: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            action: action.into(),
            source,
        }
    }
}
