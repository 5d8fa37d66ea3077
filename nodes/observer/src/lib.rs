//! `swarmtwin observe`: the observer node. It watches DDS discovery for topics
//! that match its patterns, subscribes to each with the QoS its publishers offer
//! (reliable when all of them offer it, else best effort, as rosbag2 does; transient
//! local when all of them are), and records every message to a rosbag2 bag: the
//! receive time is the log time and the header stamp the publish time.
//!
//! Non-finite poses are rejected before the bag and counted; stamps out of order
//! and repeated samples are recorded as received and counted. The bag and its
//! `metadata.yaml` are finished at SIGINT, SIGTERM, `--duration`, or once the swarm
//! has gone quiet (`--until-idle`: no message for that long after the first); chunks reach the
//! disk every second, so a killed observer loses at most the last one.
//!
//! The core, without DDS: `admission` of each message and its counters,
//! `patterns` of topic names, the `qos` choice and the `report`. The node
//! (`node`) holds discovery, the subscriptions and the recording loop; this
//! module opens the bag, runs the node and hands what it recorded to the caller.

/// The log target of progress lines, which `--quiet` hides (warnings stay).
pub const PROGRESS: &str = concat!(module_path!(), "::progress");

use anyhow::Context as _;
use swarm_bags::{BagWriter, WriterOptions};

use swarm_ros as ros;

mod admission;
pub mod bench;
mod node;
mod patterns;
mod qos;
mod report;
pub mod soak;

pub use patterns::{check_pattern, glob_match};
pub use report::{ObserveReport, TopicReport, summary_text};

/// What `swarmtwin observe` records.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The bag folder to write (a folder holding a bag already is continued).
    pub out: std::path::PathBuf,
    /// Topics to record: ROS names where `*` stands for any part of a name
    /// between slashes.
    pub topics: Vec<String>,
    /// Stop after this many seconds (else at SIGINT or SIGTERM).
    pub duration_s: Option<f64>,
    /// Stop once no message has arrived for this many seconds after the first.
    pub until_idle_s: Option<f64>,
    /// Start a new .mcap file once the current one reaches this many MB.
    pub max_bag_size_mb: Option<f64>,
    /// Start a new .mcap file once the current one spans this many seconds.
    pub max_bag_duration_s: Option<f64>,
    /// Seconds between live status lines on stderr.
    pub status_every_s: f64,
}

/// A folder that holds nothing but the `metadata.yaml` of an empty bag (what a
/// run that matched no topic leaves) is taken as a fresh folder.
fn forget_empty_bag(dir: &std::path::Path) -> anyhow::Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    let names: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.file_name()))
        .collect();
    let meta = dir.join(swarm_bags::metadata::FILE_NAME);
    let empty = names.len() == 1
        && names[0] == swarm_bags::metadata::FILE_NAME
        && swarm_bags::metadata::read_foreign(&meta)
            .is_ok_and(|m| m.message_count == 0 && m.relative_file_paths.is_empty());
    if empty {
        std::fs::remove_file(&meta)
            .with_context(|| format!("removing the empty bag's {}", meta.display()))?;
    }
    Ok(())
}

/// `swarmtwin observe`.
///
/// `show` receives the report once the recording ends, before a failure or a
/// recording of nothing is returned as the error.
pub fn run(
    args: &Settings,
    show: impl FnOnce(&ObserveReport) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    for p in &args.topics {
        check_pattern(p)?;
    }
    let (writer, holds_bag) = open_bag(args)?;
    let runtime = ros::runtime()?;
    let (report, failure) = runtime.block_on(node::observe(args, writer))?;
    show(&report)?;
    if let Some(e) = failure {
        return Err(e);
    }
    if report.topics.is_empty() {
        anyhow::bail!(
            "no topic matched {} in {:.0} s, so nothing was recorded to {}{}; topics seen: {}. Check the pattern (--topics) and ROS_DOMAIN_ID",
            args.topics.join(", "),
            report.duration_s,
            report.bag,
            if holds_bag {
                " (what it held is untouched)"
            } else {
                ""
            },
            if report.topics_seen.is_empty() {
                "none (is anything publishing on this domain?)".to_string()
            } else {
                report.topics_seen.join(", ")
            }
        );
    }
    Ok(())
}

/// The bag writer for `--out`, and whether the folder held a bag already (then
/// it is recovered where needed and continued in new files).
fn open_bag(args: &Settings) -> anyhow::Result<(BagWriter, bool)> {
    let options = WriterOptions {
        max_bag_size_bytes: args.max_bag_size_mb.map(|mb| (mb * 1e6) as u64),
        max_bag_duration_ns: args.max_bag_duration_s.map(|s| (s * 1e9) as u64),
        ..WriterOptions::default()
    };
    let holds_bag = swarm_bags::reader::mcap_files_in(&args.out).is_ok_and(|f| !f.is_empty());
    forget_empty_bag(&args.out)?;
    let writer = if holds_bag {
        // A restart into the same folder (after a crash, say): recover what the
        // last run left, then continue in new files after it.
        let (writer, recovered) = BagWriter::resume(&args.out, options)
            .with_context(|| format!("continuing the bag at {}", args.out.display()))?;
        if recovered.rewritten {
            log::info!(
                "{} was left unfinished: recovered {} messages (originals kept in {})",
                args.out.display(),
                recovered.messages,
                recovered.originals_kept_in.as_deref().unwrap_or("?")
            );
        }
        log::info!(
            "continuing the bag at {} in a new file ({} messages already there)",
            args.out.display(),
            recovered.messages
        );
        writer
    } else {
        BagWriter::create(&args.out, options)
            .with_context(|| format!("starting a bag at {}", args.out.display()))?
    };
    Ok((writer, holds_bag))
}
