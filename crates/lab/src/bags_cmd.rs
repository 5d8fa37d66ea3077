//! `swarmtwin bag info`, `bag recover` and `demos`, and loading demonstrations
//! from bags for the other commands (`bag check` is in `bag_check`).

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;
use swarm_bags::{
    Bag, IngestOptions, PoolRecorder, PoseSource, QualityReport, RecordingTiming, WriterOptions,
    ingest,
};
use swarm_sim::Scenario;

use crate::Controller;

/// What `swarmtwin bag info` reads.
#[derive(Debug, Clone)]
pub struct InfoSettings {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// Print one JSON object instead of a table.
    pub json: bool,
}

/// What `swarmtwin bag recover` repairs.
#[derive(Debug, Clone)]
pub struct RecoverSettings {
    /// The rosbag2 folder.
    pub bag: PathBuf,
    /// Write the recovered bag here instead, leaving `bag` untouched.
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of a report.
    pub json: bool,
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
    /// Print one JSON object instead of a line.
    pub json: bool,
}

fn seconds(ns: u64) -> f64 {
    ns as f64 / 1e9
}

/// `swarmtwin bag info`.
pub fn info(args: &InfoSettings) -> anyhow::Result<()> {
    let bag = Bag::open(&args.bag)?;
    let s = bag.summary()?;
    let duration_ns = match (s.start_ns, s.end_ns) {
        (Some(a), Some(b)) => b - a,
        _ => 0,
    };
    if args.json {
        let topics: Vec<_> = s
            .topics
            .iter()
            .map(|t| serde_json::json!({"topic": t.topic, "type": t.type_name, "count": t.count, "serialization_format": t.encoding}))
            .collect();
        let files: Vec<String> = s.files.iter().map(|f| f.display().to_string()).collect();
        println!(
            "{}",
            serde_json::json!({
                "files": files,
                "size_bytes": s.size_bytes,
                "storage_identifier": "mcap",
                "duration_s": seconds(duration_ns),
                "start_ns": s.start_ns,
                "end_ns": s.end_ns,
                "messages": s.messages,
                "topics": topics,
            })
        );
        return Ok(());
    }
    let names: Vec<String> = s
        .files
        .iter()
        .map(|f| {
            f.file_name().map_or_else(
                || f.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        })
        .collect();
    println!("Files:             {}", names.join(", "));
    println!("Bag size:          {:.1} KiB", s.size_bytes as f64 / 1024.0);
    println!("Storage id:        mcap");
    println!("Duration:          {:.3}s", seconds(duration_ns));
    if let (Some(a), Some(b)) = (s.start_ns, s.end_ns) {
        // Whole seconds and nanoseconds apart: an f64 cannot hold both exactly.
        let exact = |ns: u64| format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000);
        println!("Start:             {} (ns since epoch {a})", exact(a));
        println!("End:               {} (ns since epoch {b})", exact(b));
    }
    println!("Messages:          {}", s.messages);
    println!("Topic information:");
    for t in &s.topics {
        println!(
            "  Topic: {} | Type: {} | Count: {} | Serialization Format: {}",
            t.topic, t.type_name, t.count, t.encoding
        );
    }
    Ok(())
}

/// Ingestion options for robots from `source`, whose pattern must name the
/// robot with exactly one `*`.
pub fn ingest_options(source: &PoseSource) -> anyhow::Result<IngestOptions> {
    let pattern = match source {
        PoseSource::PoseTopics(p) | PoseSource::Tf(p) | PoseSource::Odometry(p) => p,
    };
    if pattern.matches('*').count() != 1 {
        anyhow::bail!(
            "robot pattern `{pattern}` needs exactly one `*` standing for the robot's name, e.g. /cf*/pose"
        );
    }
    Ok(IngestOptions {
        source: source.clone(),
        ..IngestOptions::default()
    })
}

/// `swarmtwin bag recover`.
pub fn recover(args: &RecoverSettings) -> anyhow::Result<()> {
    let report = match &args.out {
        Some(out) => swarm_bags::recover_into(&args.bag, out)?,
        None => swarm_bags::recover(&args.bag)?,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    for (file, problem) in &report.damaged {
        println!("{file}: damaged ({problem})");
    }
    match (&report.originals_kept_in, report.rewritten) {
        (Some(kept), true) => println!(
            "{}: recovered {} messages into complete files and a new metadata.yaml; the originals are in {kept}",
            report.bag, report.messages
        ),
        _ => println!(
            "{}: sound ({} files, {} messages); nothing to recover",
            report.bag, report.files, report.messages
        ),
    }
    Ok(())
}

pub(crate) fn no_robots(bag: &Bag, bag_path: &Path, source: &PoseSource) -> anyhow::Error {
    anyhow::anyhow!(
        "{}: no robot poses found (looked for {}); {}",
        bag_path.display(),
        match source {
            PoseSource::PoseTopics(p) => format!("PoseStamped topics {p}"),
            PoseSource::Tf(p) => format!("/tf child frames {p}"),
            PoseSource::Odometry(p) => format!("Odometry topics {p}"),
        },
        pose_topics_hint(bag)
    )
}

/// What a bag offers that could be robot poses, as a hint naming the flag to
/// read it with.
fn pose_topics_hint(bag: &Bag) -> String {
    let topics = bag.summary().map(|s| s.topics).unwrap_or_default();
    let of = |ty: &str| -> Vec<&str> {
        topics
            .iter()
            .filter(|t| t.type_name == ty)
            .map(|t| t.topic.as_str())
            .collect()
    };
    let mut hints = Vec::new();
    for (ty, flag) in [
        ("geometry_msgs/msg/PoseStamped", "--topics"),
        ("nav_msgs/msg/Odometry", "--odom"),
    ] {
        let names = of(ty);
        if names.is_empty() {
            continue;
        }
        let shown: Vec<&str> = names.iter().take(4).copied().collect();
        let more = names.len().saturating_sub(shown.len());
        let listed = if more > 0 {
            format!("{} and {more} more", shown.join(", "))
        } else {
            shown.join(", ")
        };
        hints.push(match common_pattern(&names) {
            Some(p) => format!("it has {ty} on {listed}: try {flag} '{p}'"),
            None => format!("it has {ty} on {listed}: name them with {flag} PATTERN"),
        });
    }
    if !of("tf2_msgs/msg/TFMessage").is_empty() {
        hints.push("it has /tf: try --tf with the robots' child frames, e.g. --tf 'cf*'".into());
    }
    if hints.is_empty() {
        "it holds no PoseStamped, Odometry or /tf topic (see `swarmtwin bag info`)".into()
    } else {
        hints.join("; ")
    }
}

/// A pattern with one `*` that matches every name of `names` (two or more),
/// the `*` standing for what differs, if what differs holds no `/`.
fn common_pattern(names: &[&str]) -> Option<String> {
    let (first, rest) = names.split_first()?;
    if rest.is_empty() {
        return None;
    }
    let shortest = names.iter().map(|n| n.len()).min()?;
    let common = |a: &mut dyn Iterator<Item = (u8, u8)>| a.take_while(|(x, y)| x == y).count();
    let prefix = rest
        .iter()
        .map(|s| common(&mut first.bytes().zip(s.bytes())))
        .min()?;
    let suffix = rest
        .iter()
        .map(|s| common(&mut first.bytes().rev().zip(s.bytes().rev())))
        .min()?
        .min(shortest.saturating_sub(prefix + 1));
    let pattern = format!(
        "{}*{}",
        first.get(..prefix)?,
        first.get(first.len() - suffix..)?
    );
    names
        .iter()
        .all(|n| swarm_bags::ingest::match_star(&pattern, n).is_some())
        .then_some(pattern)
}

#[cfg(test)]
mod tests {
    use super::common_pattern;

    #[test]
    fn a_pattern_names_what_differs() {
        let p = |names: &[&str]| common_pattern(names);
        assert_eq!(
            p(&["/drone_a/pose", "/drone_b/pose"]).as_deref(),
            Some("/drone_*/pose")
        );
        assert_eq!(
            p(&["/cf1/pose", "/cf2/pose", "/cf10/pose"]).as_deref(),
            Some("/cf*/pose")
        );
        assert_eq!(p(&["/a/x/pose", "/b/y/pose"]), None);
        assert_eq!(p(&["/cf1/pose"]), None);
    }
}

/// The demonstrations of bags and the timing each bag was read with.
#[derive(Debug, Clone, Default)]
pub struct Recordings {
    /// Every demonstration's cells, `[demo][step][agent]`, the bags in order.
    pub tracks: Vec<swarm_sim::Track>,
    /// Per bag: its path and the control period, phase and episode length its
    /// poses were resampled with (what a model card records).
    pub timing: Vec<(String, RecordingTiming)>,
}

/// The demonstrations of `bags` for `scenario`, refusing a bag without robots,
/// without a complete episode, recorded around other fixed entities, or whose
/// episodes are not the scenario's length.
pub fn load_recordings(
    bags: &[PathBuf],
    scenario: &Scenario,
    source: &PoseSource,
) -> anyhow::Result<Recordings> {
    let options = ingest_options(source)?;
    let mut out = Recordings::default();
    for path in bags {
        let bag = Bag::open(path)?;
        let (found, quality) = ingest(&bag, scenario, &options)
            .with_context(|| format!("ingesting {}", path.display()))?;
        if quality.robots.is_empty() {
            return Err(no_robots(&bag, path, source));
        }
        usable(path, scenario, &quality, found.len())?;
        out.tracks.extend(found.into_iter().map(|d| d.cells));
        out.timing
            .push((path.display().to_string(), quality.timing));
    }
    Ok(out)
}

/// The demonstrations' cells of `bags` for `scenario` ([`load_recordings`]).
pub fn load_demonstrations(
    bags: &[PathBuf],
    scenario: &Scenario,
    source: &PoseSource,
) -> anyhow::Result<Vec<swarm_sim::Track>> {
    Ok(load_recordings(bags, scenario, source)?.tracks)
}

/// Refuses what ingestion found in `path` when it cannot serve as
/// demonstrations of `scenario`, saying why and what to do.
fn usable(
    path: &Path,
    scenario: &Scenario,
    quality: &QualityReport,
    found: usize,
) -> anyhow::Result<()> {
    if quality.entities_mismatch {
        anyhow::bail!(
            "{}: its /arena/entities are not the fixed cells of scenario `{}`; was it recorded in another scenario? (see `swarmtwin bag check`, or write a scenario for this swarm with `swarmtwin scenario from-bag`)",
            path.display(),
            scenario.name
        );
    }
    if quality.timing.steps != scenario.episode.steps {
        anyhow::bail!(
            "{}: its episodes are {} control steps of {:.2} s long, scenario `{}` has {}; write a scenario for this swarm with `swarmtwin scenario from-bag {}`",
            path.display(),
            quality.timing.steps,
            quality.timing.control_period_s,
            scenario.name,
            scenario.episode.steps,
            path.display()
        );
    }
    if found == 0 {
        anyhow::bail!(
            "{}: {}; see `swarmtwin bag check`",
            path.display(),
            crate::bag_check::why_none(quality)
        );
    }
    Ok(())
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
        PoolRecorder::create(out, scenario, options, swarm_bags::pool::POOL_START_NS)?;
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
pub fn demos(args: &DemosSettings) -> anyhow::Result<()> {
    let scenario = Scenario::resolve(&args.scenario)?;
    if args.out.exists() {
        anyhow::bail!(
            "{} already exists; choose another --out (nothing was overwritten)",
            args.out.display()
        );
    }
    let model = args.policy.model(&scenario)?;
    let inner = args.policy.policy(&scenario, model.as_ref())?;
    let episodes = crate::sim::noisy_episodes(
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
        mean_return: swarm_sim::stats::mean(&crate::sim::episode_returns(&episodes)),
        files: info.relative_file_paths,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "wrote {} episodes of the {} swarm in {} (epsilon {}, mean true return {:.3}): {} messages in {}",
            report.episodes,
            report.policy,
            report.scenario,
            args.epsilon,
            report.mean_return,
            report.messages,
            report.out
        );
    }
    Ok(())
}
