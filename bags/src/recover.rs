//! Recovering a bag whose recorder died: every intact record of every `.mcap`
//! file is copied into complete files (summary, indexes, footer) with a fresh
//! `metadata.yaml`; the damaged originals are kept under `damaged-N/`, never
//! deleted. A recorder that closes a chunk every second loses at most that second.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use serde::Serialize;

use crate::error::BagError;
use crate::metadata::{self, Metadata};
use crate::qos::QosProfile;
use crate::reader::{Bag, ChannelInfo, Damage, mcap_files_in};
use crate::writer::{BagWriter, TopicId, WriterOptions};

/// What [`recover`] did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RecoverReport {
    /// The bag folder.
    pub bag: String,
    /// `.mcap` files found.
    pub files: usize,
    /// Files that ended early or were unreadable, with the error.
    pub damaged: Vec<(String, String)>,
    /// Whether `metadata.yaml` was missing or did not list every file.
    pub metadata_missing: bool,
    /// Messages in the bag after recovery.
    pub messages: u64,
    /// Whether anything was rewritten (false: the bag was sound).
    pub rewritten: bool,
    /// Where the original files went, when rewritten.
    pub originals_kept_in: Option<String>,
}

/// The `.mcap` files really in `dir` (whatever `metadata.yaml` lists), and
/// what reading every intact record of them found.
fn scan(dir: &Path) -> Result<(Bag, crate::reader::ReadReport), BagError> {
    if dir.is_file() && dir.extension().is_some_and(|e| e == "mcap") {
        let bag = Bag {
            path: dir.to_path_buf(),
            files: vec![dir.to_path_buf()],
            metadata: None,
        };
        let read = bag.read(Damage::ReadUpTo, |_| Ok(()))?;
        return Ok((bag, read));
    }
    if !dir.is_dir() {
        return Err(BagError::NotABag {
            path: dir.to_path_buf(),
            problem: "not a bag folder".into(),
        });
    }
    let files = mcap_files_in(dir)?;
    if files.is_empty() {
        return Err(BagError::NotABag {
            path: dir.to_path_buf(),
            problem: "holds no .mcap file to recover".into(),
        });
    }
    let bag = Bag {
        path: dir.to_path_buf(),
        files,
        metadata: None,
    };
    let read = bag.read(Damage::ReadUpTo, |_| Ok(()))?;
    Ok((bag, read))
}

fn damaged(read: &crate::reader::ReadReport) -> Vec<(String, String)> {
    read.damaged
        .iter()
        .map(|(p, e)| (p.display().to_string(), e.clone()))
        .collect()
}

fn qos_of(channel: &ChannelInfo) -> Vec<QosProfile> {
    serde_yaml::from_str(&channel.offered_qos).unwrap_or_default()
}

/// Checks `dir` and, if a file is damaged or `metadata.yaml` is missing or
/// incomplete, rewrites the bag from every intact record.
pub fn recover(dir: &Path) -> Result<RecoverReport, BagError> {
    if dir.is_file() {
        return Err(BagError::NotABag {
            path: dir.to_path_buf(),
            problem: "a lone .mcap file is recovered into a new bag folder: add --out DIR (the file is left untouched)".into(),
        });
    }
    let (scan, read) = scan(dir)?;
    let files = scan.files.clone();
    let mut report = RecoverReport {
        bag: dir.display().to_string(),
        files: files.len(),
        damaged: damaged(&read),
        ..RecoverReport::default()
    };
    let listed = metadata::read_foreign(&dir.join(metadata::FILE_NAME))
        .map(|m| m.relative_file_paths.len() == files.len() && m.message_count == read.messages)
        .unwrap_or(false);
    report.metadata_missing = !listed;
    report.messages = read.messages;
    if report.damaged.is_empty() && listed {
        return Ok(report);
    }
    // 1. A complete copy beside the originals (they stay untouched meanwhile).
    let name = crate::writer::bag_name(dir);
    let work = dir.join(".recovering");
    if work.exists() {
        std::fs::remove_dir_all(&work)
            .map_err(|e| BagError::io(&work, "clearing an earlier recovery", e))?;
    }
    let fresh = work.join(&name);
    let (copied, new_files) = copy_intact(&scan, &fresh)?;
    // 2. The originals move aside, 3. the copy moves in.
    let kept = (1..)
        .map(|k| dir.join(format!("damaged-{k}")))
        .find(|p| !p.exists())
        .ok_or_else(|| BagError::Usage("no free damaged-N folder name".into()))?;
    std::fs::create_dir(&kept)
        .map_err(|e| BagError::io(&kept, "creating a folder for the originals", e))?;
    for f in &files {
        let to = kept.join(f.file_name().unwrap_or_default());
        std::fs::rename(f, &to)
            .map_err(|e| BagError::io(f, "moving a damaged original aside", e))?;
    }
    let meta = dir.join(metadata::FILE_NAME);
    if meta.exists() {
        let to = kept.join(metadata::FILE_NAME);
        std::fs::rename(&meta, &to)
            .map_err(|e| BagError::io(&meta, "moving the old metadata aside", e))?;
    }
    for rel in new_files
        .iter()
        .map(String::as_str)
        .chain([metadata::FILE_NAME])
    {
        let from = fresh.join(rel);
        let to = dir.join(rel);
        std::fs::rename(&from, &to)
            .map_err(|e| BagError::io(&from, "moving a recovered file in", e))?;
    }
    std::fs::remove_dir_all(&work)
        .map_err(|e| BagError::io(&work, "removing the recovery folder", e))?;
    report.messages = copied;
    report.rewritten = true;
    report.originals_kept_in = Some(kept.display().to_string());
    Ok(report)
}

/// Copies every intact record of `scan` into a new bag at `to`; returns the
/// messages copied and the new files (relative to `to`).
fn copy_intact(scan: &Bag, to: &Path) -> Result<(u64, Vec<String>), BagError> {
    let mut writer = BagWriter::create(
        to,
        WriterOptions {
            flush_every_ns: None,
            ..WriterOptions::default()
        },
    )?;
    let mut topics: HashMap<*const ChannelInfo, TopicId> = HashMap::new();
    let mut copied = 0u64;
    scan.read(Damage::ReadUpTo, |m| {
        let key = Arc::as_ptr(m.channel);
        let id = match topics.get(&key) {
            Some(id) => *id,
            None => {
                let c = m.channel;
                let id = writer.add_topic_raw(
                    &c.topic,
                    &c.type_name,
                    &c.schema,
                    &c.type_hash,
                    qos_of(c),
                );
                topics.insert(key, id);
                id
            }
        };
        copied += 1;
        writer.write_raw(id, m.log_time_ns, m.publish_time_ns, m.data)
    })?;
    let files = writer
        .finish()?
        .rosbag2_bagfile_information
        .relative_file_paths;
    Ok((copied, files))
}

/// Copies every intact record of the bag at `dir` into a new bag at `out`
/// (which must not hold anything), leaving `dir` as it is: for a bag on a full
/// disk, or one that must not be touched.
pub fn recover_into(dir: &Path, out: &Path) -> Result<RecoverReport, BagError> {
    let (scan, read) = scan(dir)?;
    let (copied, _) = copy_intact(&scan, out)?;
    Ok(RecoverReport {
        bag: out.display().to_string(),
        files: scan.files.len(),
        damaged: damaged(&read),
        metadata_missing: dir.is_file() || !dir.join(metadata::FILE_NAME).exists(),
        messages: copied,
        rewritten: true,
        originals_kept_in: Some(dir.display().to_string()),
    })
}

/// The metadata of a sound bag written by us (after [`recover`]), for
/// continuing it.
pub fn own_metadata(dir: &Path) -> Result<Metadata, BagError> {
    let path = dir.join(metadata::FILE_NAME);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| BagError::io(&path, "reading the bag's metadata", e))?;
    serde_yaml::from_str(&text).map_err(|e| BagError::Metadata {
        path,
        problem: e.to_string(),
    })
}
