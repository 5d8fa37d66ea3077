//! `scenario from-bag --discretise`: a scenario for a swarm that does not
//! hover between moves (a flock, a formation flight), read onto cells of a
//! chosen size every chosen period (`[episode] timing = "sampled"`). Where
//! the cell or the period is not given, it is suggested from the poses: the
//! robots' median spacing, and at most about one cell per step in nine of ten
//! along the axes.

use std::fmt::Write as _;
use std::path::Path;

use swarm_ingest::{Lattice, Survey};
use swarm_sim::MotionConfig;

use super::{
    Discretise, REWARD_TABLE, agents_table, centiseconds, entities_table, motion_table, sized,
};

/// What `scenario from-bag` says of a swarm that does not hover, and the
/// command that reads it onto cells.
pub(super) fn continuous_text(bag: &Path, s: &Survey) -> String {
    let share = 100.0 * s.hover_share.unwrap_or(0.0);
    let Some(flow) = s.flow else {
        return format!(
            "the robots hovered {share:.1}% of the time recorded: {}",
            swarm_ingest::timing::CONTINUOUS
        );
    };
    let cell = flow.suggested_cell_m();
    format!(
        "the robots hovered {share:.1}% of the time recorded, moving at a median {:.2} m/s: {}. Such a swarm can be read onto cells, each robot's nearest cell at every control step, losing what it does within a cell and between steps (the twin is then judged against the poses in metres). For cells of {cell:.2} m (the robots' median spacing{}), at most about one cell per step in nine steps of ten (their 90th percentile of speed along the axes, {:.2} m/s) is a period of {:.1} s: `swarmtwin scenario from-bag {} --discretise` (add `--cell M --period S` to choose them)",
        flow.median_speed_mps,
        swarm_ingest::timing::CONTINUOUS,
        flow.median_neighbour_m
            .map_or(String::new(), |d| format!(", {d:.2} m")),
        flow.p90_axis_speed_mps,
        flow.suggested_period_s(cell),
        bag.display()
    )
}

/// The cells and the period: as given, else suggested from the poses.
fn chosen(bag: &Path, s: &Survey, d: Discretise) -> anyhow::Result<(f64, f64)> {
    let flow = s.flow;
    let cell = match (d.cell_m, flow) {
        (Some(c), _) => c,
        (None, Some(f)) => f.suggested_cell_m(),
        (None, None) => anyhow::bail!(
            "{}: the robots' poses are too few or too sparse to suggest a cell (no half second of one robot's poses); give --cell",
            bag.display()
        ),
    };
    let period = match (d.period_s, flow) {
        (Some(p), _) => p,
        (None, Some(f)) => f.suggested_period_s(cell),
        (None, None) => anyhow::bail!(
            "{}: the robots' poses are too few to suggest a period; give --period",
            bag.display()
        ),
    };
    if !(cell.is_finite() && cell > 0.0) {
        anyhow::bail!("--cell {cell} must be a positive number of metres");
    }
    if !(period.is_finite() && period > 0.0) {
        anyhow::bail!("--period {period} must be a positive number of seconds");
    }
    Ok((cell, period))
}

/// The grid of `cell`-metre cells covering every pose: its corner at
/// `origin`, or on whole cells from the world's origin below every pose.
fn grid_of(bag: &Path, s: &Survey, cell: f64, origin: Option<[f64; 2]>) -> anyhow::Result<Lattice> {
    let [x0, _, y0, _] = s.extent_m;
    if !(x0.is_finite() && y0.is_finite()) {
        anyhow::bail!("{}: no robot pose to lay a grid under", bag.display());
    }
    let corner = origin.unwrap_or([(x0 / cell).floor() * cell, (y0 / cell).floor() * cell]);
    let lattice = Lattice {
        cell_x_m: cell,
        cell_y_m: cell,
        width: 1,
        height: 1,
        origin_m: corner,
    }
    .covering(s.extent_m);
    if lattice.origin_m != corner {
        anyhow::bail!(
            "--origin {},{} lies inside what {} shows: robots were seen from ({x0:.3}, {y0:.3}) m on; give a corner at or below that",
            corner[0],
            corner[1],
            bag.display()
        );
    }
    Ok(lattice)
}

/// The scenario file's text for the swarm `s` recorded in `bag`, read onto
/// cells as `d` says, on a grid of `grid` cells from `origin` where given.
pub(super) fn sampled_text(
    bag: &Path,
    s: &Survey,
    name: &str,
    d: Discretise,
    (grid, origin): (Option<(u16, u16)>, Option<[f64; 2]>),
) -> anyhow::Result<String> {
    if s.robots.is_empty() {
        anyhow::bail!(
            "{}: no robot poses found; name the robots' topics with --topics, --tf or --odom",
            bag.display()
        );
    }
    let (cell, period) = chosen(bag, s, d)?;
    let Some(episode_s) = s.episode_s else {
        anyhow::bail!("{}: no episode with poses", bag.display());
    };
    let steps = (episode_s / period + 1e-6).floor() as u32;
    if steps == 0 {
        anyhow::bail!(
            "{}: the episodes last {episode_s:.1} s, less than one period of {period} s; choose a shorter --period",
            bag.display()
        );
    }
    let lattice = sized(bag, s, &grid_of(bag, s, cell, origin)?, grid, None)?;
    let needed = s.robots.len() + s.entities.as_ref().map_or(0, Vec::len);
    if usize::from(lattice.width) * usize::from(lattice.height) < needed {
        anyhow::bail!(
            "cells of {cell} m give a {} x {} grid over the poses, too few cells for {} robots and {} fixed entities; choose a smaller --cell",
            lattice.width,
            lattice.height,
            s.robots.len(),
            needed - s.robots.len()
        );
    }
    let flow = s.flow;
    let hover_m = flow.map_or(MotionConfig::default().hover_height_m, |f| {
        f.median_height_m
    });
    let speed = flow.map_or(String::new(), |f| {
        format!(
            " The robots moved at a median {:.2} m/s ({:.2} m/s along the axes): about {:.1} cells a step.",
            f.median_speed_mps,
            f.median_axis_speed_mps,
            f.median_axis_speed_mps * period / cell
        )
    });
    let hovered = 100.0 * s.hover_share.unwrap_or(0.0);
    let mut out = String::new();
    let _ = write!(
        out,
        "# A scenario for the swarm recorded in {bag}, written by `swarmtwin scenario\n# from-bag --discretise`. The robots hovered {hovered:.1}% of the time: they do not\n# move cell to cell, so ingestion reads each robot's pose every control period\n# as its nearest cell of {cell:.3} m ([episode] timing = \"sampled\"), one move a\n# step as the grid world moves; `bag check` counts the steps where that lagged.\n#{speed}\n# What a robot does within a cell and between steps is lost to the learner;\n# `replay` judges the twin against the recorded poses in metres.\n# Choose the reward the swarm is judged by in [reward].\nname = \"{name}\"\ndescription = \"the swarm recorded in {bag}, read onto cells of {cell:.3} m every {period} s\"\n\n[grid]\n# Cells along x and y covering every pose{}.\nwidth = {}\nheight = {}\n\n",
        if grid.is_some() {
            " (set by --grid)"
        } else {
            " and the fixed entities"
        },
        lattice.width,
        lattice.height,
        bag = bag.display(),
    );
    out.push_str(&agents_table(s, &lattice));
    out.push_str(&entities_table(s, &lattice, hover_m));
    let _ = write!(
        out,
        "\n[episode]\nsteps = {steps} # control steps per episode: the median episode ({episode_s:.1} s, of {}) over the period\n# \"sampled\": each robot's nearest cell every control_period_s from takeoff_s\n# after each episode's start, for a swarm that does not hover between moves.\ntiming = \"sampled\"\n\n",
        s.episodes
    );
    out.push_str(REWARD_TABLE);
    out.push('\n');
    let timing = format!(
        "control_period_s = {:.2} # seconds between samples: the twin's control period\ntakeoff_s = 0.00 # the first sample at each episode's start",
        centiseconds(period)
    );
    out.push_str(&motion_table(s, &lattice, &timing, hover_m));
    // The twin must cross a cell within a period to keep the walk's pace.
    let defaults = MotionConfig::default();
    let pace = cell / period;
    if 2.0 * pace > defaults.max_speed_m_s {
        let _ = writeln!(
            out,
            "max_speed_m_s = {:.2} # twice a cell per period, so the twin keeps the pace",
            2.0 * pace
        );
    }
    let gain = 5.0 / period;
    if gain > defaults.position_gain_per_s {
        let _ = writeln!(
            out,
            "position_gain_per_s = {gain:.2} # settles on a cell within a period\nmax_accel_m_s2 = {:.2}",
            (8.0 * pace / period).max(defaults.max_accel_m_s2)
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_ingest::FlowSummary;
    use swarm_sim::{Scenario, Timing};

    /// Five robots of a flock in a centred arena, never hovering.
    fn flock() -> Survey {
        Survey {
            robots: (1..=5).map(|i| format!("cf{i}")).collect(),
            episodes: 2,
            used_markers: true,
            timing: None,
            lattice: None,
            lattice_problem: Some("no robot ever hovered".into()),
            entities: None,
            hover_height_m: None,
            extent_m: [-1.12, 1.08, -0.97, 1.13],
            pose_rate_hz: Some(100.0),
            messages: 1000,
            moves: 0,
            doubts: Vec::new(),
            hover_share: Some(0.0),
            flow: Some(FlowSummary {
                median_speed_mps: 0.25,
                median_axis_speed_mps: 0.32,
                p90_axis_speed_mps: 0.5,
                median_neighbour_m: Some(0.14),
                median_height_m: 0.8,
                windows: 900,
            }),
            episode_s: Some(123.0),
        }
    }

    #[test]
    fn a_flock_is_refused_plainly_with_the_discretisation_offered() {
        let s = flock();
        assert!(s.continuous());
        let text = continuous_text(Path::new("runs/flock"), &s);
        assert!(text.contains("do not hover between moves"), "{text}");
        assert!(
            text.contains("cells of 0.15 m") && text.contains("period of 0.3 s"),
            "{text}"
        );
        assert!(
            text.contains("`swarmtwin scenario from-bag runs/flock --discretise`"),
            "{text}"
        );
        let err = super::super::scenario_text(Path::new("runs/flock"), &s, "f", None, None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("--discretise"), "{err}");
    }

    #[test]
    fn the_discretised_scenario_validates_on_cells_covering_every_pose() {
        let s = flock();
        let suggested = sampled_text(Path::new("f"), &s, "f", Discretise::default(), (None, None));
        let sc = Scenario::from_toml(&suggested.unwrap(), "from-bag").unwrap();
        assert_eq!(sc.episode.timing, Timing::Sampled);
        assert_eq!(sc.n_agents(), 5);
        assert_eq!(sc.motion.control_period_s, 0.3);
        assert_eq!(sc.episode.steps, 410);
        let map = swarm_sim::GridMap::of(&sc);
        assert!((map.cell_x_m - 0.15).abs() < 1e-9);
        // The corner on whole cells from the world's origin, below every pose.
        assert!((map.origin_m[0] + 1.2).abs() < 1e-9 && (map.origin_m[1] + 1.05).abs() < 1e-9);
        assert!(map.origin_m[0] + f64::from(map.width) * map.cell_x_m >= 1.08);
        assert!((sc.motion.hover_height_m - 0.8).abs() < 1e-9);
        // The twin can cross a cell within a period.
        assert!(sc.motion.max_speed_m_s >= 2.0 * 0.15 / 0.3 - 1e-9);
        // Chosen by hand, in the lab's arena.
        let d = Discretise {
            cell_m: Some(0.3),
            period_s: Some(1.0),
        };
        let chosen = sampled_text(
            Path::new("f"),
            &s,
            "f",
            d,
            (Some((10, 10)), Some([-1.5, -1.5])),
        );
        let sc = Scenario::from_toml(&chosen.unwrap(), "from-bag").unwrap();
        assert_eq!((sc.grid.width, sc.grid.height), (10, 10));
        assert_eq!(sc.motion.arena_origin_m, [-1.5, -1.5]);
        assert_eq!((sc.motion.control_period_s, sc.episode.steps), (1.0, 123));
        // A corner inside the poses is refused.
        let inside = sampled_text(Path::new("f"), &s, "f", d, (None, Some([-1.0, -1.5])));
        assert!(inside.unwrap_err().to_string().contains("inside what"));
    }
}
