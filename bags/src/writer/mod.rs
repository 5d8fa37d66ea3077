//! Writing rosbag2 bags: a folder with `metadata.yaml` and `NAME_0.mcap`,
//! `NAME_1.mcap`, ... (split by size or duration), each MCAP file with profile
//! `ros2`, `ros2msg` schemas, `cdr` messages, `offered_qos_profiles` channel
//! metadata, zstd chunks with CRCs, message indexes, statistics, a summary and a
//! `rosbag2` metadata record, as rosbag2's MCAP plugin writes them.
//!
//! `file` holds the open `.mcap` file (its channels, schemas and closing), `info`
//! the bag's description for `metadata.yaml` and each file's `rosbag2` record.

mod file;
mod info;

use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use swarm_msgs::{RosMessage, encode_into};

use crate::error::BagError;
use crate::metadata::{self, FileInfo, Metadata};
use crate::qos::QosProfile;
use file::{OpenFile, write_failed};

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
            .map_err(write_failed(&file.path))?;
        self.sequence = self.sequence.wrapping_add(1);
        file.count += 1;
        widen(&mut file.first_ns, &mut file.last_ns, log_time_ns);
        widen(&mut self.first_ns, &mut self.last_ns, log_time_ns);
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
            file.mcap.flush().map_err(write_failed(&file.path))?;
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

/// Widens the span of log times `first..=last` to take in `t`.
fn widen(first: &mut Option<u64>, last: &mut u64, t: u64) {
    *first = Some(first.map_or(t, |f| f.min(t)));
    *last = (*last).max(t);
}
