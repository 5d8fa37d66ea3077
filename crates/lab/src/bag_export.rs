//! `swarmtwin bag export`: a bag's ingested demonstrations as CSV or JSON, for
//! pandas and numpy.
//!
//! CSV: one row per episode, control step and agent:
//! `episode,step,agent,robot,x,y,action,jump,ambiguous`. `x`, `y` are the agent's
//! cell at that step (step 0 is the start); `action` is the action inferred from
//! this cell to the next (0 stay, then the moves of `swarm_sim::ACTION_DELTAS`),
//! empty on an episode's last step and where no single action explains the move;
//! `jump` is 1 where the agent moved more than one cell; `ambiguous` is 1 for a
//! stay that a blocked move explains as well.
//!
//! JSON: one object with the bag, the scenario, the timing the poses were
//! resampled with, the robots in agent order, the quality report and
//! `demonstrations`: `[{"episode", "cells": [step][agent][x, y], "actions":
//! [step][agent] (null for a jump), "ambiguous": [step][agent]}]`, so that
//! `numpy.array(d["cells"])` has shape `(steps + 1, agents, 2)`. For a swarm
//! that does not hover (`timing = "sampled"`) each also holds `"positions_m":
//! [step][agent][x, y]`, the poses sampled (metres, world frame) that its
//! cells were walked from.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;
use swarm_bags::Bag;
use swarm_ingest::{Demonstration, PoseSource, QualityReport, ingest};
use swarm_sim::Scenario;

use swarm_ingest::load::{ingest_options, no_robots};

/// What `swarmtwin bag export` writes.
#[derive(Debug, Clone)]
pub struct ExportSettings {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// The scenario the bag was recorded in.
    pub scenario: String,
    /// Where robot poses come from.
    pub source: PoseSource,
    /// The file to write: `.csv` or `.json` (must not exist).
    pub out: PathBuf,
}

/// The file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Csv,
    Json,
}

impl Format {
    /// The format `out`'s extension names.
    fn of(out: &Path) -> anyhow::Result<Self> {
        match out.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("csv") => Ok(Self::Csv),
            Some(e) if e.eq_ignore_ascii_case("json") => Ok(Self::Json),
            _ => anyhow::bail!(
                "--out {}: name a .csv or a .json file (the extension chooses the format)",
                out.display()
            ),
        }
    }
}

/// The JSON document.
#[derive(Debug, Serialize)]
struct Document<'a> {
    bag: String,
    scenario: &'a str,
    timing: &'a swarm_ingest::RecordingTiming,
    robots: &'a [String],
    quality: &'a QualityReport,
    demonstrations: Vec<DemoJson<'a>>,
}

/// One demonstration in the JSON document.
#[derive(Debug, Serialize)]
struct DemoJson<'a> {
    episode: u32,
    cells: Vec<Vec<[i16; 2]>>,
    actions: &'a [Vec<Option<u8>>],
    ambiguous: &'a [Vec<bool>],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    positions_m: &'a [Vec<[f64; 2]>],
}

/// The CSV text of `demos`, agents named by `robots`.
pub fn csv(demos: &[Demonstration], robots: &[String]) -> String {
    let mut out = String::from("episode,step,agent,robot,x,y,action,jump,ambiguous\n");
    for d in demos {
        for (step, row) in d.cells.iter().enumerate() {
            for (agent, cell) in row.iter().enumerate() {
                let action = d.actions.get(step).map(|a| a[agent]);
                let flag = |b: bool| if b { "1" } else { "0" };
                let (action, jump) = match action {
                    Some(Some(a)) => (a.to_string(), "0"),
                    Some(None) => (String::new(), "1"),
                    None => (String::new(), ""),
                };
                let ambiguous = d
                    .ambiguous
                    .get(step)
                    .and_then(|a| a.get(agent))
                    .map_or("", |&b| flag(b));
                let robot = robots.get(agent).map_or("", String::as_str);
                // Infallible: writing to a String.
                let _ = writeln!(
                    out,
                    "{},{step},{agent},{robot},{},{},{action},{jump},{ambiguous}",
                    d.episode, cell.x, cell.y
                );
            }
        }
    }
    out
}

/// The JSON text of `demos` as [`Document`].
fn json(
    args: &ExportSettings,
    scenario: &Scenario,
    demos: &[Demonstration],
    quality: &QualityReport,
) -> anyhow::Result<String> {
    let doc = Document {
        bag: args.bag.display().to_string(),
        scenario: &scenario.name,
        timing: &quality.timing,
        robots: &quality.robots,
        quality,
        demonstrations: demos
            .iter()
            .map(|d| DemoJson {
                episode: d.episode,
                cells: d
                    .cells
                    .iter()
                    .map(|row| row.iter().map(|c| [c.x, c.y]).collect())
                    .collect(),
                actions: &d.actions,
                ambiguous: &d.ambiguous,
                positions_m: &d.positions_m,
            })
            .collect(),
    };
    Ok(serde_json::to_string(&doc)?)
}

/// What `bag export` wrote.
#[derive(Debug, Clone, Copy)]
pub struct Exported {
    /// Demonstrations written.
    pub demonstrations: usize,
    /// Episodes ingestion found.
    pub episodes_found: usize,
    /// Control steps per episode.
    pub steps: u32,
    /// Seconds per control step.
    pub control_period_s: f64,
    /// Robots per demonstration.
    pub robots: usize,
}

/// The line `bag export` prints for what it wrote to `out`.
pub fn exported_line(e: &Exported, out: &Path) -> String {
    format!(
        "wrote {} demonstrations ({} episodes found, {} steps of {:.3} s, {} robots) to {}",
        e.demonstrations,
        e.episodes_found,
        e.steps,
        e.control_period_s,
        e.robots,
        out.display()
    )
}

/// `swarmtwin bag export`.
pub fn export(args: &ExportSettings) -> anyhow::Result<Exported> {
    let format = Format::of(&args.out)?;
    if args.out.exists() {
        anyhow::bail!(
            "{} already exists; choose another --out (nothing was overwritten)",
            args.out.display()
        );
    }
    let scenario = Scenario::resolve(&args.scenario)?;
    let bag = Bag::open(&args.bag)?;
    let options = ingest_options(&args.source)?;
    let (demos, quality) = ingest(&bag, &scenario, &options)
        .with_context(|| format!("ingesting {}", args.bag.display()))?;
    if quality.robots.is_empty() {
        return Err(no_robots(&bag, &args.bag, &args.source).into());
    }
    if !quality.doubts.is_empty() {
        anyhow::bail!(
            "{}: {}; nothing written (see `swarmtwin bag check`)",
            args.bag.display(),
            swarm_ingest::load::doubts_text(&quality.doubts)
        );
    }
    if demos.is_empty() {
        anyhow::bail!(
            "{}: {}; nothing written (see `swarmtwin bag check`)",
            args.bag.display(),
            swarm_ingest::load::why_none(&quality)
        );
    }
    let text = match format {
        Format::Csv => csv(&demos, &quality.robots),
        Format::Json => json(args, &scenario, &demos, &quality)?,
    };
    std::fs::write(&args.out, text).with_context(|| format!("writing {}", args.out.display()))?;
    Ok(Exported {
        demonstrations: demos.len(),
        episodes_found: quality.episodes_found,
        steps: quality.timing.steps,
        control_period_s: quality.timing.control_period_s,
        robots: quality.robots.len().min(scenario.n_agents()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_sim::Cell;

    #[test]
    fn csv_rows_name_every_cell_action_and_flag() {
        let demo = Demonstration {
            episode: 7,
            cells: vec![
                vec![Cell::new(0, 0), Cell::new(3, 3)],
                vec![Cell::new(1, 0), Cell::new(3, 3)],
                vec![Cell::new(3, 0), Cell::new(3, 3)],
            ],
            actions: vec![
                vec![Cell::new(0, 0).action_to(Cell::new(1, 0)), Some(0)],
                vec![None, Some(0)],
            ],
            ambiguous: vec![vec![false, true], vec![false, false]],
            positions_m: Vec::new(),
        };
        let text = csv(&[demo], &["cf1".into(), "cf2".into()]);
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(rows.len(), 1 + 3 * 2);
        assert_eq!(
            rows[0],
            "episode,step,agent,robot,x,y,action,jump,ambiguous"
        );
        let right = Cell::new(0, 0).action_to(Cell::new(1, 0)).unwrap();
        assert_eq!(rows[1], format!("7,0,0,cf1,0,0,{right},0,0"));
        assert_eq!(rows[2], "7,0,1,cf2,3,3,0,0,1");
        assert_eq!(rows[3], "7,1,0,cf1,1,0,,1,0");
        // The last step has no action after it.
        assert_eq!(rows[5], "7,2,0,cf1,3,0,,,");
    }

    #[test]
    fn the_extension_chooses_the_format() {
        assert_eq!(Format::of(Path::new("a/demos.csv")).unwrap(), Format::Csv);
        assert_eq!(Format::of(Path::new("demos.JSON")).unwrap(), Format::Json);
        let err = Format::of(Path::new("demos.parquet")).unwrap_err();
        assert!(err.to_string().contains(".csv or a .json"), "{err}");
    }
}
