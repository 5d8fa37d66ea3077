//! `swarmtwin scenario from-bag`: a scenario file for a swarm nobody here wrote,
//! read from one of its recordings.
//!
//! What the poses tell, the file says: the robots, the grid and the arena (where
//! the robots hover: cell centres `(i + 0.5) * cell` from the arena's corner at
//! (0, 0)), the fixed entities of `/arena/entities` (or none), the control period,
//! the phase of the step grid (take-off or none), the episode length and the pose
//! rate. What they cannot tell is left for the user, with a comment: the reward
//! the swarm is judged by (written as aggregation until chosen) and the agents'
//! perception range (written as the whole grid).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use swarm_bags::Bag;
use swarm_ingest::{InferredTiming, Lattice, PoseSource, Survey, survey};
use swarm_sim::{MotionConfig, Scenario};

use swarm_ingest::load::ingest_options;

mod sampled;

/// What `swarmtwin scenario from-bag` reads and writes.
#[derive(Debug, Clone)]
pub struct FromBagSettings {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// Where robot poses come from.
    pub source: PoseSource,
    /// The scenario file to write (must not exist); stdout without it.
    pub out: Option<PathBuf>,
    /// The scenario's name (default: the bag's file or folder name).
    pub name: Option<String>,
    /// Cells along x and y, when the arena is larger than what the robots were
    /// seen in (default: the cells they were seen in and the fixed entities').
    pub grid: Option<(u16, u16)>,
    /// The arena's corner of least x and y, world frame, metres, when it lies
    /// beyond what the robots were seen in (default: the corner of the cells
    /// seen, or the world's origin where the cells line up with it).
    pub origin: Option<[f64; 2]>,
    /// Read a swarm that does not hover onto cells (`timing = "sampled"`):
    /// the cell and period, each suggested from the poses where not given.
    pub discretise: Option<Discretise>,
}

/// `--discretise`: the cells and the period to read a swarm that does not
/// hover onto (`None`: suggested from the robots' spacing and speed).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Discretise {
    /// The cells' side, metres.
    pub cell_m: Option<f64>,
    /// Seconds between samples (the control period).
    pub period_s: Option<f64>,
}

/// What `scenario from-bag` wrote: the scenario file's text (in `--out`, when
/// given) and the scenario it validates as.
#[derive(Debug, Clone)]
pub struct FromBag {
    /// The TOML text.
    pub text: String,
    /// The scenario it reads as.
    pub scenario: Scenario,
}

/// The line `scenario from-bag --out FILE` prints.
pub fn written_line(out: &Path, scenario: &Scenario) -> String {
    format!(
        "wrote {}: {} robots on a {} x {} grid, {} fixed entities, {} steps of {:.2} s after {:.2} s; choose the reward in [reward]",
        out.display(),
        scenario.n_agents(),
        scenario.grid.width,
        scenario.grid.height,
        scenario.n_fixed(),
        scenario.episode.steps,
        scenario.motion.control_period_s,
        scenario.motion.takeoff_s
    )
}

/// Pose rates the motion layer can publish at: whole divisors of its 100 Hz
/// physics.
const POSE_RATES_HZ: [f64; 9] = [1.0, 2.0, 4.0, 5.0, 10.0, 20.0, 25.0, 50.0, 100.0];

/// `x` rounded to whole physics steps of 100 Hz.
fn centiseconds(x: f64) -> f64 {
    (x.max(0.0) * 100.0).round() / 100.0
}

/// A scenario name from the bag's path: letters, digits and `_`.
fn name_of(bag: &Path) -> String {
    let stem = bag
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name: String = stem
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if name.is_empty() {
        "recorded".into()
    } else {
        name
    }
}

/// What the survey must hold to write a scenario, or why it cannot.
fn needed(bag: &Path, s: &Survey) -> anyhow::Result<(Lattice, InferredTiming, u32)> {
    let at = bag.display();
    if s.robots.is_empty() {
        anyhow::bail!(
            "{at}: no robot poses found; name the robots' topics with --topics, --tf or --odom"
        );
    }
    if s.continuous() {
        anyhow::bail!("{at}: {}", sampled::continuous_text(bag, s));
    }
    let Some(lattice) = s.lattice.clone() else {
        anyhow::bail!(
            "{at}: no grid found in where the robots hover: {}",
            s.lattice_problem
                .as_deref()
                .unwrap_or("too few hover positions")
        );
    };
    let Some(timing) = s.timing.clone() else {
        if s.moves >= swarm_ingest::MOVES_TO_FIT {
            anyhow::bail!(
                "{at}: the robots moved {} times, but on no single grid of goals: runs one after another with no silence of the poses, flight or landing between them (robots hovering in place between runs look like one run), or a swarm without a control period; record with /arena/episode markers or each run as its own bag",
                s.moves
            );
        }
        anyhow::bail!(
            "{at}: too few moves between cells to infer the control period; record more of the swarm"
        );
    };
    if !s.doubts.is_empty() {
        anyhow::bail!(
            "{at}: {}; nothing written",
            swarm_ingest::load::doubts_text(&s.doubts)
        );
    }
    let Some(steps) = timing.steps else {
        anyhow::bail!(
            "{at}: the episodes' length could not be told (no /arena/episode markers, and no pause or reset between episodes); record with markers, or write [episode] steps by hand"
        );
    };
    Ok((lattice, timing, steps))
}

/// The lattice grown to hold the fixed entities too, then moved to the corner
/// `origin` and set to `grid`, where given (which must hold everything seen).
fn sized(
    bag: &Path,
    s: &Survey,
    lattice: &Lattice,
    grid: Option<(u16, u16)>,
    origin: Option<[f64; 2]>,
) -> anyhow::Result<Lattice> {
    let mut out = lattice.clone();
    for p in s.entities.iter().flatten() {
        out = out.covering([p[0], p[0], p[1], p[1]]);
    }
    if let Some(pinned) = origin {
        out = moved_to(bag, out, pinned)?;
    }
    let Some((width, height)) = grid else {
        return Ok(out);
    };
    if width < out.width || height < out.height {
        anyhow::bail!(
            "--grid {width}x{height} is smaller than what {} shows: robots or fixed entities in {} x {} cells of {:.3} m x {:.3} m from the corner ({:.3}, {:.3}) m; give at least that",
            bag.display(),
            out.width,
            out.height,
            lattice.cell_x_m,
            lattice.cell_y_m,
            out.origin_m[0],
            out.origin_m[1]
        );
    }
    out.width = width;
    out.height = height;
    Ok(out)
}

/// `lattice` with its corner at `pinned` (`--origin`), which must lie on the
/// lattice's cell edges (within a fifth of a cell) and at or below every cell
/// seen.
fn moved_to(bag: &Path, lattice: Lattice, pinned: [f64; 2]) -> anyhow::Result<Lattice> {
    let mut out = lattice.clone();
    let cells = [lattice.cell_x_m, lattice.cell_y_m];
    for axis in 0..2 {
        let cell = cells[axis];
        let shift = (lattice.origin_m[axis] - pinned[axis]) / cell;
        if (shift - shift.round()).abs() > 0.2 {
            anyhow::bail!(
                "--origin {},{} is not on the grid the robots of {} hover on: its cell edges lie at {:.3} + k * {cell:.3} m along {}; give a corner on them",
                pinned[0],
                pinned[1],
                bag.display(),
                lattice.origin_m[axis],
                ["x", "y"][axis]
            );
        }
        if shift.round() < 0.0 {
            anyhow::bail!(
                "--origin {},{} lies inside what {} shows: robots or fixed entities were seen from ({:.3}, {:.3}) m on; give a corner at or below that",
                pinned[0],
                pinned[1],
                bag.display(),
                lattice.origin_m[0],
                lattice.origin_m[1]
            );
        }
        let extra = shift.round() as u16;
        out.origin_m[axis] = lattice.origin_m[axis] - f64::from(extra) * cell;
        if axis == 0 {
            out.width = out.width.saturating_add(extra);
        } else {
            out.height = out.height.saturating_add(extra);
        }
    }
    Ok(out)
}

/// The `[agents]` table: the robots, seeing the whole grid (poses cannot tell
/// their range).
fn agents_table(s: &Survey, lattice: &Lattice) -> String {
    let side = lattice.width.max(lattice.height);
    format!(
        "[agents]\ncount = {} # robots, in agent order: {}\n# Cells (Chebyshev) within which an agent sees the others; poses cannot tell it:\n# {} sees the whole grid. Narrow it if the swarm's robots see less.\nperception_range = {}\n\n",
        s.robots.len(),
        s.robots.join(", "),
        side - 1,
        side - 1
    )
}

/// The `[entities]` table: the surveyed entities on the lattice, or none.
fn entities_table(s: &Survey, lattice: &Lattice, hover_m: f64) -> String {
    let mut out = String::from("[entities]\n");
    let Some(entities) = s.entities.as_ref().filter(|e| !e.is_empty()) else {
        out.push_str(
            "# No /arena/entities in the recording: no fixed entities. Add their cells\n# (and kind: active_uav, home or inactive_uav) if the swarm has any.\nkind = \"active_uav\"\ncells = []\n",
        );
        return out;
    };
    let cells: Vec<String> = entities
        .iter()
        .map(|p| {
            let [x, y] = lattice.cell_of(p[0], p[1]).unwrap_or([0, 0]);
            format!("[{x}, {y}]")
        })
        .collect();
    let flying = entities.iter().all(|p| p[2] > 0.5 * hover_m);
    let kind = if flying { "active_uav" } else { "inactive_uav" };
    let _ = writeln!(
        out,
        "# From /arena/entities, in id order. kind: active_uav (hovering: an obstacle in\n# flight), home (a marker on the ground) or inactive_uav (landed). These {}.\nkind = \"{kind}\"\ncells = [{}]",
        if flying {
            "hover at the robots' height"
        } else {
            "stand on the ground: inactive_uav or home"
        },
        cells.join(", ")
    );
    out
}

/// `metres` rounded to the millimetre.
fn millimetres(metres: f64) -> f64 {
    (metres * 1000.0).round() / 1000.0
}

/// The `[motion]` table: the arena, the timing and the pose rate; the rest keep
/// the Crazyflie defaults, adjusted where the arena needs it.
fn motion_table(s: &Survey, lattice: &Lattice, timing: &str, hover_m: f64) -> String {
    let defaults = MotionConfig::default();
    // Cells to the millimetre, as a lab lays them out: the hovers tell a
    // cell's size within a fraction of a millimetre, which would otherwise
    // make a 3 m arena of ten 0.3 m cells read 2.999 m.
    let (cx, cy) = (millimetres(lattice.cell_x_m), millimetres(lattice.cell_y_m));
    let cell = cx.min(cy);
    let rate = s.pose_rate_hz.map_or(defaults.pose_rate_hz, |r| {
        POSE_RATES_HZ
            .iter()
            .copied()
            .min_by(|a, b| (a - r).abs().total_cmp(&(b - r).abs()))
            .unwrap_or(defaults.pose_rate_hz)
    });
    let mut out = String::from(
        "[motion]\n# The arena, the recording's timing and pose rate, for the twin that flies what\n# was learned. Other fields (speed and acceleration limits, geofence, ranger)\n# keep the Crazyflie defaults.\n",
    );
    let [ox, oy] = lattice.origin_m;
    if [ox, oy] != [0.0, 0.0] {
        let _ = writeln!(
            out,
            "arena_origin_m = [{ox:.3}, {oy:.3}] # the arena's corner of least x and y, world frame"
        );
    }
    let _ = writeln!(
        out,
        "arena_x_m = {:.3} # {} cells of {:.3} m\narena_y_m = {:.3} # {} cells of {:.3} m\nhover_height_m = {:.3} # the robots' median height {}\n{timing}\npose_rate_hz = {rate} # poses per second, as recorded (about {:.1} Hz)",
        f64::from(lattice.width) * cx,
        lattice.width,
        cx,
        f64::from(lattice.height) * cy,
        lattice.height,
        cy,
        hover_m,
        if s.continuous() {
            "in flight"
        } else {
            "while hovering"
        },
        s.pose_rate_hz.unwrap_or(rate),
    );
    if defaults.ceiling_m < hover_m + 0.2 {
        let _ = writeln!(out, "ceiling_m = {:.2}", hover_m + 0.5);
    }
    if defaults.min_separation_m > 0.7 * cell {
        let _ = writeln!(
            out,
            "min_separation_m = {:.3} # below the {cell:.3} m cells",
            0.7 * cell
        );
    }
    if 2.0 * defaults.geofence_margin_m >= 0.5 * cell {
        let _ = writeln!(out, "geofence_margin_m = {:.3}", 0.1 * cell);
    }
    out
}

/// The scenario file's text for the swarm `s` recorded in `bag`, on a grid of
/// `grid` cells if given.
pub fn scenario_text(
    bag: &Path,
    s: &Survey,
    name: &str,
    grid: Option<(u16, u16)>,
    origin: Option<[f64; 2]>,
) -> anyhow::Result<String> {
    let (lattice, timing, steps) = needed(bag, s)?;
    let lattice = sized(bag, s, &lattice, grid, origin)?;
    let hover_m = s
        .hover_height_m
        .unwrap_or(MotionConfig::default().hover_height_m);
    let mut out = String::new();
    let _ = write!(
        out,
        "# A scenario for the swarm recorded in {bag}, written by `swarmtwin scenario\n# from-bag`. Everything but [reward] and agents.perception_range was read from\n# the recording; choose the reward the swarm is judged by in [reward].\nname = \"{name}\"\ndescription = \"the swarm recorded in {bag}\"\n\n[grid]\n# Cells along x and y: the robots hover at cell centres, (i + 0.5) * cell from\n# the arena's corner, [motion] arena_origin_m. {}\nwidth = {}\nheight = {}\n\n",
        if grid.is_some() {
            "Set by --grid."
        } else {
            "These are the cells the robots were seen in and the\n# fixed entities': a recording cannot show cells nobody visited, so widen the\n# grid (and [motion] arena_x_m, arena_y_m) if the arena is larger."
        },
        lattice.width,
        lattice.height,
        bag = bag.display(),
    );
    out.push_str(&agents_table(s, &lattice));
    out.push_str(&entities_table(s, &lattice, hover_m));
    let _ = write!(
        out,
        "\n[episode]\nsteps = {steps} # control steps per episode, from {} episodes' lengths\n# How ingestion finds a recording's control period, phase and episode length:\n# \"auto\" infers them from each bag's poses (and uses the numbers here where they\n# fit); \"pinned\" uses [motion] control_period_s and takeoff_s and these steps.\ntiming = \"auto\"\n\n",
        s.episodes
    );
    out.push_str(REWARD_TABLE);
    out.push('\n');
    let timing_lines = format!(
        "control_period_s = {:.2} # seconds between goals; inferred {:.4} s from {} moves\ntakeoff_s = {:.2} # seconds from an episode's start to its first goal (the phase); inferred {:.3} s",
        centiseconds(timing.control_period_s),
        timing.control_period_s,
        timing.moves,
        centiseconds(timing.phase_s),
        timing.phase_s,
    );
    out.push_str(&motion_table(s, &lattice, &timing_lines, hover_m));
    Ok(out)
}

/// The `[reward]` table: aggregation until the user chooses.
const REWARD_TABLE: &str = "[reward]
# CHOOSE the reward the swarm is judged by: swarmtwin learns the behaviour from
# the poses alone, and the reward only scores it (the true return of `eval`,
# `replay` and `demo`). One of:
#   kind = \"aggregation\", threshold = 1.5, c = 1.0: gather; k = 1 + other agents
#     within threshold cells, r = k c when k > 1, else -c
#   kind = \"homing\", c = 1.0: r = -c x the distance to the nearest home (the
#     fixed entities are the homes)
#   kind = \"obstacle_avoidance\", collision_penalty = 10.0, revisit_penalty = 0.1:
#     explore; penalties for standing on a fixed entity or a visited cell
kind = \"aggregation\"
threshold = 1.5
c = 1.0
";

/// `swarmtwin scenario from-bag`.
pub fn from_bag(args: &FromBagSettings) -> anyhow::Result<FromBag> {
    if let Some(out) = &args.out
        && out.exists()
    {
        anyhow::bail!(
            "{} already exists; choose another --out (nothing was overwritten)",
            out.display()
        );
    }
    ingest_options(&args.source)?;
    let bag = Bag::open(&args.bag)?;
    let surveyed =
        survey(&bag, &args.source).with_context(|| format!("surveying {}", args.bag.display()))?;
    if surveyed.robots.is_empty() {
        return Err(swarm_ingest::load::no_robots(&bag, &args.bag, &args.source).into());
    }
    let name = args.name.clone().unwrap_or_else(|| name_of(&args.bag));
    let text = match args.discretise {
        Some(d) => sampled::sampled_text(&args.bag, &surveyed, &name, d, (args.grid, args.origin))?,
        None => scenario_text(&args.bag, &surveyed, &name, args.grid, args.origin)?,
    };
    let origin = args
        .out
        .as_ref()
        .map_or("the written scenario".into(), |p| p.display().to_string());
    let scenario = Scenario::from_toml(&text, &origin)
        .context("the scenario written from the bag does not validate; please report this")?;
    if let Some(out) = &args.out {
        std::fs::write(out, &text).with_context(|| format!("writing {}", out.display()))?;
    }
    Ok(FromBag { text, scenario })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn survey(entities: Option<Vec<[f64; 3]>>) -> Survey {
        Survey {
            robots: vec!["robot_0".into(), "robot_1".into(), "robot_2".into()],
            episodes: 4,
            used_markers: false,
            timing: Some(InferredTiming {
                control_period_s: 4.0013,
                phase_s: -0.02,
                steps: Some(40),
                moves: 321,
                events: 160,
                explained: 158,
                residual_s: 0.04,
            }),
            lattice: Some(Lattice {
                cell_x_m: 0.3,
                cell_y_m: 0.3,
                width: 8,
                height: 9,
                origin_m: [0.0, 0.0],
            }),
            lattice_problem: None,
            entities,
            hover_height_m: Some(0.8),
            extent_m: [0.15, 2.25, 0.15, 2.55],
            pose_rate_hz: Some(9.98),
            messages: 1000,
            moves: 321,
            doubts: Vec::new(),
            hover_share: Some(0.6),
            flow: None,
            episode_s: Some(160.0),
        }
    }

    #[test]
    fn the_written_scenario_validates_and_says_what_was_read() {
        let text = scenario_text(
            Path::new("runs/their_swarm"),
            &survey(None),
            "theirs",
            None,
            None,
        )
        .unwrap();
        let s = Scenario::from_toml(&text, "from-bag").unwrap();
        assert_eq!(s.n_agents(), 3);
        assert_eq!((s.grid.width, s.grid.height), (8, 9));
        assert_eq!(s.n_fixed(), 0);
        assert_eq!(s.episode.steps, 40);
        assert_eq!(s.episode.timing, swarm_sim::Timing::Auto);
        assert_eq!(s.motion.control_period_s, 4.0);
        assert_eq!(s.motion.takeoff_s, 0.0);
        assert_eq!(s.motion.pose_rate_hz, 10.0);
        assert!((s.motion.arena_x_m - 2.4).abs() < 1e-9);
        assert!((s.motion.hover_height_m - 0.8).abs() < 1e-9);
        assert!(text.contains("CHOOSE the reward"), "{text}");
    }

    #[test]
    fn entities_widen_the_grid_and_grid_overrides_must_hold_them() {
        let hovering = Some(vec![[2.55, 0.45, 0.8], [0.45, 0.45, 0.8]]);
        let text =
            scenario_text(Path::new("b"), &survey(hovering.clone()), "b", None, None).unwrap();
        let s = Scenario::from_toml(&text, "from-bag").unwrap();
        assert_eq!((s.grid.width, s.grid.height), (9, 9));
        assert_eq!(
            s.entity_cells().map(|c| (c.x, c.y)).collect::<Vec<_>>(),
            [(8, 1), (1, 1)]
        );
        assert_eq!(s.entities.kind, swarm_sim::EntityKind::ActiveUav);
        let wide = scenario_text(
            Path::new("b"),
            &survey(hovering.clone()),
            "b",
            Some((10, 10)),
            None,
        );
        let s = Scenario::from_toml(&wide.unwrap(), "from-bag").unwrap();
        assert_eq!((s.grid.width, s.grid.height), (10, 10));
        assert!((s.motion.arena_x_m - 3.0).abs() < 1e-9);
        let err = scenario_text(
            Path::new("b"),
            &survey(hovering.clone()),
            "b",
            Some((8, 9)),
            None,
        )
        .unwrap_err();
        assert!(err.to_string().contains("9 x 9 cells"), "{err}");
    }

    #[test]
    fn what_cannot_be_told_is_an_error_that_says_so() {
        let mut s = survey(None);
        s.timing.as_mut().unwrap().steps = None;
        let err = scenario_text(Path::new("b"), &s, "b", None, None).unwrap_err();
        assert!(err.to_string().contains("episodes' length"), "{err}");
        s.lattice = None;
        s.lattice_problem = Some("hover positions are not on half cells".into());
        let err = scenario_text(Path::new("b"), &s, "b", None, None).unwrap_err();
        assert!(err.to_string().contains("not on half cells"), "{err}");
    }

    #[test]
    fn a_centred_arena_keeps_its_corner_and_can_be_pinned() {
        // Crazyswarm2's arena centred on the origin: the robots were seen from
        // the corner of column 2 and row 1 of its 10 x 10 cells of 0.3 m.
        let mut s = survey(Some(vec![[-0.45, 0.15, 0.8]]));
        s.lattice = Some(Lattice {
            cell_x_m: 0.3,
            cell_y_m: 0.3,
            width: 6,
            height: 7,
            origin_m: [-0.9, -1.2],
        });
        let text = scenario_text(Path::new("b"), &s, "b", None, None).unwrap();
        let seen = Scenario::from_toml(&text, "from-bag").unwrap();
        assert_eq!(seen.motion.arena_origin_m, [-0.9, -1.2]);
        assert_eq!(seen.entities.cells, [[1, 4]]);
        // The lab's arena pinned: its corner and its size.
        let pinned = scenario_text(Path::new("b"), &s, "b", Some((10, 10)), Some([-1.5, -1.5]));
        let pinned = Scenario::from_toml(&pinned.unwrap(), "from-bag").unwrap();
        assert_eq!(pinned.motion.arena_origin_m, [-1.5, -1.5]);
        assert_eq!((pinned.grid.width, pinned.grid.height), (10, 10));
        assert_eq!(pinned.entities.cells, [[3, 5]]);
        let map = swarm_sim::GridMap::of(&pinned);
        let (x, y) = map.centre(swarm_sim::Cell::new(3, 5));
        assert!((x + 0.45).abs() < 1e-9 && (y - 0.15).abs() < 1e-9);
        // A corner off the cells' edges, or inside what was seen, is refused.
        let off = scenario_text(Path::new("b"), &s, "b", None, Some([-1.4, -1.5])).unwrap_err();
        assert!(off.to_string().contains("not on the grid"), "{off}");
        let inside = scenario_text(Path::new("b"), &s, "b", None, Some([-0.6, -1.5])).unwrap_err();
        assert!(inside.to_string().contains("inside what"), "{inside}");
    }
}
