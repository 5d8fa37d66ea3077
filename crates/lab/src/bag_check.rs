//! `swarmtwin bag check`: every record read with its CRC, the poses ingested
//! into demonstrations, and what was found: the timing the poses were resampled
//! with, gaps, jumps, missing and extra robots, bad values, and what a foreign
//! bag's schemas say. It fails (exit 1) when no complete demonstration can be
//! made, or when the timing or the episodes are in doubt, saying why and what
//! to pin.

use std::path::Path;

use serde::Serialize;
use swarm_bags::{Bag, Damage};
use swarm_ingest::{PoseSource, QualityReport, RecordingTiming, Split, TimingOrigin, ingest};
use swarm_sim::Scenario;

use swarm_ingest::load::{ingest_options, no_robots};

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
/// How well the fitted grid explains the swarm's move events.
fn fit_of(i: &swarm_ingest::InferredTiming) -> String {
    format!(
        "{} of {} move events on the grid, {:.3} s from their goals (RMS)",
        i.explained, i.events, i.residual_s
    )
}

fn timing_line(t: &RecordingTiming) -> String {
    let origin = match t.origin {
        TimingOrigin::Pinned => "pinned by the scenario".to_string(),
        TimingOrigin::ScenarioFits => match &t.inferred {
            Some(i) => format!(
                "the scenario's, which fit the poses: inferred {:.3} s, phase {:.3} s from {} moves, {}",
                i.control_period_s,
                i.phase_s,
                i.moves,
                fit_of(i)
            ),
            None => "the scenario's, which fit the poses".into(),
        },
        TimingOrigin::Inferred => match &t.inferred {
            Some(i) => format!("inferred from {} moves, {}", i.moves, fit_of(i)),
            None => "inferred".into(),
        },
        TimingOrigin::ScenarioFallback => {
            "the scenario's: too few moves to infer the swarm's own".into()
        }
        TimingOrigin::Sampled => {
            "sampled by the scenario: the nearest cell of each robot's pose".into()
        }
    };
    let fit = t
        .hover_share
        .filter(|_| t.origin != TimingOrigin::Sampled)
        .map_or("no hover checked".into(), |h| {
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

/// The human-readable report of `bag check`.
pub fn report_text(r: &CheckReport) -> String {
    use std::fmt::Write as _;
    let q = &r.quality;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {} messages, every record readable and its CRC sound",
        r.bag, r.messages
    );
    // In agent order (the number in each name), then any robot beyond them.
    let extra = q.poses_per_robot.keys().filter(|r| !q.robots.contains(r));
    let _ = writeln!(
        out,
        "robots: {}",
        q.robots
            .iter()
            .chain(extra)
            .map(|robot| {
                let n = q.poses_per_robot.get(robot).copied().unwrap_or(0);
                format!("{robot} ({n} poses)")
            })
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(out, "{}", timing_line(&q.timing));
    let split = if q.used_markers {
        "split at /arena/episode".to_string()
    } else if q.splits.is_empty() {
        "no markers, and no pause, reset, flight or landing between runs".to_string()
    } else {
        format!("no markers: split at {}", splits_text(&q.splits))
    };
    let _ = writeln!(
        out,
        "episodes: {} found ({split}), {} complete demonstrations",
        q.episodes_found, q.episodes_kept
    );
    let _ = writeln!(
        out,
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
    if let Some(d) = &q.discretised {
        let _ = writeln!(
            out,
            "read onto cells of {:.3} m every {:.2} s: {} samples of a robot (every step and the start); {} ({:.1}%) lagged behind a pose more than one move away and caught up later (at most {} moves behind), {} found their nearest cell or the way to it held by another robot and stood apart (no two share a cell); a pose lay {:.3} m from its cell's centre on average",
            d.cell_m[0],
            d.period_s,
            d.agent_steps,
            d.catch_up,
            100.0 * d.catch_up_share(),
            d.max_lag,
            d.held,
            d.mean_offset_m
        );
    }
    if let Some((episode, steps)) = q.off_the_fit.first() {
        let _ = writeln!(
            out,
            "  off the fit: {} episodes left out, their cells disagreeing with the robots' moves on the grid of goals (first: episode {episode}, at {steps} steps)",
            q.off_the_fit.len()
        );
    }
    if q.ambiguous_actions > 0 {
        let _ = writeln!(
            out,
            "(ambiguous actions are stays that a blocked move would explain as well: normal for a swarm that clusters; not an error)"
        );
    }
    for (topic, u) in &q.undecodable_topics {
        let _ = writeln!(
            out,
            "  undecodable: {topic}: {} messages, the first: {}",
            u.count, u.first_error
        );
    }
    for w in &q.warnings {
        let _ = writeln!(out, "  warning: {w}");
    }
    for d in &q.doubts {
        let _ = writeln!(out, "  in doubt: {}\n    pin: {}", d.what, d.pin);
    }
    for g in q.gaps.iter().take(10) {
        let _ = writeln!(
            out,
            "  gap: robot {} episode {} step {}",
            g.robot, g.episode, g.step
        );
    }
    if q.gaps.len() > 10 {
        let _ = writeln!(
            out,
            "  ... and {} more gaps (`--json` lists every one)",
            q.gaps.len() - 10
        );
    }
    out
}

/// "2 flights to the next starts and a landing": what ended the episodes.
fn splits_text(splits: &[Split]) -> String {
    let mut counts: Vec<(Split, usize)> = Vec::new();
    for &s in splits {
        match counts.iter_mut().find(|c| c.0 == s) {
            Some(c) => c.1 += 1,
            None => counts.push((s, 1)),
        }
    }
    let parts: Vec<String> = counts
        .iter()
        .map(|&(s, n)| format!("{n} x {}", s.describe()))
        .collect();
    parts.join(", ")
}
