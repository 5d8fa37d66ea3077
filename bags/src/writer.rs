//! Writing rosbag2 bags: a folder with `metadata.yaml` and `NAME_0.mcap`,
//! `NAME_1.mcap`, ... (split by size or duration), each MCAP file with profile
//! `ros2`, `ros2msg` schemas, `cdr` messages, `offered_qos_profiles` channel
//! metadata, zstd chunks with CRCs, message indexes, statistics, a summary and a
//! `rosbag2` metadata record, as rosbag2's MCAP plugin writes them.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use mcap::records::MessageHeader;
use swarm_msgs::{RosMessage, encode_into};

use crate::error::BagError;
use crate::metadata::{
    self, BagInfo, FileInfo, Metadata, Nanoseconds, Since, TopicMetadata, TopicWithCount,
};
use crate::qos::{QosProfile, to_yaml};

/// How a bag is written.
#[derive(Debug, Clone, PartialEq)]
pub struct WriterOptions {
    /// Start a new `.mcap` file once the current one reaches this many bytes.
    pub max_bag_size_bytes: Option<u64>,
    /// Start a new `.mcap` file once the current one spans this many nanoseconds.
    pub max_bag_duration_ns: Option<u64>,
    /// Close the open chunk (and push it to the OS) once this much log time has
    /// passed since the last, so a crash loses at most that much; `None` closes
    /// chunks by size only (offline writing, where nothing can be lost).
    pub flush_every_ns: Option<u64>,
    /// Uncompressed bytes per chunk.
    pub chunk_size_bytes: u64,
    /// zstd level.
    pub zstd_level: u32,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self {
            max_bag_size_bytes: None,
            max_bag_duration_ns: None,
            flush_every_ns: Some(1_000_000_000),
            chunk_size_bytes: 1 << 20,
            zstd_level: 1,
        }
    }
}

/// A topic of the bag being written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicId(usize);

#[derive(Debug)]
struct Topic {
    name: String,
    type_name: String,
    schema: String,
    type_hash: String,
    qos: Vec<QosProfile>,
    count: u64,
}

/// A `Write + Seek` that knows how many bytes it holds.
struct Counting {
    inner: BufWriter<File>,
    position: u64,
    written: Arc<AtomicU64>,
}

impl Write for Counting {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.position += n as u64;
        self.written.fetch_max(self.position, Ordering::Relaxed);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl Seek for Counting {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.position = self.inner.seek(pos)?;
        Ok(self.position)
    }
}

struct OpenFile {
    mcap: mcap::Writer<Counting>,
    path: PathBuf,
    relative: String,
    channels: Vec<Option<u16>>,
    schemas: BTreeMap<String, u16>,
    first_ns: Option<u64>,
    last_ns: u64,
    count: u64,
    written: Arc<AtomicU64>,
}

/// Writes one bag.
pub struct BagWriter {
    dir: PathBuf,
    name: String,
    options: WriterOptions,
    topics: Vec<Topic>,
    open: Option<OpenFile>,
    files: Vec<FileInfo>,
    sequence: u32,
    first_ns: Option<u64>,
    last_ns: u64,
    last_flush_ns: u64,
    scratch: Vec<u8>,
}

/// A bag's name: its folder's (files are `NAME_k.mcap`), or `bag`.
pub(crate) fn bag_name(dir: &Path) -> String {
    dir.file_name()
        .and_then(|n| n.to_str())
        .filter(|n| !n.is_empty())
        .unwrap_or("bag")
        .to_string()
}

impl BagWriter {
    /// Creates the bag folder `dir` (which must not exist yet, or be empty).
    pub fn create(dir: &Path, options: WriterOptions) -> Result<Self, BagError> {
        if options.max_bag_size_bytes.is_some_and(|b| b < 4096)
            || options.max_bag_duration_ns == Some(0)
            || options.chunk_size_bytes == 0
        {
            return Err(BagError::Usage(format!(
                "bag split limits must be positive (size at least 4 KiB): {options:?}"
            )));
        }
        if dir.exists() {
            let empty = std::fs::read_dir(dir)
                .map_err(|e| BagError::io(dir, "looking into the output folder", e))?
                .next()
                .is_none();
            if !empty {
                return Err(BagError::Exists {
                    path: dir.to_path_buf(),
                });
            }
        }
        Self::at(dir, options)
    }

    /// Continues the bag at `dir` in new files after the ones it holds
    /// (`NAME_k.mcap`, never overwriting one), recovering it first if its recorder
    /// died; `metadata.yaml` will list the old files and the new.
    pub fn resume(
        dir: &Path,
        options: WriterOptions,
    ) -> Result<(Self, crate::recover::RecoverReport), BagError> {
        let report = crate::recover::recover(dir)?;
        let info = crate::recover::own_metadata(dir)?.rosbag2_bagfile_information;
        let mut writer = Self::at(dir, options)?;
        if info.message_count > 0 {
            let start = info.starting_time.nanoseconds_since_epoch;
            writer.first_ns = Some(start);
            writer.last_ns = start + info.duration.nanoseconds;
            writer.last_flush_ns = writer.last_ns;
        }
        writer.files = info.files;
        writer.topics = info
            .topics_with_message_count
            .into_iter()
            .map(|t| Topic {
                name: t.topic_metadata.name,
                type_name: t.topic_metadata.type_name,
                // Filled in when the topic is declared again.
                schema: String::new(),
                type_hash: t.topic_metadata.type_description_hash,
                qos: t.topic_metadata.offered_qos_profiles,
                count: t.message_count,
            })
            .collect();
        Ok((writer, report))
    }

    fn at(dir: &Path, options: WriterOptions) -> Result<Self, BagError> {
        std::fs::create_dir_all(dir)
            .map_err(|e| BagError::io(dir, "creating the bag folder", e))?;
        let name = bag_name(dir);
        Ok(Self {
            dir: dir.to_path_buf(),
            name,
            options,
            topics: Vec::new(),
            open: None,
            files: Vec::new(),
            sequence: 0,
            first_ns: None,
            last_ns: 0,
            last_flush_ns: 0,
            scratch: Vec::with_capacity(256),
        })
    }

    /// The bag folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Declares a topic of message type `M`.
    pub fn add_topic<M: RosMessage>(&mut self, name: &str, qos: Vec<QosProfile>) -> TopicId {
        let def = M::DEFINITION;
        self.add_topic_raw(
            name,
            M::TYPE_NAME,
            &M::schema(),
            def.type_hash.unwrap_or(""),
            qos,
        )
    }

    /// Declares a topic from its parts (for recording types known only by name).
    pub fn add_topic_raw(
        &mut self,
        name: &str,
        type_name: &str,
        schema: &str,
        type_hash: &str,
        qos: Vec<QosProfile>,
    ) -> TopicId {
        if let Some(k) = self
            .topics
            .iter()
            .position(|t| t.name == name && t.type_name == type_name)
        {
            if self.topics[k].schema.is_empty() {
                self.topics[k].schema = schema.into();
            }
            return TopicId(k);
        }
        self.topics.push(Topic {
            name: name.into(),
            type_name: type_name.into(),
            schema: schema.into(),
            type_hash: type_hash.into(),
            qos,
            count: 0,
        });
        TopicId(self.topics.len() - 1)
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.topics.iter().map(|t| t.count).sum()
    }

    /// Encodes and writes `msg` on `topic`.
    pub fn write<M: RosMessage>(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        msg: &M,
    ) -> Result<(), BagError> {
        let mut scratch = std::mem::take(&mut self.scratch);
        let encoded = encode_into(msg, &mut scratch);
        let result = match encoded {
            Ok(()) => self.write_raw(topic, log_time_ns, publish_time_ns, &scratch),
            Err(e) => Err(BagError::Message {
                topic: self.topic_name(topic),
                index: self.topics.get(topic.0).map_or(0, |t| t.count),
                type_name: M::TYPE_NAME.into(),
                problem: e.to_string(),
            }),
        };
        self.scratch = scratch;
        result
    }

    fn topic_name(&self, topic: TopicId) -> String {
        self.topics
            .get(topic.0)
            .map_or_else(|| "?".into(), |t| t.name.clone())
    }

    /// Writes an already encoded CDR payload on `topic`.
    pub fn write_raw(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        if topic.0 >= self.topics.len() {
            return Err(BagError::Usage(format!(
                "topic id {} was never added",
                topic.0
            )));
        }
        self.maybe_split(log_time_ns)?;
        if self.open.is_none() {
            self.open_file()?;
        }
        let channel = self.channel(topic)?;
        let Some(file) = self.open.as_mut() else {
            return Err(BagError::Usage("no open file".into()));
        };
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        file.mcap
            .write_to_known_channel(&header, data)
            .map_err(|source| BagError::McapWrite {
                path: file.path.clone(),
                source,
            })?;
        self.sequence = self.sequence.wrapping_add(1);
        file.count += 1;
        file.first_ns = Some(file.first_ns.map_or(log_time_ns, |f| f.min(log_time_ns)));
        file.last_ns = file.last_ns.max(log_time_ns);
        self.first_ns = Some(self.first_ns.map_or(log_time_ns, |f| f.min(log_time_ns)));
        self.last_ns = self.last_ns.max(log_time_ns);
        self.topics[topic.0].count += 1;
        if let Some(every) = self.options.flush_every_ns
            && log_time_ns.saturating_sub(self.last_flush_ns) >= every
        {
            self.flush()?;
            self.last_flush_ns = log_time_ns;
        }
        Ok(())
    }

    /// Closes the open chunk and hands everything written to the OS.
    pub fn flush(&mut self) -> Result<(), BagError> {
        if let Some(file) = self.open.as_mut() {
            file.mcap.flush().map_err(|source| BagError::McapWrite {
                path: file.path.clone(),
                source,
            })?;
        }
        Ok(())
    }

    fn maybe_split(&mut self, log_time_ns: u64) -> Result<(), BagError> {
        let Some(file) = self.open.as_ref() else {
            return Ok(());
        };
        let too_big = self
            .options
            .max_bag_size_bytes
            .is_some_and(|max| file.mcap_position() >= max);
        let too_long = self.options.max_bag_duration_ns.is_some_and(|max| {
            file.first_ns
                .is_some_and(|f| log_time_ns.saturating_sub(f) >= max)
        });
        if too_big || too_long {
            self.close_file()?;
        }
        Ok(())
    }

    fn open_file(&mut self) -> Result<(), BagError> {
        // The first free index from the number of files written (a resumed bag
        // continues after its old files).
        let (relative, path) = (self.files.len()..)
            .map(|index| {
                let relative = format!("{}_{index}.mcap", self.name);
                let path = self.dir.join(&relative);
                (relative, path)
            })
            .find(|(_, path)| !path.exists())
            .ok_or_else(|| BagError::Usage("no free file name in the bag folder".into()))?;
        let file =
            File::create_new(&path).map_err(|e| BagError::io(&path, "creating a bag file", e))?;
        let written = Arc::new(AtomicU64::new(0));
        let sink = Counting {
            inner: BufWriter::with_capacity(1 << 20, file),
            position: 0,
            written: Arc::clone(&written),
        };
        let mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!(
                "swarmtwin ",
                env!("CARGO_PKG_VERSION"),
                " (mcap-rs)"
            ))
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(self.options.zstd_level)
            .chunk_size(Some(self.options.chunk_size_bytes))
            .create(sink)
            .map_err(|source| BagError::McapWrite {
                path: path.clone(),
                source,
            })?;
        self.open = Some(OpenFile {
            mcap,
            path,
            relative,
            channels: vec![None; self.topics.len()],
            schemas: BTreeMap::new(),
            first_ns: None,
            last_ns: 0,
            count: 0,
            written,
        });
        Ok(())
    }

    fn channel(&mut self, topic: TopicId) -> Result<u16, BagError> {
        let t = &self.topics[topic.0];
        let Some(file) = self.open.as_mut() else {
            return Err(BagError::Usage("no open file".into()));
        };
        if file.channels.len() < self.topics.len() {
            file.channels.resize(self.topics.len(), None);
        }
        if let Some(id) = file.channels[topic.0] {
            return Ok(id);
        }
        let mcap_err = |path: &Path| {
            let path = path.to_path_buf();
            move |source| BagError::McapWrite { path, source }
        };
        let schema = match file.schemas.get(&t.type_name) {
            Some(id) => *id,
            None => {
                let id = file
                    .mcap
                    .add_schema(&t.type_name, "ros2msg", t.schema.as_bytes())
                    .map_err(mcap_err(&file.path))?;
                file.schemas.insert(t.type_name.clone(), id);
                id
            }
        };
        let mut meta = BTreeMap::new();
        meta.insert("offered_qos_profiles".to_string(), to_yaml(&t.qos));
        if !t.type_hash.is_empty() {
            meta.insert("topic_type_hash".to_string(), t.type_hash.clone());
        }
        let id = file
            .mcap
            .add_channel(schema, &t.name, "cdr", &meta)
            .map_err(mcap_err(&file.path))?;
        file.channels[topic.0] = Some(id);
        Ok(id)
    }

    fn info(&self) -> BagInfo {
        let start = self.first_ns.unwrap_or(0);
        BagInfo {
            version: 9,
            storage_identifier: "mcap".into(),
            relative_file_paths: self.files.iter().map(|f| f.path.clone()).collect(),
            duration: Nanoseconds {
                nanoseconds: self.last_ns.saturating_sub(start),
            },
            starting_time: Since {
                nanoseconds_since_epoch: start,
            },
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

    fn close_file(&mut self) -> Result<(), BagError> {
        let Some(mut file) = self.open.take() else {
            return Ok(());
        };
        let start = file.first_ns.unwrap_or(0);
        self.files.push(FileInfo {
            path: file.relative.clone(),
            starting_time: Since {
                nanoseconds_since_epoch: start,
            },
            duration: Nanoseconds {
                nanoseconds: file.last_ns.saturating_sub(start),
            },
            message_count: file.count,
        });
        let yaml = serde_yaml::to_string(&self.info()).unwrap_or_default();
        let metadata = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([("serialized_metadata".to_string(), yaml)]),
        };
        let path = file.path.clone();
        let err = |source| BagError::McapWrite {
            path: path.clone(),
            source,
        };
        file.mcap.write_metadata(&metadata).map_err(err)?;
        file.mcap.finish().map_err(err)?;
        let mut sink = file.mcap.into_inner();
        sink.flush()
            .map_err(|e| BagError::io(&path, "flushing a bag file", e))?;
        Ok(())
    }

    /// Writes `metadata.yaml` as the bag stands, so a crashed recording still
    /// lists the files closed so far.
    pub fn write_metadata(&self) -> Result<Metadata, BagError> {
        let metadata = Metadata {
            rosbag2_bagfile_information: self.info(),
        };
        let path = self.dir.join(metadata::FILE_NAME);
        let tmp = self.dir.join(".metadata.yaml.tmp");
        std::fs::write(&tmp, metadata.to_yaml())
            .map_err(|e| BagError::io(&tmp, "writing the bag's metadata", e))?;
        std::fs::rename(&tmp, &path)
            .map_err(|e| BagError::io(&path, "writing the bag's metadata", e))?;
        Ok(metadata)
    }

    /// Closes the last file and writes `metadata.yaml`.
    pub fn finish(mut self) -> Result<Metadata, BagError> {
        self.close_file()?;
        self.write_metadata()
    }
}

impl OpenFile {
    /// Bytes already handed to the file (the open chunk is not counted yet, so a
    /// split happens at most one chunk late).
    fn mcap_position(&self) -> u64 {
        self.written.load(Ordering::Relaxed)
    }
}
