//! `swarmtwin bag info`, `bag recover` and `demos` (`bag check` is in
//! `bag_check`; loading demonstrations from bags is `swarm_ingest::load`).

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;
use swarm_bags::{Bag, RecoverReport, WriterOptions};
use swarm_ingest::PoolRecorder;
use swarm_sim::Scenario;

use swarm_models::Controller;

/// What `swarmtwin bag recover` repairs.
#[derive(Debug, Clone)]
pub struct RecoverSettings {
    /// The rosbag2 folder.
    pub bag: PathBuf,
    /// Write the recovered bag here instead, leaving `bag` untouched.
    pub out: Option<PathBuf>,
}

/// What `swarmtwin demos` records.
#[derive(Debug, Clone)]
pub struct DemosSettings {
    /// Scenario name or file.
    pub scenario: String,
    /// Who flies the recorded swarm.
    pub policy: Controller,
    /// Episodes to record.
    pub count: u32,
    /// Probability of replacing each action by a random one.
    pub epsilon: f32,
    /// Seed of the initial states and of every random choice.
    pub seed: u64,
    /// The bag folder to create (must not exist).
    pub out: PathBuf,
    /// Split into a new .mcap file every this many MiB.
    pub max_bag_size: Option<u64>,
}

fn seconds(ns: u64) -> f64 {
    ns as f64 / 1e9
}

/// What `swarmtwin bag info` reports (its fields in the order `--json`
/// writes them).
#[derive(Debug, Clone, Serialize)]
pub struct BagInfo {
    /// Seconds from the first message to the last.
    pub duration_s: f64,
    /// The last message's log time, nanoseconds since the epoch.
    pub end_ns: Option<u64>,
    /// The bag's files.
    pub files: Vec<String>,
    /// Messages in all.
    pub messages: u64,
    /// Bytes on disk.
    pub size_bytes: u64,
    /// The first message's log time, nanoseconds since the epoch.
    pub start_ns: Option<u64>,
    /// Always `mcap`.
    pub storage_identifier: &'static str,
    /// Per topic.
    pub topics: Vec<TopicInfo>,
}

/// One topic of [`BagInfo`].
#[derive(Debug, Clone, Serialize)]
pub struct TopicInfo {
    /// Messages on it.
    pub count: u64,
    /// `cdr`.
    pub serialization_format: String,
    /// Its name.
    pub topic: String,
    /// Its ROS type.
    #[serde(rename = "type")]
    pub type_name: String,
}

/// `swarmtwin bag info`: what the bag at `path` holds.
pub fn info(path: &Path) -> anyhow::Result<BagInfo> {
    let s = Bag::open(path)?.summary()?;
    let duration_ns = match (s.start_ns, s.end_ns) {
        (Some(a), Some(b)) => b - a,
        _ => 0,
    };
    Ok(BagInfo {
        duration_s: seconds(duration_ns),
        end_ns: s.end_ns,
        files: s.files.iter().map(|f| f.display().to_string()).collect(),
        messages: s.messages,
        size_bytes: s.size_bytes,
        start_ns: s.start_ns,
        storage_identifier: "mcap",
        topics: s
            .topics
            .iter()
            .map(|t| TopicInfo {
                count: t.count,
                serialization_format: t.encoding.clone(),
                topic: t.topic.clone(),
                type_name: t.type_name.clone(),
            })
            .collect(),
    })
}

/// [`BagInfo`] as `ros2 bag info` lays it out.
pub fn info_text(s: &BagInfo) -> String {
    use std::fmt::Write as _;
    let names: Vec<String> = s
        .files
        .iter()
        .map(|f| {
            let f = Path::new(f);
            f.file_name().map_or_else(
                || f.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        })
        .collect();
    let mut out = String::new();
    let _ = writeln!(out, "Files:             {}", names.join(", "));
    let _ = writeln!(
        out,
        "Bag size:          {:.1} KiB",
        s.size_bytes as f64 / 1024.0
    );
    let _ = writeln!(out, "Storage id:        mcap");
    let _ = writeln!(out, "Duration:          {:.3}s", s.duration_s);
    if let (Some(a), Some(b)) = (s.start_ns, s.end_ns) {
        // Whole seconds and nanoseconds apart: an f64 cannot hold both exactly.
        let exact = |ns: u64| format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000);
        let _ = writeln!(out, "Start:             {} (ns since epoch {a})", exact(a));
        let _ = writeln!(out, "End:               {} (ns since epoch {b})", exact(b));
    }
    let _ = writeln!(out, "Messages:          {}", s.messages);
    let _ = writeln!(out, "Topic information:");
    for t in &s.topics {
        let _ = writeln!(
            out,
            "  Topic: {} | Type: {} | Count: {} | Serialization Format: {}",
            t.topic, t.type_name, t.count, t.serialization_format
        );
    }
    out
}

/// `swarmtwin bag recover`.
pub fn recover(args: &RecoverSettings) -> anyhow::Result<RecoverReport> {
    Ok(match &args.out {
        Some(out) => swarm_bags::recover_into(&args.bag, out)?,
        None => swarm_bags::recover(&args.bag)?,
    })
}

/// A [`RecoverReport`] as `bag recover` prints it.
pub fn recover_text(report: &RecoverReport) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    for (file, problem) in &report.damaged {
        let _ = writeln!(out, "{file}: damaged ({problem})");
    }
    let _ = match (&report.originals_kept_in, report.rewritten) {
        (Some(kept), true) => writeln!(
            out,
            "{}: recovered {} messages into complete files and a new metadata.yaml; the originals are in {kept}",
            report.bag, report.messages
        ),
        _ => writeln!(
            out,
            "{}: sound ({} files, {} messages); nothing to recover",
            report.bag, report.files, report.messages
        ),
    };
    out
}

/// What `demos --json` prints.
#[derive(Debug, Serialize)]
pub struct DemosReport {
    /// The bag.
    pub out: String,
    /// Scenario.
    pub scenario: String,
    /// Policy.
    pub policy: String,
    /// Episodes.
    pub episodes: usize,
    /// Messages written.
    pub messages: u64,
    /// Mean true return of the recorded episodes.
    pub mean_return: f64,
    /// Files.
    pub files: Vec<String>,
}

/// `swarmtwin demos`.
/// Records `episodes` (with their cells) as a pool bag at `out`, exactly as the
/// observer records a swarm.
pub fn write_pool(
    out: &Path,
    scenario: &Scenario,
    episodes: &[swarm_sim::Episode],
    max_bag_size_bytes: Option<u64>,
    quiet: bool,
) -> anyhow::Result<swarm_bags::metadata::Metadata> {
    let options = WriterOptions {
        max_bag_size_bytes,
        // Offline: nothing is lost in a crash, so chunks close by size.
        flush_every_ns: None,
        ..WriterOptions::default()
    };
    let mut recorder =
        PoolRecorder::create(out, scenario, options, swarm_ingest::pool::POOL_START_NS)?;
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(episodes.len() as u64)
    };
    bar.set_prefix(format!("demos {}", scenario.name));
    for (k, ep) in episodes.iter().enumerate() {
        let cells = ep
            .cells
            .as_ref()
            .context("episode cells were not recorded")?;
        recorder.record(k as u32, cells)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(recorder.finish()?)
}

/// `swarmtwin demos`.
pub fn demos(args: &DemosSettings) -> anyhow::Result<DemosReport> {
    let scenario = Scenario::resolve(&args.scenario)?;
    if args.out.exists() {
        anyhow::bail!(
            "{} already exists; choose another --out (nothing was overwritten)",
            args.out.display()
        );
    }
    let model = args.policy.model(&scenario)?;
    let inner = args.policy.policy(&scenario, model.as_ref())?;
    let episodes = swarm_models::noisy_episodes(
        &scenario,
        inner,
        args.epsilon,
        args.count as usize,
        args.seed,
        true,
    )
    .context("rolling out the policy")?;
    let meta = write_pool(
        &args.out,
        &scenario,
        &episodes,
        args.max_bag_size.map(|mb| mb * 1024 * 1024),
        false,
    )?;
    let info = meta.rosbag2_bagfile_information;
    let report = DemosReport {
        out: args.out.display().to_string(),
        scenario: scenario.name.clone(),
        policy: args.policy.name(),
        episodes: episodes.len(),
        messages: info.message_count,
        mean_return: swarm_sim::stats::mean(&swarm_models::episode_returns(&episodes)),
        files: info.relative_file_paths,
    };
    Ok(report)
}

/// A [`DemosReport`] as `demos` prints it, for a pool recorded with action
/// noise `epsilon`.
pub fn demos_text(report: &DemosReport, epsilon: f32) -> String {
    format!(
        "wrote {} episodes of the {} swarm in {} (epsilon {epsilon}, mean true return {:.3}): {} messages in {}\n",
        report.episodes,
        report.policy,
        report.scenario,
        report.mean_return,
        report.messages,
        report.out
    )
}
