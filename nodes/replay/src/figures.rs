//! The report's PNGs: `traces.png` (the first episode, observed swarm and twin
//! side by side), `coverage.png` (cell-visit heat maps) and `metrics.png` (the
//! published metrics over the replay).

use std::path::Path;

use swarm_figures::charts::{HeatMap, TracePanel, heat_maps, traces};
use swarm_figures::plot::{Series, line_charts};
use swarm_sim::tracks::{Track, visit_counts};
use swarm_sim::{Cell, MotionWorld, Scenario};

use crate::metrics::StepMetrics;
use crate::report::{Flown, ReplayReport};

/// traces.png, coverage.png and metrics.png in `out`.
pub(crate) fn figures(
    out: &Path,
    scenario: &Scenario,
    report: &ReplayReport,
    flown: &Flown,
) -> anyhow::Result<()> {
    let marks = swarm_figures::charts::marks(scenario);
    traces_figure(out, scenario, report, flown, &marks)?;
    coverage_figure(out, scenario, report, flown, marks)?;
    metrics_figure(out, scenario, report)
}

/// traces.png: the first episode's observed cells and the twin's positions,
/// in metres, with the fixed entities marked.
fn traces_figure(
    out: &Path,
    scenario: &Scenario,
    report: &ReplayReport,
    flown: &Flown,
    marks: &[(u16, u16, &'static str)],
) -> anyhow::Result<()> {
    let world = MotionWorld::new(scenario);
    let map = world.map();
    let metre_marks: Vec<(f64, f64, &'static str)> = marks
        .iter()
        .map(|&(x, y, m)| {
            let (cx, cy) = map.centre(Cell::new(x as i16, y as i16));
            (cx, cy, m)
        })
        .collect();
    let (Some(observed), Some(twin)) = (flown.observed.first(), flown.twin_positions.first())
    else {
        return Ok(());
    };
    let n = scenario.n_agents();
    let observed_tracks = (0..n)
        .map(|a| observed.iter().map(|row| map.centre(row[a])).collect())
        .collect();
    let twin_tracks = twin
        .iter()
        .map(|t| t.iter().map(|p| (p.x, p.y)).collect())
        .collect();
    traces(
        &out.join("traces.png"),
        &format!(
            "{}: episode 1, observed swarm and twin (dot: start)",
            scenario.name
        ),
        scenario.motion.arena_bounds(),
        &[
            TracePanel {
                title: format!("observed swarm ({})", report.against),
                tracks: observed_tracks,
                marks: metre_marks.clone(),
            },
            TracePanel {
                title: "twin (learned policy)".into(),
                tracks: twin_tracks,
                marks: metre_marks,
            },
        ],
    )?;
    Ok(())
}

/// coverage.png: cell visits of both swarms over every episode.
fn coverage_figure(
    out: &Path,
    scenario: &Scenario,
    report: &ReplayReport,
    flown: &Flown,
    marks: Vec<(u16, u16, &'static str)>,
) -> anyhow::Result<()> {
    let heat = |title: &str, tracks: &[Track]| HeatMap {
        title: title.into(),
        width: scenario.grid.width,
        height: scenario.grid.height,
        counts: visit_counts(scenario, tracks),
        marks: marks.clone(),
    };
    heat_maps(
        &out.join("coverage.png"),
        &format!(
            "{}: cells visited in {} episode(s) (marks: fixed entities)",
            scenario.name, report.episodes
        ),
        &[
            heat("observed swarm", &flown.observed),
            heat("twin", &flown.twin),
        ],
    )?;
    Ok(())
}

/// metrics.png: returns so far, feature distance and coverage overlap at every
/// control step, the episodes one after another.
fn metrics_figure(out: &Path, scenario: &Scenario, report: &ReplayReport) -> anyhow::Result<()> {
    let steps: Vec<f64> = (0..report.metrics.len()).map(|k| k as f64 + 1.0).collect();
    let series = |f: &dyn Fn(&StepMetrics) -> Option<f64>| -> Vec<(f64, f64)> {
        steps
            .iter()
            .zip(&report.metrics)
            .filter_map(|(&x, m)| f(m).map(|y| (x, y)))
            .collect()
    };
    let returns = [
        Series {
            label: "twin",
            points: series(&|m| Some(m.twin_return)),
        },
        Series {
            label: "observed swarm",
            points: series(&|m| Some(m.observed_return)),
        },
    ];
    let distance = [Series {
        label: "twin to observed",
        points: series(&|m| m.feature_distance),
    }];
    let overlap_series = [Series {
        label: "twin and observed",
        points: series(&|m| Some(m.coverage_overlap)),
    }];
    line_charts(
        &out.join("metrics.png"),
        &format!("{}: /compare/metrics over the replay", scenario.name),
        "control step (episodes one after another)",
        &[
            ("true return so far in the episode", &returns),
            ("feature distance (sliced W1)", &distance),
            ("coverage overlap", &overlap_series),
        ],
    )
}
