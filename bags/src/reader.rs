//! Reading bags: a rosbag2 folder (its `metadata.yaml` names the files) or a single
//! `.mcap` file, ours or written by rosbag2 or `rosbags`, streamed record by record
//! so that memory stays flat whatever the bag's size.

use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::op;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::error::BagError;
use crate::metadata::{self, ForeignMetadata};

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
    let mut state = FileState {
        path,
        schemas: HashMap::new(),
        channels: HashMap::new(),
        offset: 0,
        scratch: Vec::new(),
    };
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

struct FileState<'p> {
    path: &'p Path,
    schemas: HashMap<u16, (String, String, String)>,
    channels: HashMap<u16, Arc<ChannelInfo>>,
    offset: u64,
    scratch: Vec<u8>,
}

impl FileState<'_> {
    fn malformed(&self, what: &str) -> BagError {
        BagError::NotABag {
            path: self.path.into(),
            problem: format!("{what} near byte {} is malformed", self.offset),
        }
    }

    /// Opens a Chunk record: decompresses it (zstd or none), checks its CRC, and
    /// walks the records inside.
    fn chunk(
        &mut self,
        data: &[u8],
        visit: &mut impl FnMut(&MessageRef) -> Result<(), BagError>,
        count: &mut u64,
    ) -> Result<(), BagError> {
        let mut c = Cursor { rest: data };
        let header = (|| {
            let _start = c.u64()?;
            let _end = c.u64()?;
            let size = c.u64()?;
            let crc = c.u32()?;
            let compression = c.string()?;
            let len = c.u64()?;
            let records = c.take(usize::try_from(len).ok()?)?;
            Some((size, crc, compression, records))
        })();
        let Some((size, crc, compression, records)) = header else {
            return Err(self.malformed("a chunk"));
        };
        let size = usize::try_from(size)
            .ok()
            .filter(|&s| s <= MAX_RECORD)
            .ok_or_else(|| self.malformed("a chunk's size"))?;
        let mut scratch = std::mem::take(&mut self.scratch);
        let body: &[u8] = match compression.as_str() {
            "" => records,
            "zstd" => {
                scratch.clear();
                scratch.resize(size, 0);
                let n = zstd::bulk::decompress_to_buffer(records, &mut scratch[..])
                    .map_err(|_| self.malformed("a zstd chunk"))?;
                scratch.truncate(n);
                &scratch
            }
            other => {
                return Err(BagError::NotABag {
                    path: self.path.into(),
                    problem: format!(
                        "a chunk near byte {} is compressed with `{other}`; swarmtwin reads zstd or uncompressed chunks (recompress with `mcap convert`)",
                        self.offset
                    ),
                });
            }
        };
        if body.len() != size {
            return Err(self.malformed("a chunk (its size field disagrees with its content)"));
        }
        if crc != 0 && crc32fast::hash(body) != crc {
            return Err(BagError::NotABag {
                path: self.path.into(),
                problem: format!(
                    "a chunk near byte {} fails its CRC: the file is damaged",
                    self.offset
                ),
            });
        }
        let mut inner = Cursor { rest: body };
        let result = (|| {
            while !inner.rest.is_empty() {
                let (opcode, len) = match (inner.take(1), inner.u64()) {
                    (Some(op), Some(len)) => (op[0], len),
                    _ => return Err(self.malformed("a record inside a chunk")),
                };
                let Some(record) = usize::try_from(len).ok().and_then(|l| inner.take(l)) else {
                    return Err(self.malformed("a record inside a chunk"));
                };
                self.record(opcode, record, visit, count)?;
            }
            Ok(())
        })();
        self.scratch = scratch;
        result
    }

    fn record(
        &mut self,
        opcode: u8,
        data: &[u8],
        visit: &mut impl FnMut(&MessageRef) -> Result<(), BagError>,
        count: &mut u64,
    ) -> Result<(), BagError> {
        match opcode {
            op::MESSAGE => {
                let Some((channel_id, log, publish, payload)) = split_message(data) else {
                    return Err(self.malformed("a message record"));
                };
                let Some(channel) = self.channels.get(&channel_id) else {
                    return Err(BagError::NotABag {
                        path: self.path.into(),
                        problem: format!(
                            "a message near byte {} names channel {channel_id}, which was never declared",
                            self.offset
                        ),
                    });
                };
                *count += 1;
                visit(&MessageRef {
                    channel,
                    log_time_ns: log,
                    publish_time_ns: publish,
                    data: payload,
                    file: self.path,
                })
            }
            op::SCHEMA => {
                let (id, name, encoding, text) =
                    parse_schema(data).ok_or_else(|| self.malformed("a schema record"))?;
                self.schemas.insert(id, (name, encoding, text));
                Ok(())
            }
            op::CHANNEL => {
                let ch = parse_channel(data).ok_or_else(|| self.malformed("a channel record"))?;
                let (type_name, schema_encoding, schema) =
                    self.schemas.get(&ch.schema_id).cloned().unwrap_or_default();
                self.channels.insert(
                    ch.id,
                    Arc::new(ChannelInfo {
                        topic: ch.topic,
                        type_name,
                        encoding: ch.message_encoding,
                        schema_encoding,
                        offered_qos: ch.offered_qos,
                        schema,
                        type_hash: ch.type_hash,
                    }),
                );
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// A bounds-checked reader over a record's bytes: every length read from the
/// file is checked against what is there before anything is allocated.
struct Cursor<'a> {
    rest: &'a [u8],
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let (head, tail) = self.rest.split_at_checked(n)?;
        self.rest = tail;
        Some(head)
    }
    fn u16(&mut self) -> Option<u16> {
        Some(u16::from_le_bytes(self.take(2)?.try_into().ok()?))
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn string(&mut self) -> Option<String> {
        let len = self.u32()? as usize;
        String::from_utf8(self.take(len)?.to_vec()).ok()
    }
}

/// A Schema record's id, name and encoding (its data is not needed to read).
fn parse_schema(data: &[u8]) -> Option<(u16, String, String, String)> {
    let mut c = Cursor { rest: data };
    let (id, name, encoding) = (c.u16()?, c.string()?, c.string()?);
    let len = c.u32()? as usize;
    let text = String::from_utf8_lossy(c.take(len)?).into_owned();
    Some((id, name, encoding, text))
}

struct RawChannel {
    id: u16,
    schema_id: u16,
    topic: String,
    message_encoding: String,
    offered_qos: String,
    type_hash: String,
}

/// A Channel record, with its `offered_qos_profiles` metadata entry.
fn parse_channel(data: &[u8]) -> Option<RawChannel> {
    let mut c = Cursor { rest: data };
    let id = c.u16()?;
    let schema_id = c.u16()?;
    let topic = c.string()?;
    let message_encoding = c.string()?;
    let map_len = c.u32()? as usize;
    let mut map = Cursor {
        rest: c.take(map_len)?,
    };
    let mut offered_qos = String::new();
    let mut type_hash = String::new();
    while !map.rest.is_empty() {
        let key = map.string()?;
        let value = map.string()?;
        match key.as_str() {
            "offered_qos_profiles" => offered_qos = value,
            "topic_type_hash" => type_hash = value,
            _ => {}
        }
    }
    Some(RawChannel {
        id,
        schema_id,
        topic,
        message_encoding,
        offered_qos,
        type_hash,
    })
}

/// Splits a Message record into (channel id, log time, publish time, payload).
fn split_message(data: &[u8]) -> Option<(u16, u64, u64, &[u8])> {
    let (head, payload) = data.split_at_checked(2 + 4 + 8 + 8)?;
    let channel = u16::from_le_bytes([head[0], head[1]]);
    let log = u64::from_le_bytes(head[6..14].try_into().ok()?);
    let publish = u64::from_le_bytes(head[14..22].try_into().ok()?);
    Some((channel, log, publish, payload))
}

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
