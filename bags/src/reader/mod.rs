//! Reading bags: a rosbag2 folder (its `metadata.yaml` names the files) or a single
//! `.mcap` file, ours or written by rosbag2 or `rosbags`, streamed record by record
//! so that memory stays flat whatever the bag's size.
//!
//! `records` walks the records of one file (chunks, schemas, channels,
//! messages), every length checked; `summary` totals a bag for `bag info`.

mod records;
mod summary;

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::op;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

pub use summary::{BagSummary, TopicSummary};

use crate::error::BagError;
use crate::metadata::{self, ForeignMetadata};
use records::FileState;

/// A channel (topic) of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// Topic name.
    pub topic: String,
    /// ROS type (the schema name), e.g. `geometry_msgs/msg/PoseStamped`.
    pub type_name: String,
    /// Message encoding (`cdr`).
    pub encoding: String,
    /// Schema encoding (`ros2msg`).
    pub schema_encoding: String,
    /// The `offered_qos_profiles` channel metadata, as written.
    pub offered_qos: String,
    /// The schema text (`ros2msg`).
    pub schema: String,
    /// The `topic_type_hash` channel metadata (empty when absent).
    pub type_hash: String,
}

/// One message, borrowed from the reader's buffers.
#[derive(Debug, Clone, Copy)]
pub struct MessageRef<'a> {
    /// Its channel.
    pub channel: &'a Arc<ChannelInfo>,
    /// When it was recorded, ns since the epoch.
    pub log_time_ns: u64,
    /// When it was published, ns since the epoch.
    pub publish_time_ns: u64,
    /// The CDR payload.
    pub data: &'a [u8],
    /// The file it came from.
    pub file: &'a Path,
}

/// An opened bag: the files to read, in order.
#[derive(Debug, Clone)]
pub struct Bag {
    /// What was opened.
    pub path: PathBuf,
    /// The `.mcap` files, in order.
    pub files: Vec<PathBuf>,
    /// `metadata.yaml`'s essentials, when the bag has one.
    pub metadata: Option<ForeignMetadata>,
}

/// How to treat a damaged file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Damage {
    /// Any damage is an error.
    #[default]
    Refuse,
    /// Read every intact record up to the damage (a truncated file after a crash),
    /// then stop that file and report it.
    ReadUpTo,
}

/// What a read found, beyond the messages.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadReport {
    /// Messages delivered.
    pub messages: u64,
    /// Files that ended early (only with [`Damage::ReadUpTo`]), with the error.
    pub damaged: Vec<(PathBuf, String)>,
}

fn is_mcap(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "mcap")
}

/// The `.mcap` files directly inside `dir`, in split order (`NAME_2.mcap` before
/// `NAME_10.mcap`), whatever `metadata.yaml` lists.
pub fn mcap_files_in(dir: &Path) -> Result<Vec<PathBuf>, BagError> {
    let path = dir;
    let mut files: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(|e| BagError::io(path, "listing the bag folder", e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| is_mcap(p))
        .collect();
    // NAME_2.mcap before NAME_10.mcap.
    files.sort_by_key(|p| {
        let stem = p
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("")
            .to_string();
        let split = stem.rfind('_').map_or(stem.len(), |i| i + 1);
        let index: u64 = stem[split..].parse().unwrap_or(u64::MAX);
        (stem[..split].to_string(), index, stem)
    });
    Ok(files)
}

impl Bag {
    /// Opens a bag folder or a single `.mcap` file.
    pub fn open(path: &Path) -> Result<Self, BagError> {
        if !path.exists() {
            return Err(BagError::NotABag {
                path: path.into(),
                problem: "no such file or folder".into(),
            });
        }
        if path.is_file() {
            if !is_mcap(path) {
                return Err(BagError::NotABag {
                    path: path.into(),
                    problem: "not a .mcap file or a rosbag2 folder".into(),
                });
            }
            return Ok(Self {
                path: path.into(),
                files: vec![path.into()],
                metadata: None,
            });
        }
        let meta_path = path.join(metadata::FILE_NAME);
        if meta_path.exists() {
            let meta = metadata::read_foreign(&meta_path)?;
            if meta.storage_identifier != "mcap" {
                return Err(BagError::NotABag {
                    path: path.into(),
                    problem: format!(
                        "a `{}` bag; swarmtwin reads MCAP bags (convert it with `ros2 bag convert`)",
                        meta.storage_identifier
                    ),
                });
            }
            let mut files = Vec::new();
            for rel in &meta.relative_file_paths {
                let file = path.join(rel);
                if !file.is_file() {
                    return Err(BagError::Metadata {
                        path: meta_path,
                        problem: format!("it lists `{rel}`, which is not in the folder"),
                    });
                }
                files.push(file);
            }
            return Ok(Self {
                path: path.into(),
                files,
                metadata: Some(meta),
            });
        }
        let files = mcap_files_in(path)?;
        if files.is_empty() {
            return Err(BagError::NotABag {
                path: path.into(),
                problem: "holds neither metadata.yaml nor any .mcap file".into(),
            });
        }
        Ok(Self {
            path: path.into(),
            files,
            metadata: None,
        })
    }

    /// Streams every message of every file, in file order, to `visit`.
    pub fn read(
        &self,
        damage: Damage,
        mut visit: impl FnMut(&MessageRef) -> Result<(), BagError>,
    ) -> Result<ReadReport, BagError> {
        let mut report = ReadReport::default();
        for file in &self.files {
            match read_file(file, &mut visit, &mut report.messages) {
                Ok(()) => {}
                Err(e @ (BagError::Mcap { .. } | BagError::Io { .. }))
                    if damage == Damage::ReadUpTo =>
                {
                    report.damaged.push((file.clone(), e.to_string()));
                }
                Err(e) => return Err(e),
            }
        }
        Ok(report)
    }
}

fn read_file(
    path: &Path,
    visit: &mut impl FnMut(&MessageRef) -> Result<(), BagError>,
    count: &mut u64,
) -> Result<(), BagError> {
    let file = File::open(path).map_err(|e| BagError::io(path, "opening a bag file", e))?;
    read_stream(file, path, visit, count)
}

/// Streams the messages of one MCAP file from any byte source; `path` names it
/// in errors. (Also what the fuzz target drives.)
pub fn read_stream(
    mut file: impl Read,
    path: &Path,
    visit: &mut impl FnMut(&MessageRef) -> Result<(), BagError>,
    count: &mut u64,
) -> Result<(), BagError> {
    // The mcap crate frames the file's top-level records (magic, lengths, the data
    // section CRC); chunks we open ourselves, with every length checked, because its
    // chunk walker can be driven into arithmetic overflow by a malformed file.
    let options = LinearReaderOptions::default()
        .with_emit_chunks(true)
        .with_validate_data_section_crc(true)
        // Far above any real chunk (rosbag2 writes 768 KiB, we 1 MiB), far below
        // what a corrupt length field could make us allocate.
        .with_record_length_limit(MAX_RECORD);
    let mut reader = LinearReader::new_with_options(options);
    let mut state = FileState::new(path);
    while let Some(event) = reader.next_event() {
        let event = event.map_err(|source| BagError::Mcap {
            path: path.into(),
            offset: Some(state.offset),
            source,
        })?;
        match event {
            LinearReadEvent::ReadRequest(need) => {
                let buf = reader.insert(need);
                let got = file
                    .read(buf)
                    .map_err(|e| BagError::io(path, "reading a bag file", e))?;
                state.offset += got as u64;
                reader.notify_read(got);
            }
            LinearReadEvent::Record { opcode, data } => {
                if opcode == op::CHUNK {
                    state.chunk(data, visit, count)?;
                } else {
                    state.record(opcode, data, visit, count)?;
                }
            }
        }
    }
    Ok(())
}

/// Records longer than this are refused.
const MAX_RECORD: usize = 256 << 20;
