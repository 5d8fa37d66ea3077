//! `swarmtwin bag check`: every record read with its CRC, the poses ingested
//! into demonstrations, and what was found: the timing the poses were resampled
//! with, gaps, jumps, missing and extra robots, bad values, and what a foreign
//! bag's schemas say. It fails (exit 1) when no complete demonstration can be
//! made, saying why.

use std::path::{Path, PathBuf};

use serde::Serialize;
use swarm_bags::{Bag, Damage};
use swarm_ingest::load::why_none;
use swarm_ingest::{PoseSource, QualityReport, RecordingTiming, TimingOrigin, ingest};
use swarm_sim::Scenario;

use swarm_ingest::load::{ingest_options, no_robots};

/// What `swarmtwin bag check` checks.
#[derive(Debug, Clone)]
pub struct CheckSettings {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// The scenario the bag was recorded in.
    pub scenario: String,
    /// Where robot poses come from.
    pub source: PoseSource,
    /// Print one JSON object instead of a report.
    pub json: bool,
}

/// What `bag check --json` prints.
#[derive(Debug, Serialize)]
pub struct CheckReport {
    /// The bag.
    pub bag: String,
    /// Messages read (every record's CRC checked).
    pub messages: u64,
    /// Demonstrations that ingestion produced.
    pub demonstrations: usize,
    /// SHA-256 of the demonstrations' cells (JSON), to compare two bags of the
    /// same trajectories recorded by different tools.
    pub demonstrations_digest: String,
    /// The quality report (its `timing` says how the poses were resampled).
    pub quality: QualityReport,
}

/// Checks a bag: every record readable, and ingestion's quality report.
pub fn check_bag(
    bag_path: &Path,
    scenario: &Scenario,
    source: &PoseSource,
) -> anyhow::Result<CheckReport> {
    let bag = Bag::open(bag_path)?;
    let messages = bag.read(Damage::Refuse, |_| Ok(()))?.messages;
    let options = ingest_options(source)?;
    let (demos, quality) = ingest(&bag, scenario, &options)?;
    if quality.robots.is_empty() {
        return Err(no_robots(&bag, bag_path, source).into());
    }
    Ok(CheckReport {
        bag: bag_path.display().to_string(),
        messages,
        demonstrations: demos.len(),
        demonstrations_digest: swarm_learn::model::content_hash(
            serde_json::to_string(&demos.iter().map(|d| &d.cells).collect::<Vec<_>>())?.as_bytes(),
        ),
        quality,
    })
}

/// The timing line: what the poses were resampled with, and where it came from.
fn timing_line(t: &RecordingTiming) -> String {
    let origin = match t.origin {
        TimingOrigin::Pinned => "pinned by the scenario".to_string(),
        TimingOrigin::ScenarioFits => match &t.inferred {
            Some(i) => format!(
                "the scenario's, which fit the poses: inferred {:.3} s, phase {:.3} s from {} moves",
                i.control_period_s, i.phase_s, i.moves
            ),
            None => "the scenario's, which fit the poses".into(),
        },
        TimingOrigin::Inferred => match &t.inferred {
            Some(i) => format!("inferred from {} moves", i.moves),
            None => "inferred".into(),
        },
        TimingOrigin::ScenarioFallback => {
            "the scenario's: too few moves to infer the swarm's own".into()
        }
    };
    let fit = t.hover_share.map_or("no sample taken".into(), |h| {
        format!(
            "{:.1}% of samples taken while every robot hovered",
            100.0 * h
        )
    });
    format!(
        "timing: control period {:.3} s, phase {:.3} s after each episode's start, {} steps per episode ({origin}); {fit}",
        t.control_period_s, t.phase_s, t.steps
    )
}

/// Prints the human-readable report.
fn print_report(r: &CheckReport, scenario: &Scenario) {
    let q = &r.quality;
    println!(
        "{}: {} messages, every record readable and its CRC sound",
        r.bag, r.messages
    );
    println!(
        "robots: {}",
        q.poses_per_robot
            .iter()
            .map(|(robot, n)| format!("{robot} ({n} poses)"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!("{}", timing_line(&q.timing));
    if q.timing.steps != scenario.episode.steps {
        println!(
            "  the episodes are {} steps long, scenario `{}` has {}: `swarmtwin scenario from-bag` writes a scenario for this swarm",
            q.timing.steps, scenario.name, scenario.episode.steps
        );
    }
    println!(
        "episodes: {} found ({}), {} complete demonstrations",
        q.episodes_found,
        if q.used_markers {
            "split at /arena/episode"
        } else {
            "no markers: split where the poses pause or the swarm resets"
        },
        q.episodes_kept
    );
    println!(
        "gaps: {}  jumps: {}  missing robots: {}  extra robots: {}  off the arena: {}  shared cells: {}  non-finite poses: {}  out-of-order stamps: {}  undecodable: {}  ambiguous actions: {}{}",
        q.gaps.len(),
        q.jumps,
        q.missing_robots.len(),
        q.extra_robots,
        q.off_arena,
        q.shared_cells,
        q.non_finite,
        q.out_of_order,
        q.undecodable,
        q.ambiguous_actions,
        if q.entities_mismatch {
            "  /arena/entities differs from the scenario!"
        } else {
            ""
        }
    );
    if q.ambiguous_actions > 0 {
        println!(
            "(ambiguous actions are stays that a blocked move would explain as well: normal for a swarm that clusters; not an error)"
        );
    }
    for (topic, u) in &q.undecodable_topics {
        println!(
            "  undecodable: {topic}: {} messages, the first: {}",
            u.count, u.first_error
        );
    }
    for w in &q.warnings {
        println!("  warning: {w}");
    }
    for g in q.gaps.iter().take(10) {
        println!(
            "  gap: robot {} episode {} step {}",
            g.robot, g.episode, g.step
        );
    }
}

/// `swarmtwin bag check`.
pub fn check(args: &CheckSettings) -> anyhow::Result<()> {
    let scenario = Scenario::resolve(&args.scenario)?;
    let r = check_bag(&args.bag, &scenario, &args.source)?;
    if args.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        print_report(&r, &scenario);
    }
    if r.demonstrations == 0 {
        anyhow::bail!("{}: {}", r.bag, why_none(&r.quality));
    }
    Ok(())
}
