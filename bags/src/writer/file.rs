//! The open `.mcap` file of a bag being written: creating it, declaring its
//! schemas and channels, and closing it with its `rosbag2` metadata record.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use super::info::span;
use super::{BagWriter, TopicId};
use crate::error::BagError;
use crate::metadata::FileInfo;
use crate::qos::to_yaml;

/// A `Write + Seek` that knows how many bytes it holds.
pub(super) struct Counting {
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

/// The `.mcap` file being written, with what it holds so far.
pub(super) struct OpenFile {
    pub(super) mcap: mcap::Writer<Counting>,
    pub(super) path: PathBuf,
    /// Its name inside the bag folder.
    relative: String,
    /// The MCAP channel of each topic, once declared in this file.
    channels: Vec<Option<u16>>,
    /// The MCAP schema of each type, once declared in this file.
    schemas: BTreeMap<String, u16>,
    /// The span of the log times in this file.
    pub(super) first_ns: Option<u64>,
    pub(super) last_ns: u64,
    /// Messages in this file.
    pub(super) count: u64,
    /// Bytes handed to the OS, shared with the [`Counting`] sink.
    written: Arc<AtomicU64>,
}

/// The error for a failed write to the MCAP file at `path`.
pub(super) fn write_failed(path: &Path) -> impl Fn(mcap::McapError) -> BagError + Copy + '_ {
    move |source| BagError::McapWrite {
        path: path.to_path_buf(),
        source,
    }
}

impl BagWriter {
    /// Creates the next `NAME_k.mcap` file of the bag.
    pub(super) fn open_file(&mut self) -> Result<(), BagError> {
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
            .map_err(write_failed(&path))?;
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

    /// The MCAP channel of `topic` in the open file, declaring it (and its
    /// schema) on first use.
    pub(super) fn channel(&mut self, topic: TopicId) -> Result<u16, BagError> {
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
        let schema = match file.schemas.get(&t.type_name) {
            Some(id) => *id,
            None => {
                let id = file
                    .mcap
                    .add_schema(&t.type_name, "ros2msg", t.schema.as_bytes())
                    .map_err(write_failed(&file.path))?;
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
            .map_err(write_failed(&file.path))?;
        file.channels[topic.0] = Some(id);
        Ok(id)
    }

    /// Closes the open file: lists it, writes the `rosbag2` metadata record with
    /// the bag as it stands, the summary and the footer.
    pub(super) fn close_file(&mut self) -> Result<(), BagError> {
        let Some(mut file) = self.open.take() else {
            return Ok(());
        };
        let (starting_time, duration) = span(file.first_ns, file.last_ns);
        self.files.push(FileInfo {
            path: file.relative.clone(),
            starting_time,
            duration,
            message_count: file.count,
        });
        let yaml = serde_yaml::to_string(&self.info()).unwrap_or_default();
        let metadata = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([("serialized_metadata".to_string(), yaml)]),
        };
        let path = file.path.clone();
        let err = write_failed(&path);
        file.mcap.write_metadata(&metadata).map_err(err)?;
        file.mcap.finish().map_err(err)?;
        let mut sink = file.mcap.into_inner();
        sink.flush()
            .map_err(|e| BagError::io(&path, "flushing a bag file", e))?;
        Ok(())
    }
}

impl OpenFile {
    /// Bytes already handed to the file (the open chunk is not counted yet, so a
    /// split happens at most one chunk late).
    pub(super) fn mcap_position(&self) -> u64 {
        self.written.load(Ordering::Relaxed)
    }
}
