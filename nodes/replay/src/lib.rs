//! `swarmtwin replay`: flies a learned policy on the twin, side by side with the
//! swarm it learned from. At each control step it reads the twin's poses, builds
//! the policy's observation from the cells they stand in, and publishes the next
//! goal of every drone on `{namespace}/cf{i}/goal_pose` (again every 100 ms, so
//! that the twin's watchdog knows replay is alive). Each episode starts from the
//! recorded episode's initial cells (`--bag`) or the live swarm's current cells
//! (`--live`): replay flies the twin there first.
//!
//! It publishes `/compare/metrics` (both swarms' true return so far, the distance
//! between their feature distributions, their coverage overlap) and `/viz/markers`
//! (arena, entities, both swarms and their trails), and writes a report: JSON and
//! PNG plots (traces side by side, coverage heat maps, the metrics over time).

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use nalgebra::Vector3;
use ros2_client::{Publisher, Subscription};
use serde::Serialize;
use swarm_learn::distance::{FeatureReference, RunningProjection, demonstration_rows};
use swarm_learn::eval::{NeuralPolicy, evaluate_model, normalized};
use swarm_learn::model::PolicyModel;
use swarm_msgs::builtin_interfaces::Time;
use swarm_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use swarm_msgs::geometry_msgs::{Point, Pose, PoseArray, PoseStamped, Vector3 as MsgVector3};
use swarm_msgs::std_msgs::{ColorRGBA, Header};
use swarm_msgs::visualization_msgs::{Marker, MarkerArray};
use swarm_sim::{
    Cell, GridMap, Init, MotionWorld, Policy, RandomPolicy, Rng, Scenario, VecEnv, run_episodes,
};

use swarm_bags::PoseSource;
use swarm_lab::figures::{HeatMap, TracePanel, heat_maps, traces};
use swarm_lab::model_io::load_model;
use swarm_lab::plot::{Series, line_charts};
use swarm_lab::shipped;
use swarm_msgs::topics::{
    MARKERS_TOPIC, METRICS_TOPIC, POSE_PATTERN, WORLD_FRAME, goal_topic, namespace, pose_message,
    pose_topic, swarm_goal_topic, twin_pose_topic,
};
use swarm_ros as ros;

pub mod bench;

/// How replay publishes its goals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalMode {
    /// `{namespace}/cf{i}/goal_pose`, PoseStamped, one per drone.
    PerDrone,
    /// `{namespace}/goals`, one PoseArray, `poses[i]` for `cf{i+1}`.
    Swarm,
}

impl GoalMode {
    /// The name on the command line (and in reports).
    pub fn name(self) -> &'static str {
        match self {
            Self::PerDrone => "per-drone",
            Self::Swarm => "swarm",
        }
    }
}

/// What `swarmtwin replay` flies.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The model folder to fly.
    pub model: std::path::PathBuf,
    /// Fly side by side with the episodes of this bag.
    pub bag: Option<std::path::PathBuf>,
    /// Fly side by side with the live swarm instead.
    pub live: bool,
    /// The scenario (default: the one the model's card names).
    pub scenario: Option<String>,
    /// Namespace of the twin's topics.
    pub namespace: String,
    /// Episodes to fly.
    pub episodes: u64,
    /// Simulated seconds per wall second (the twin's).
    pub time_scale: f64,
    /// Report folder.
    pub out: std::path::PathBuf,
    /// Seed of the policy's random choices.
    pub seed: u64,
    /// How the goals go out.
    pub goals: GoalMode,
    /// No progress lines on stderr.
    pub quiet: bool,
    /// Print the summary as one JSON object on stdout.
    pub json: bool,
}

/// The comparison at one control step.
#[derive(Debug, Clone, Serialize)]
pub struct StepMetrics {
    /// Episode (0-based, of this replay).
    pub episode: usize,
    /// Control steps flown in the episode.
    pub step: usize,
    /// The twin's true return so far in the episode.
    pub twin_return: f64,
    /// The observed swarm's true return so far in the episode.
    pub observed_return: f64,
    /// Sliced Wasserstein distance between the two swarms' cohesion-feature pairs
    /// over every step flown so far (0: indistinguishable).
    pub feature_distance: Option<f64>,
    /// Overlap of the two swarms' cell-visit distributions so far (1: the same).
    pub coverage_overlap: f64,
}

/// One replayed episode.
#[derive(Debug, Clone, Serialize)]
pub struct EpisodeReport {
    /// The bag's episode number (`--bag`).
    pub bag_episode: Option<u32>,
    /// The cells the episode starts from.
    pub start: Vec<[i16; 2]>,
    /// Whether the twin stood in exactly those cells when the episode began.
    pub start_matched: bool,
    /// The twin's true return.
    pub twin_return: f64,
    /// The observed swarm's true return over the same steps.
    pub observed_return: f64,
    /// Steps where some twin drone was not in the cell it was sent to.
    pub off_plan_steps: usize,
}

/// What `replay --json` prints (and `report.json` holds).
#[derive(Debug, Clone, Serialize)]
pub struct ReplayReport {
    /// Scenario.
    pub scenario: String,
    /// The model folder.
    pub model: String,
    /// `bag` or `live`.
    pub against: &'static str,
    /// Episodes replayed.
    pub episodes: usize,
    /// The twin's mean true return.
    pub twin_mean_return: f64,
    /// The observed swarm's mean true return over the same episodes.
    pub observed_mean_return: f64,
    /// The random swarm's mean return from the same starts (the 0 of the scale).
    pub random_mean_return: f64,
    /// The shipped expert's mean return from the same starts (the 1; none for a
    /// scenario without a shipped expert).
    pub expert_mean_return: Option<f64>,
    /// The twin's normalised return.
    pub twin_normalized: Option<f64>,
    /// The observed swarm's normalised return.
    pub observed_normalized: Option<f64>,
    /// `twin_normalized / observed_normalized`.
    pub return_ratio: Option<f64>,
    /// Feature distance, twin to observed swarm.
    pub feature_distance_twin: Option<f64>,
    /// Feature distance, a random swarm from the same starts to the observed swarm.
    pub feature_distance_random: Option<f64>,
    /// Coverage overlap, twin and observed swarm.
    pub coverage_overlap_twin: f64,
    /// Coverage overlap, random swarm and observed swarm.
    pub coverage_overlap_random: f64,
    /// How the goals went out (`--goals`): `per-drone` or `swarm`.
    pub goals: &'static str,
    /// Goals published (one per drone and tick, heartbeats included; with
    /// `--goals swarm` an array carries one per drone).
    pub goals_published: u64,
    /// Control ticks timed (the twin's cells in, every drone's goal published):
    /// every step but each episode's first, whose goals go out before the twin
    /// has flown any step.
    pub ticks: usize,
    /// Median milliseconds of a control tick.
    pub tick_p50_ms: f64,
    /// 99th percentile milliseconds of a control tick.
    pub tick_p99_ms: f64,
    /// Whether SIGINT/SIGTERM cut the replay short.
    pub interrupted: bool,
    /// The report folder.
    pub report_dir: String,
    /// Per episode.
    pub per_episode: Vec<EpisodeReport>,
    /// Per control step.
    pub metrics: Vec<StepMetrics>,
}

/// Cells `[step][agent]` of one episode.
type Track = Vec<Vec<Cell>>;

/// The true return of a track, scored in the control layer (a move no single
/// action explains counts as staying).
pub fn track_return(scenario: &Scenario, track: &[Vec<Cell>]) -> anyhow::Result<f64> {
    let Some(start) = track.first() else {
        return Ok(0.0);
    };
    let mut env = VecEnv::new(scenario, 1);
    env.reset_with(std::slice::from_ref(start))?;
    for pair in track.windows(2) {
        if env.done() {
            break;
        }
        let actions: Vec<u8> = pair[0]
            .iter()
            .zip(&pair[1])
            .map(|(a, b)| a.action_to(*b).unwrap_or(0))
            .collect();
        env.step(&actions)?;
    }
    Ok(f64::from(env.episode_return(0)))
}

/// Cell visits of `tracks`, normalised to sum to 1 (row-major, `y * width + x`).
pub fn coverage(scenario: &Scenario, tracks: &[Track]) -> Vec<f64> {
    let (w, h) = (
        usize::from(scenario.grid.width),
        usize::from(scenario.grid.height),
    );
    let mut counts = vec![0.0; w * h];
    for c in tracks.iter().flatten().flatten() {
        if let (Ok(x), Ok(y)) = (usize::try_from(c.x), usize::try_from(c.y))
            && x < w
            && y < h
        {
            counts[y * w + x] += 1.0;
        }
    }
    let total: f64 = counts.iter().sum();
    if total > 0.0 {
        counts.iter_mut().for_each(|c| *c /= total);
    }
    counts
}

/// `sum min(p, q)`: 1 when two visit distributions agree, 0 when disjoint.
pub fn overlap(p: &[f64], q: &[f64]) -> f64 {
    p.iter().zip(q).map(|(a, b)| a.min(*b)).sum()
}

/// The cohesion-feature pairs of a track's last step, `(f_{t-1}, f_t)` per
/// agent (none while it has one step).
fn last_pair_rows(scenario: &Scenario, track: &[Vec<Cell>]) -> anyhow::Result<Vec<f32>> {
    if track.len() < 2 {
        return Ok(Vec::new());
    }
    Ok(demonstration_rows(
        scenario,
        &[track[track.len() - 2..].to_vec()],
    )?)
}

/// The feature distance from `tracks` to `reference` (both need two steps).
pub fn feature_distance(
    scenario: &Scenario,
    reference: &[Track],
    tracks: &[Track],
) -> anyhow::Result<Option<f64>> {
    let usable =
        |t: &[Track]| -> Vec<Track> { t.iter().filter(|e| e.len() >= 2).cloned().collect() };
    let (reference, tracks) = (usable(reference), usable(tracks));
    if reference.is_empty() || tracks.is_empty() {
        return Ok(None);
    }
    let rows = demonstration_rows(scenario, &reference)?;
    let fitted = FeatureReference::new(&rows, 2 * scenario.feature_dim(), 0)?;
    Ok(Some(
        fitted.distance(&demonstration_rows(scenario, &tracks)?)?,
    ))
}

/// The control layer in lockstep with the twin: the policy acts on the cells the
/// twin stands in; the next cells (moves resolved as the control layer resolves
/// them) become the goals.
pub struct Planner<'a> {
    env: VecEnv,
    planned: Option<VecEnv>,
    policy: NeuralPolicy<'a>,
    rngs: Vec<Rng>,
    actions: Vec<u8>,
}

impl<'a> Planner<'a> {
    /// A planner for `model` from the twin's cells `start`.
    pub fn new(
        scenario: &Scenario,
        model: &'a PolicyModel,
        start: &[Cell],
        seed: u64,
    ) -> anyhow::Result<Self> {
        let mut env = VecEnv::new(scenario, 1);
        env.reset_with(&[start.to_vec()])?;
        Ok(Self {
            actions: vec![0; env.n_agents()],
            env,
            planned: None,
            policy: NeuralPolicy::as_carded(model),
            rngs: vec![Rng::new(seed)],
        })
    }

    /// Whether the episode is over.
    pub fn done(&self) -> bool {
        self.env.done()
    }

    /// The next goal cells.
    pub fn plan(&mut self) -> anyhow::Result<Vec<Cell>> {
        self.policy
            .act(&self.env, &mut self.rngs, &mut self.actions);
        let mut next = self.env.clone();
        next.step(&self.actions)?;
        let cells = (0..next.n_agents()).map(|a| next.cell(0, a)).collect();
        self.planned = Some(next);
        Ok(cells)
    }

    /// Takes in where the twin ended up; returns whether it is where it was sent.
    pub fn arrived(&mut self, twin: &[Cell]) -> anyhow::Result<bool> {
        let Some(planned) = self.planned.take() else {
            return Ok(true);
        };
        let on_plan = (0..planned.n_agents()).all(|a| planned.cell(0, a) == twin[a]);
        if on_plan {
            self.env = planned;
        } else {
            // Follow the twin: the moves that explain where it went (blocked or
            // unexplained ones stay).
            let from: Vec<Cell> = (0..self.env.n_agents())
                .map(|a| self.env.cell(0, a))
                .collect();
            let actions: Vec<u8> = from
                .iter()
                .zip(twin)
                .map(|(a, b)| a.action_to(*b).unwrap_or(0))
                .collect();
            self.env.step(&actions)?;
        }
        Ok(on_plan)
    }
}

/// `cells` with every drone in a cell of its own: a drone whose cell an earlier
/// drone already has (two twin drones hovering in one cell, short of their start
/// cells) takes the nearest free cell on the grid, so a plan can start there.
pub fn distinct_cells(map: &GridMap, cells: &[Cell]) -> Vec<Cell> {
    let mut out: Vec<Cell> = Vec::with_capacity(cells.len());
    for &cell in cells {
        let free = |c: Cell, taken: &[Cell]| map.contains(c) && !taken.contains(&c);
        let chosen = if free(cell, &out) {
            cell
        } else {
            let reach = map.width.max(map.height) as i16;
            (1..=reach)
                .flat_map(|r| {
                    (-r..=r).flat_map(move |dy| {
                        (-r..=r)
                            .filter(move |dx| dx.abs() == r || dy.abs() == r)
                            .map(move |dx| Cell::new(cell.x + dx, cell.y + dy))
                    })
                })
                .find(|&c| free(c, &out))
                .unwrap_or(cell)
        };
        out.push(chosen);
    }
    out
}

/// The planner's next goals from where the twin stands: positions to send, and
/// how many goals [`safe_goals`] held.
pub fn next_goals(
    planner: &mut Planner<'_>,
    world: &MotionWorld,
    here: &[Cell],
) -> anyhow::Result<(Vec<Vector3<f64>>, usize)> {
    let (cells, replaced) = safe_goals(world.map(), here, &planner.plan()?);
    Ok((
        cells.iter().map(|&c| world.goal_position(c)).collect(),
        replaced,
    ))
}

/// Goal cells that are on the grid and at most one cell (a king's move) from
/// where each drone stands; anything else is replaced by the drone's own cell.
/// Returns the goals and how many were replaced (the planner's moves never
/// need it; this is the last line of defence before a command leaves).
pub fn safe_goals(map: &GridMap, from: &[Cell], to: &[Cell]) -> (Vec<Cell>, usize) {
    let mut replaced = 0;
    let goals = from
        .iter()
        .zip(to)
        .map(|(&a, &b)| {
            if map.contains(b) && (a.x - b.x).abs() <= 1 && (a.y - b.y).abs() <= 1 {
                b
            } else {
                replaced += 1;
                a
            }
        })
        .collect();
    (goals, replaced)
}

/// What replay compares the twin with, per episode.
struct Target {
    bag_episode: Option<u32>,
    /// The recorded cells (`--bag`), or just the start (`--live`).
    cells: Track,
}

/// Where the goals go: a topic per drone, or one for the swarm.
pub enum GoalPublisher {
    /// `{namespace}/cf{i}/goal_pose`.
    PerDrone(Vec<Publisher<PoseStamped>>),
    /// `{namespace}/goals`.
    Swarm(Box<Publisher<PoseArray>>),
}

impl GoalPublisher {
    /// Publishers for `n` drones under `ns`.
    pub fn new(
        node: &mut ros2_client::Node,
        ns: &str,
        n: usize,
        how: GoalMode,
    ) -> anyhow::Result<Self> {
        let qos = ros::reliable(10);
        Ok(match how {
            GoalMode::PerDrone => Self::PerDrone(
                (0..n)
                    .map(|i| ros::publisher::<PoseStamped>(node, &goal_topic(ns, i), &qos))
                    .collect::<anyhow::Result<_>>()?,
            ),
            GoalMode::Swarm => Self::Swarm(Box::new(ros::publisher::<PoseArray>(
                node,
                &swarm_goal_topic(ns),
                &qos,
            )?)),
        })
    }

    /// Publishes `goals` (drone `i`'s at `i`), stamped now; returns how many
    /// goals went out.
    pub fn publish(&self, goals: &[Vector3<f64>]) -> u64 {
        let stamp = ros::now_ns();
        match self {
            Self::PerDrone(publishers) => publishers
                .iter()
                .zip(goals)
                .filter(|(p, g)| p.publish(pose_message(stamp, g.x, g.y, g.z)).is_ok())
                .count() as u64,
            Self::Swarm(publisher) => {
                let array = PoseArray {
                    header: Header {
                        stamp: Time::from_nanos(stamp),
                        frame_id: WORLD_FRAME.into(),
                    },
                    poses: goals
                        .iter()
                        .map(|g| pose_message(stamp, g.x, g.y, g.z).pose)
                        .collect(),
                };
                if publisher.publish(array).is_ok() {
                    goals.len() as u64
                } else {
                    0
                }
            }
        }
    }
}

/// The ROS side: goal publishers, pose subscriptions, metrics and markers.
struct Link {
    goals: GoalPublisher,
    twin: Vec<Subscription<PoseStamped>>,
    live: Vec<Subscription<PoseStamped>>,
    metrics: Publisher<DiagnosticArray>,
    markers: Publisher<MarkerArray>,
    twin_at: Vec<Option<Vector3<f64>>>,
    live_at: Vec<Option<Vector3<f64>>>,
    current_goals: Vec<Vector3<f64>>,
    published: u64,
    /// When the current goals go out again (every 100 ms, however the waits
    /// between are cut).
    next_beat: Instant,
    stop: Arc<AtomicBool>,
}

fn drain(subs: &[Subscription<PoseStamped>], at: &mut [Option<Vector3<f64>>]) {
    for (sub, slot) in subs.iter().zip(at.iter_mut()) {
        while let Ok(Some((msg, _))) = sub.take() {
            let p = msg.pose.position;
            if p.x.is_finite() && p.y.is_finite() && p.z.is_finite() {
                *slot = Some(Vector3::new(p.x, p.y, p.z));
            }
        }
    }
}

fn cells_of(map: &GridMap, at: &[Option<Vector3<f64>>]) -> Option<Vec<Cell>> {
    at.iter()
        .map(|p| p.and_then(|p| map.cell_of(p.x, p.y)))
        .collect()
}

impl Link {
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    fn send_goals(&mut self, goals: &[Vector3<f64>]) {
        self.current_goals = goals.to_vec();
        self.republish();
    }

    fn republish(&mut self) {
        self.published += self.goals.publish(&self.current_goals);
        self.next_beat = Instant::now() + Duration::from_millis(100);
    }

    /// Waits `wall`, reading poses and resending the goals every 100 ms.
    async fn wait(&mut self, wall: Duration) {
        let end = Instant::now() + wall;
        loop {
            drain(&self.twin, &mut self.twin_at);
            drain(&self.live, &mut self.live_at);
            let now = Instant::now();
            if now >= end || self.stopped() {
                return;
            }
            if now >= self.next_beat && !self.current_goals.is_empty() {
                self.republish();
            }
            let nap = end
                .min(self.next_beat)
                .saturating_duration_since(now)
                .min(Duration::from_millis(20));
            tokio::time::sleep(nap.max(Duration::from_micros(200))).await;
        }
    }
}

fn stamp_now() -> Header {
    Header {
        stamp: Time::from_nanos(ros::now_ns()),
        frame_id: WORLD_FRAME.into(),
    }
}

fn metrics_message(m: &StepMetrics, off_plan: usize) -> DiagnosticArray {
    let kv = |key: &str, value: String| KeyValue {
        key: key.into(),
        value,
    };
    DiagnosticArray {
        header: stamp_now(),
        status: vec![DiagnosticStatus {
            level: DiagnosticStatus::OK,
            name: "swarmtwin/compare".into(),
            message: format!("episode {} step {}", m.episode, m.step),
            hardware_id: "twin".into(),
            values: vec![
                kv("episode", m.episode.to_string()),
                kv("step", m.step.to_string()),
                kv("twin_return", format!("{:.4}", m.twin_return)),
                kv("observed_return", format!("{:.4}", m.observed_return)),
                kv(
                    "feature_distance",
                    m.feature_distance
                        .map_or("nan".into(), |d| format!("{d:.5}")),
                ),
                kv("coverage_overlap", format!("{:.4}", m.coverage_overlap)),
                kv("off_plan_steps", off_plan.to_string()),
            ],
        }],
    }
}

fn colour(r: f32, g: f32, b: f32) -> ColorRGBA {
    ColorRGBA { r, g, b, a: 1.0 }
}

fn point(x: f64, y: f64, z: f64) -> Point {
    Point { x, y, z }
}

fn marker(ns: &str, id: i32, kind: i32, scale: f64, c: ColorRGBA, points: Vec<Point>) -> Marker {
    Marker {
        header: stamp_now(),
        ns: ns.into(),
        id,
        marker_type: kind,
        action: Marker::ADD,
        pose: Pose::default(),
        scale: MsgVector3 {
            x: scale,
            y: scale,
            z: scale,
        },
        color: c,
        points,
        ..Marker::default()
    }
}

/// The scene for RViz or Foxglove: arena, entities, both swarms and their trails.
fn markers_message(
    scenario: &Scenario,
    world: &MotionWorld,
    twin: &[Vec<Vector3<f64>>],
    observed: &[Vec<Vector3<f64>>],
) -> MarkerArray {
    let (ax, ay) = (scenario.motion.arena_x_m, scenario.motion.arena_y_m);
    let mut markers = vec![marker(
        "arena",
        0,
        Marker::LINE_STRIP,
        0.02,
        colour(0.3, 0.3, 0.3),
        vec![
            point(0.0, 0.0, 0.0),
            point(ax, 0.0, 0.0),
            point(ax, ay, 0.0),
            point(0.0, ay, 0.0),
            point(0.0, 0.0, 0.0),
        ],
    )];
    let entities = scenario
        .entities
        .cells
        .iter()
        .map(|c| {
            let (x, y) = world.map().centre(Cell::new(c[0] as i16, c[1] as i16));
            point(x, y, scenario.motion.hover_height_m)
        })
        .collect();
    markers.push(marker(
        "entities",
        0,
        Marker::CUBE_LIST,
        0.15,
        colour(0.2, 0.2, 0.2),
        entities,
    ));
    for (name, tracks, c) in [
        ("twin", twin, colour(0.12, 0.47, 0.71)),
        ("observed", observed, colour(1.0, 0.5, 0.05)),
    ] {
        let now: Vec<Point> = tracks
            .iter()
            .filter_map(|t| t.last())
            .map(|p| point(p.x, p.y, p.z))
            .collect();
        markers.push(marker(name, 0, Marker::SPHERE_LIST, 0.12, c, now));
        for (i, t) in tracks.iter().enumerate() {
            let trail = t.iter().map(|p| point(p.x, p.y, p.z)).collect();
            markers.push(marker(
                &format!("{name}_trails"),
                i as i32,
                Marker::LINE_STRIP,
                0.015,
                c,
                trail,
            ));
        }
    }
    MarkerArray { markers }
}

/// `swarmtwin replay`.
pub fn run(args: &Settings) -> anyhow::Result<()> {
    let report = replay(args)?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_summary(&report);
    }
    Ok(())
}

fn print_summary(r: &ReplayReport) {
    print!("{}", summary_text(r));
}

/// The summary `replay` prints and writes to `summary.md`.
fn summary_text(r: &ReplayReport) -> String {
    use std::fmt::Write as _;
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.3}"));
    let mut out = String::new();
    let mut println = |line: String| {
        let _ = writeln!(out, "{line}");
    };
    println(format!(
        "replayed {} episode(s) of {} on the twin against the {}{}",
        r.episodes,
        r.scenario,
        r.against,
        if r.interrupted { " (interrupted)" } else { "" }
    ));
    println(format!("  {:<28} {:>10} {:>10}", "", "twin", "random"));
    println(format!(
        "  {:<28} {:>10} {:>10}",
        "normalised return",
        f(r.twin_normalized),
        "0.000"
    ));
    println(format!(
        "  {:<28} {:>10} {:>10}",
        "feature distance to observed",
        f(r.feature_distance_twin),
        f(r.feature_distance_random)
    ));
    println(format!(
        "  {:<28} {:>10.3} {:>10.3}",
        "coverage overlap", r.coverage_overlap_twin, r.coverage_overlap_random
    ));
    println(format!(
        "  observed swarm: normalised return {}; twin / observed {}",
        f(r.observed_normalized),
        f(r.return_ratio)
    ));
    println(format!(
        "  control tick (twin's cells in, goals out, {}): p50 {:.3} ms, p99 {:.3} ms over {} ticks",
        r.goals, r.tick_p50_ms, r.tick_p99_ms, r.ticks
    ));
    println(format!("  report: {}", r.report_dir));
    out
}

/// Loads the model and the scenario it must fly, refusing a mismatch before
/// anything is sent.
fn model_and_scenario(args: &Settings) -> anyhow::Result<(PolicyModel, Scenario)> {
    let model = load_model(&args.model)?;
    let name = args
        .scenario
        .clone()
        .unwrap_or_else(|| model.card.scenario.clone());
    let scenario = Scenario::resolve(&name).with_context(|| {
        format!(
            "the model in {} was trained for `{}`; pass that scenario's file with --scenario",
            args.model.display(),
            model.card.scenario
        )
    })?;
    model.check(&scenario).with_context(|| {
        format!(
            "refusing to fly {} on the {} twin: nothing was sent",
            args.model.display(),
            scenario.name
        )
    })?;
    Ok((model, scenario))
}

fn targets(args: &Settings, scenario: &Scenario) -> anyhow::Result<Vec<Target>> {
    let Some(bag) = &args.bag else {
        return Ok(Vec::new());
    };
    let source = PoseSource::PoseTopics(POSE_PATTERN.into());
    let demos =
        swarm_lab::bags_cmd::load_demonstrations(std::slice::from_ref(bag), scenario, &source)?;
    Ok(demos
        .into_iter()
        .take(args.episodes as usize)
        .enumerate()
        .map(|(k, cells)| Target {
            bag_episode: Some(k as u32),
            cells,
        })
        .collect())
}

fn replay(args: &Settings) -> anyhow::Result<ReplayReport> {
    let (model, scenario) = model_and_scenario(args)?;
    let ns = namespace(&args.namespace)?;
    let targets = targets(args, &scenario)?;
    if std::fs::read_dir(&args.out).is_ok_and(|mut d| d.next().is_some()) {
        anyhow::bail!(
            "report folder {} already holds files; choose another --out (nothing is overwritten)",
            args.out.display()
        );
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating the report folder {}", args.out.display()))?;
    let runtime = ros::runtime()?;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    runtime.spawn(async move {
        ros::shutdown_signal().await;
        flag.store(true, Ordering::Relaxed);
    });
    let flown = runtime.block_on(fly(args, &scenario, &model, &ns, targets, stop.clone()))?;
    let report = summarise(args, &scenario, &flown, stop.load(Ordering::Relaxed))?;
    std::fs::write(
        args.out.join("report.json"),
        serde_json::to_string_pretty(&report)?,
    )
    .with_context(|| format!("writing {}", args.out.join("report.json").display()))?;
    figures(&args.out, &scenario, &report, &flown)?;
    let summary = args.out.join("summary.md");
    std::fs::write(&summary, format!("```\n{}```\n", summary_text(&report)))
        .with_context(|| format!("writing {}", summary.display()))?;
    Ok(report)
}

/// What flying produced.
struct Flown {
    observed: Vec<Track>,
    twin: Vec<Track>,
    twin_positions: Vec<Vec<Vec<Vector3<f64>>>>,
    per_episode: Vec<EpisodeReport>,
    metrics: Vec<StepMetrics>,
    published: u64,
    /// Milliseconds of each control tick, the twin's cells in to the goals out.
    ticks_ms: Vec<f64>,
}

async fn fly(
    args: &Settings,
    scenario: &Scenario,
    model: &PolicyModel,
    ns: &str,
    targets: Vec<Target>,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<Flown> {
    let context = ros::context()?;
    let mut node = ros::node(&context, "swarmtwin_replay")?;
    let n = scenario.n_agents();
    let qos = ros::reliable(10);
    let mut link = Link {
        goals: GoalPublisher::new(&mut node, ns, n, args.goals)?,
        twin: (0..n)
            .map(|i| ros::subscription::<PoseStamped>(&mut node, &twin_pose_topic(ns, i), &qos))
            .collect::<anyhow::Result<_>>()?,
        live: if args.live {
            (0..n)
                .map(|i| ros::subscription::<PoseStamped>(&mut node, &pose_topic(i), &qos))
                .collect::<anyhow::Result<_>>()?
        } else {
            Vec::new()
        },
        metrics: ros::publisher::<DiagnosticArray>(&mut node, METRICS_TOPIC, &qos)?,
        markers: ros::publisher::<MarkerArray>(&mut node, MARKERS_TOPIC, &qos)?,
        twin_at: vec![None; n],
        live_at: vec![None; n],
        current_goals: Vec::new(),
        published: 0,
        next_beat: Instant::now(),
        stop,
    };
    let world = MotionWorld::new(scenario);
    let map = *world.map();
    let scale = args.time_scale;
    let period = Duration::from_secs_f64(scenario.motion.control_period_s / scale);
    // Poses from the twin (and the live swarm) first.
    let waited = Instant::now();
    while cells_of(&map, &link.twin_at).is_none()
        || (args.live && cells_of(&map, &link.live_at).is_none())
    {
        if link.stopped() {
            anyhow::bail!("interrupted before the twin answered");
        }
        let heard = link.twin_at.iter().filter(|p| p.is_some()).count();
        if heard > 0 && heard < n && waited.elapsed() > Duration::from_secs(5) {
            anyhow::bail!(
                "the twin on {ns}/cf*/pose answers for {heard} of {n} drones after 5 s: is it flying --scenario {}? (the model flies {n}); nothing was flown",
                scenario.name
            );
        }
        if waited.elapsed() > Duration::from_secs(30) {
            let missing = if cells_of(&map, &link.twin_at).is_none() {
                format!(
                    "the twin on {}/cf*/pose (is `swarmtwin twin --namespace {}` running on this ROS_DOMAIN_ID?)",
                    ns,
                    if ns.is_empty() { "/" } else { ns }
                )
            } else {
                "the live swarm on /cf*/pose".to_string()
            };
            anyhow::bail!("no poses from {missing} after 30 s; nothing was flown");
        }
        link.wait(Duration::from_millis(100)).await;
    }
    let episodes = if args.live {
        args.episodes as usize
    } else {
        targets.len()
    };
    // Every feature pair so far of both swarms, kept projected (the distance at
    // each step then costs the step's rows, not all of them again).
    let pair_dim = 2 * scenario.feature_dim();
    let (mut observed_rows, mut twin_rows) = (
        RunningProjection::new(pair_dim, 0),
        RunningProjection::new(pair_dim, 0),
    );
    let mut flown = Flown {
        observed: Vec::new(),
        twin: Vec::new(),
        twin_positions: Vec::new(),
        per_episode: Vec::new(),
        metrics: Vec::new(),
        published: 0,
        ticks_ms: Vec::new(),
    };
    for k in 0..episodes {
        if link.stopped() {
            break;
        }
        let (bag_episode, recorded) = match targets.get(k) {
            Some(t) => (t.bag_episode, Some(t.cells.clone())),
            None => (None, None),
        };
        let start = match &recorded {
            Some(cells) => cells.first().cloned().context("an empty demonstration")?,
            None => {
                cells_of(&map, &link.live_at).context("the live swarm's poses left the arena")?
            }
        };
        // Fly the twin to the start cells.
        let goals: Vec<Vector3<f64>> = start.iter().map(|&c| world.goal_position(c)).collect();
        link.send_goals(&goals);
        let limit = Duration::from_secs_f64((90.0 / scale).max(5.0));
        let began = Instant::now();
        loop {
            link.wait(Duration::from_millis(20)).await;
            let there = link.twin_at.iter().zip(&goals).all(|(p, g)| {
                p.is_some_and(|p| (p.x - g.x).hypot(p.y - g.y) < 0.03 && (p.z - g.z).abs() < 0.05)
            });
            if there || began.elapsed() > limit || link.stopped() {
                break;
            }
        }
        let stands = cells_of(&map, &link.twin_at).context("the twin's poses left the arena")?;
        let twin_start = distinct_cells(&map, &stands);
        if twin_start != stands {
            let moved: Vec<String> = (0..n)
                .filter(|&i| twin_start[i] != stands[i])
                .map(|i| format!("cf{}", i + 1))
                .collect();
            eprintln!(
                "replay: warning: episode {k}: {} {} a cell with another drone short of the start; the plan starts from the nearest free cells",
                moved.join(", "),
                if moved.len() == 1 { "shares" } else { "share" }
            );
        }
        let start_matched = twin_start == start;
        if !start_matched && !args.live {
            eprintln!(
                "replay: warning: episode {k}: the twin did not reach the start cells in {:.0} s; it starts from where it is",
                limit.as_secs_f64()
            );
        }
        let mut planner = Planner::new(
            scenario,
            model,
            &twin_start,
            args.seed.wrapping_add(k as u64),
        )?;
        let mut twin_track = vec![twin_start.clone()];
        let mut observed_track = vec![start.clone()];
        let mut positions: Vec<Vec<Vector3<f64>>> = link
            .twin_at
            .iter()
            .map(|p| p.iter().copied().collect())
            .collect();
        let mut observed_positions: Vec<Vec<Vector3<f64>>> = start
            .iter()
            .map(|&c| vec![world.goal_position(c)])
            .collect();
        let mut off_plan = 0;
        let mut step = 0;
        let (goals, mut replaced) = next_goals(&mut planner, &world, &twin_start)?;
        link.send_goals(&goals);
        while !link.stopped() {
            if replaced > 0 {
                eprintln!(
                    "replay: warning: {replaced} goal(s) were not one cell from their drone; held instead"
                );
            }
            link.wait(period).await;
            step += 1;
            // The control tick, from the twin's cells to the next goals sent;
            // everything else (tracks, metrics, markers) waits until after it.
            let seen = Instant::now();
            let twin_now =
                cells_of(&map, &link.twin_at).context("the twin's poses left the arena")?;
            if !planner.arrived(&twin_now)? {
                off_plan += 1;
            }
            let more = !planner.done();
            if more {
                let (goals, held) = next_goals(&mut planner, &world, &twin_now)?;
                link.send_goals(&goals);
                flown.ticks_ms.push(seen.elapsed().as_secs_f64() * 1e3);
                replaced = held;
            }
            twin_track.push(twin_now);
            for (trail, p) in positions.iter_mut().zip(&link.twin_at) {
                trail.extend(p.iter().copied());
            }
            let observed_now = match &recorded {
                Some(cells) => cells.get(step).cloned(),
                None => cells_of(&map, &link.live_at),
            };
            if let Some(c) = observed_now {
                for (trail, &cell) in observed_positions.iter_mut().zip(&c) {
                    trail.push(world.goal_position(cell));
                }
                observed_track.push(c);
                observed_rows.push(&last_pair_rows(scenario, &observed_track)?)?;
            }
            twin_rows.push(&last_pair_rows(scenario, &twin_track)?)?;
            // Earlier episodes and this one so far: the current tracks join the
            // flown ones for the measurement and leave again.
            flown.observed.push(observed_track);
            flown.twin.push(twin_track);
            let measured = (|| -> anyhow::Result<StepMetrics> {
                Ok(StepMetrics {
                    episode: k,
                    step,
                    twin_return: track_return(scenario, flown.twin.last().map_or(&[][..], |t| t))?,
                    observed_return: track_return(
                        scenario,
                        flown.observed.last().map_or(&[][..], |t| t),
                    )?,
                    feature_distance: observed_rows.distance(&twin_rows),
                    coverage_overlap: overlap(
                        &coverage(scenario, &flown.observed),
                        &coverage(scenario, &flown.twin),
                    ),
                })
            })();
            twin_track = flown.twin.pop().unwrap_or_default();
            observed_track = flown.observed.pop().unwrap_or_default();
            let m = measured?;
            let _ = link.metrics.publish(metrics_message(&m, off_plan));
            let _ = link.markers.publish(markers_message(
                scenario,
                &world,
                &positions,
                &observed_positions,
            ));
            flown.metrics.push(m);
            if !more {
                break;
            }
        }
        let (twin_return, observed_return) = (
            track_return(scenario, &twin_track)?,
            track_return(scenario, &observed_track)?,
        );
        if !args.quiet {
            eprintln!(
                "replay: episode {} of {episodes}: twin return {twin_return:.2}, observed {observed_return:.2}, {off_plan} off-plan steps",
                k + 1,
            );
        }
        flown.per_episode.push(EpisodeReport {
            bag_episode,
            start: start.iter().map(|c| [c.x, c.y]).collect(),
            start_matched,
            twin_return,
            observed_return,
            off_plan_steps: off_plan,
        });
        flown.twin.push(twin_track);
        flown.observed.push(observed_track);
        flown.twin_positions.push(positions);
    }
    // Leave the twin hovering where it is: stop sending and let its watchdog hold.
    flown.published = link.published;
    Ok(flown)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn summarise(
    args: &Settings,
    scenario: &Scenario,
    flown: &Flown,
    interrupted: bool,
) -> anyhow::Result<ReplayReport> {
    if flown.per_episode.is_empty() {
        anyhow::bail!("no episode was replayed (interrupted before the first one ended)");
    }
    let starts: Vec<Vec<Cell>> = flown
        .observed
        .iter()
        .filter_map(|t| t.first().cloned())
        .collect();
    let init = Init::Dataset(starts);
    let episodes = flown.per_episode.len();
    let random = run_episodes(
        scenario,
        &mut RandomPolicy,
        episodes,
        args.seed,
        &init,
        true,
    )?;
    let random_tracks: Vec<Track> = random.iter().filter_map(|e| e.cells.clone()).collect();
    let random_mean = mean(
        &random
            .iter()
            .map(|e| f64::from(e.episode_return))
            .collect::<Vec<_>>(),
    );
    let mut ticks = flown.ticks_ms.clone();
    ticks.sort_by(f64::total_cmp);
    // A scenario without a shipped expert has no 1 on the scale.
    let expert_mean = match shipped::expert(&scenario.name) {
        Ok((expert, _)) => Some(mean(
            &evaluate_model(&expert, scenario, episodes, args.seed, &init)?
                .iter()
                .map(|e| f64::from(e.episode_return))
                .collect::<Vec<_>>(),
        )),
        Err(_) => None,
    };
    let twin_mean = mean(
        &flown
            .per_episode
            .iter()
            .map(|e| e.twin_return)
            .collect::<Vec<_>>(),
    );
    let observed_mean = mean(
        &flown
            .per_episode
            .iter()
            .map(|e| e.observed_return)
            .collect::<Vec<_>>(),
    );
    let twin_normalized = expert_mean.and_then(|e| normalized(twin_mean, random_mean, e));
    let observed_normalized = expert_mean.and_then(|e| normalized(observed_mean, random_mean, e));
    let observed_cov = coverage(scenario, &flown.observed);
    Ok(ReplayReport {
        scenario: scenario.name.clone(),
        model: args.model.display().to_string(),
        against: if args.live { "live" } else { "bag" },
        episodes,
        twin_mean_return: twin_mean,
        observed_mean_return: observed_mean,
        random_mean_return: random_mean,
        expert_mean_return: expert_mean,
        twin_normalized,
        observed_normalized,
        return_ratio: match (twin_normalized, observed_normalized) {
            (Some(t), Some(o)) if o.abs() > 1e-9 => Some(t / o),
            _ => None,
        },
        feature_distance_twin: feature_distance(scenario, &flown.observed, &flown.twin)?,
        feature_distance_random: feature_distance(scenario, &flown.observed, &random_tracks)?,
        coverage_overlap_twin: overlap(&observed_cov, &coverage(scenario, &flown.twin)),
        coverage_overlap_random: overlap(&observed_cov, &coverage(scenario, &random_tracks)),
        goals: args.goals.name(),
        goals_published: flown.published,
        ticks: flown.ticks_ms.len(),
        tick_p50_ms: swarm_sim::stats::percentile(&ticks, 0.5),
        tick_p99_ms: swarm_sim::stats::percentile(&ticks, 0.99),
        interrupted,
        report_dir: args.out.display().to_string(),
        per_episode: flown.per_episode.clone(),
        metrics: flown.metrics.clone(),
    })
}

fn visits(scenario: &Scenario, tracks: &[Track]) -> Vec<u32> {
    let total = tracks.iter().flatten().flatten().count() as f64;
    coverage(scenario, tracks)
        .iter()
        .map(|p| (p * total).round() as u32)
        .collect()
}

/// traces.png, coverage.png and metrics.png in `out`.
fn figures(
    out: &Path,
    scenario: &Scenario,
    report: &ReplayReport,
    flown: &Flown,
) -> anyhow::Result<()> {
    let world = MotionWorld::new(scenario);
    let map = world.map();
    let marks = swarm_lab::figures::marks(scenario);
    let metre_marks: Vec<(f64, f64, &'static str)> = marks
        .iter()
        .map(|&(x, y, m)| {
            let (cx, cy) = map.centre(Cell::new(x as i16, y as i16));
            (cx, cy, m)
        })
        .collect();
    if let (Some(observed), Some(twin)) = (flown.observed.first(), flown.twin_positions.first()) {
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
            (scenario.motion.arena_x_m, scenario.motion.arena_y_m),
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
    }
    let heat = |title: &str, tracks: &[Track]| HeatMap {
        title: title.into(),
        width: scenario.grid.width,
        height: scenario.grid.height,
        counts: visits(scenario, tracks),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance replay keeps step by step is the one measured on the whole
    /// tracks at the end.
    #[test]
    fn the_running_feature_distance_is_the_whole_tracks_one() {
        let scenario = Scenario::resolve("homing").unwrap();
        let tracks: Vec<Track> =
            run_episodes(&scenario, &mut RandomPolicy, 3, 11, &Init::Random, true)
                .unwrap()
                .into_iter()
                .filter_map(|e| e.cells)
                .collect();
        let (observed, twin) = (&tracks[..2], &tracks[2..]);
        let dim = 2 * scenario.feature_dim();
        let (mut o, mut t) = (
            RunningProjection::new(dim, 0),
            RunningProjection::new(dim, 0),
        );
        for track in observed {
            for step in 1..=track.len() {
                o.push(&last_pair_rows(&scenario, &track[..step]).unwrap())
                    .unwrap();
            }
        }
        for step in 1..=twin[0].len() {
            t.push(&last_pair_rows(&scenario, &twin[0][..step]).unwrap())
                .unwrap();
        }
        let whole = feature_distance(&scenario, observed, twin)
            .unwrap()
            .unwrap();
        let running = o.distance(&t).unwrap();
        assert!((whole - running).abs() < 1e-6, "{whole} vs {running}");
        assert!(whole > 0.0);
    }

    /// Over many steps, with the twin sometimes not arriving, every goal the
    /// planner makes is on the grid, one cell at most from its drone, and inside
    /// the geofence.
    #[test]
    fn planned_goals_are_adjacent_and_inside_the_geofence() {
        for name in ["aggregation", "homing", "obstacle_avoidance"] {
            let scenario = Scenario::resolve(name).unwrap();
            let (model, _) = shipped::expert(name).unwrap();
            let world = MotionWorld::new(&scenario);
            let m = &scenario.motion;
            for seed in 0..5u64 {
                let start = swarm_twin::start_cells(&scenario, seed);
                let mut planner = Planner::new(&scenario, &model, &start, seed).unwrap();
                let mut here = start.clone();
                let mut step = 0u64;
                while !planner.done() {
                    let goals = planner.plan().unwrap();
                    let (safe, replaced) = safe_goals(world.map(), &here, &goals);
                    assert_eq!(replaced, 0, "{name}: {here:?} -> {goals:?}");
                    for c in &safe {
                        let p = world.goal_position(*c);
                        assert!(
                            p.x >= m.geofence_margin_m && p.x <= m.arena_x_m - m.geofence_margin_m
                        );
                        assert!(
                            p.y >= m.geofence_margin_m && p.y <= m.arena_y_m - m.geofence_margin_m
                        );
                    }
                    // Every seventh step the twin fails to move (a blocked drone).
                    if step % 7 != 3 {
                        here = safe;
                    }
                    planner.arrived(&here).unwrap();
                    step += 1;
                }
            }
        }
    }

    #[test]
    fn drones_sharing_a_cell_start_from_the_nearest_free_ones() {
        let map = MotionWorld::new(&Scenario::resolve("aggregation").unwrap())
            .map()
            .to_owned();
        let cells = [
            Cell::new(0, 0),
            Cell::new(0, 0),
            Cell::new(5, 5),
            Cell::new(0, 0),
        ];
        let out = distinct_cells(&map, &cells);
        assert_eq!(out[0], Cell::new(0, 0));
        assert_eq!(out[2], Cell::new(5, 5));
        for (i, c) in out.iter().enumerate() {
            assert!(c.x >= 0 && c.y >= 0, "{c:?} off the grid");
            assert!(c.x.max(c.y) <= 1 || i == 2, "{c:?} not next to (0, 0)");
            assert!(!out[..i].contains(c), "{out:?}");
        }
        // Distinct cells stay as they are.
        let apart = [Cell::new(1, 2), Cell::new(3, 4), Cell::new(9, 9)];
        assert_eq!(distinct_cells(&map, &apart), apart);
    }

    #[test]
    fn unsafe_goals_are_held() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let map = GridMap::of(&scenario);
        let from = [Cell::new(0, 0), Cell::new(5, 5)];
        let (goals, replaced) = safe_goals(&map, &from, &[Cell::new(2, 0), Cell::new(-1, 5)]);
        assert_eq!(replaced, 2);
        assert_eq!(goals, from);
    }

    #[test]
    fn coverage_overlap_is_one_for_the_same_visits_and_zero_for_disjoint() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let a = vec![vec![vec![
            Cell::new(0, 0),
            Cell::new(1, 1),
            Cell::new(2, 2),
        ]]];
        let b = vec![vec![vec![
            Cell::new(5, 5),
            Cell::new(6, 6),
            Cell::new(7, 7),
        ]]];
        let (ca, cb) = (coverage(&scenario, &a), coverage(&scenario, &b));
        assert!((overlap(&ca, &ca) - 1.0).abs() < 1e-12);
        assert!(overlap(&ca, &cb).abs() < 1e-12);
    }
}
