//! Ingestion: a bag of recorded poses becomes control-layer demonstrations.
//! [`load`] holds the checks between ingestion and a learner, and [`pool`]
//! records control-layer episodes as bags, as the observer would.
//!
//! Each robot's pose is sampled once per control step and mapped to its grid
//! cell, and the actions are inferred from consecutive cells. A swarm's goals
//! come on a grid `start + phase + k * period` in every episode; step `k`'s
//! cell is sampled a quarter period before goal `k` (no earlier than the
//! episode's start, and no later than its last pose when that pose is at most
//! half a period short of the nominal end `phase + steps * period`), when the
//! robots have long arrived and hover. A demonstration has `steps + 1` rows.
//!
//! The period, phase and steps ([`RecordingTiming`]) depend on the scenario's
//! `[episode] timing`:
//!
//! - `"pinned"`: `[motion] control_period_s`, `[motion] takeoff_s` (the phase)
//!   and `[episode] steps` as written; a first pass still finds the moves, which
//!   the resampled cells must agree with (an episode that does not is left
//!   out as off the fit).
//! - `"auto"` (the default): a first pass infers the recording's own period,
//!   phase and steps from the poses ([`timing`]); where the scenario's period is
//!   within 1 % of the inferred one and its take-off within 0.1 s of the phase,
//!   the scenario's exact numbers are used ([`TimingOrigin::ScenarioFits`]),
//!   else the inferred ones ([`TimingOrigin::Inferred`]); with too few moves
//!   to infer, the scenario's ([`TimingOrigin::ScenarioFallback`], with a
//!   warning). The second pass resamples. Where the scenario's numbers
//!   (period, take-off, steps) disagree with the poses, or the robots moved
//!   often but on no grid the fit found, the report carries a [`Doubt`] that
//!   names what to pin: `bag check` exits 1 and [`load`] refuses.
//! - `"sampled"`, for a swarm that does not hover between moves (a flock):
//!   each robot's pose at `takeoff_s + k * control_period_s` from each
//!   episode's start, its nearest cell walked as the grid world moves (one
//!   move a step, never onto a held cell: `walk`), the poses kept beside the
//!   cells ([`Demonstration::positions_m`]) and the walk's cost in
//!   [`QualityReport::discretised`]; in doubt where the walk lies far from
//!   the poses. A lattice scenario read on a swarm that does not hover is in
//!   doubt, naming `scenario from-bag --discretise`.
//!
//! Episodes start at `/arena/episode` markers. Without markers, pinned timing
//! cuts episodes of fixed length (`takeoff_s + steps * control_period_s`);
//! auto timing splits where every robot's poses fall silent for more than a
//! few pose intervals and the robots reappear elsewhere (a silence after which
//! they are where they were is a dropout), at a reset (several robots jumping
//! at once between two poses, far faster than any move), at a flight to the
//! next run's starts (moves over several cells at once) and at a landing (z to
//! the ground and back), and cuts fixed lengths with the chosen timing when
//! there is none of these. Each episode's goals are fitted on a grid of its
//! own, from its own start; after a flight or a landing the start is the goal
//! grid's, one phase before its first goal once the robots had settled. An
//! episode found so that went on moving after its last step is in doubt (two
//! runs with no boundary found between them).
//!
//! Everything odd is counted in a [`QualityReport`]: gaps, jumps of more than
//! one cell per step, robots missing from an episode, NaN or infinite poses,
//! stamps out of order, ambiguous actions, messages that did not decode (per
//! topic, with the first error). A channel whose stored schema is another
//! type's than the one it claims (compared leniently: the top-level fields of
//! the first section) is not used: a warning names it, and its messages count
//! as undecodable; its robot is then missing from every episode. A channel that
//! claims another type but whose schema is the one read is read, with a
//! warning. [`QualityReport::timing`] says how the poses were resampled and how
//! many samples found every robot hovering.
//!
//! Times are the bag's publish times by default ([`Clock::Publish`]): the header
//! stamp the observer stores there, the clock of whoever measured the pose, so a
//! swarm flown faster than real time (`swarm --time-scale`) resamples at its own
//! control period. An `/arena/episode` marker has no stamp of its own: its
//! episode starts at the next stamped message (the swarm's `/arena/entities`,
//! stamped with the episode's start). [`Clock::Log`] uses the receive times
//! instead, for robots whose clocks disagree.
//!
//! By concern: `messages` decodes each message by topic (and `schema` compares
//! channel schemas), `scan` is the first pass (and [`survey`], what a recording
//! tells without a scenario), `plan` chooses the timing, `episodes` splits the
//! stream of poses into episodes, `resample` turns an episode's poses into cells
//! and `actions` infers the actions between them; [`QualityReport`] is in
//! `report`.

mod actions;
mod dynamic;
mod episodes;
pub mod load;
mod messages;
mod plan;
pub use plan::MOVES_TO_FIT;
pub mod pool;
mod report;
mod resample;
mod scan;
mod schema;
#[cfg(test)]
mod tests;
pub mod timing;
mod walk;

use serde::Serialize;
use swarm_sim::{Cell, GridMap, Scenario, Timing};

pub use load::{LoadError, Recordings, load_demonstrations, load_recordings};
pub use pool::PoolRecorder;
pub use report::{Discretised, Doubt, Gap, QualityReport, UndecodableTopic};
pub use scan::{Survey, survey};
pub use timing::{FlowSummary, InferredTiming, Lattice, RecordingTiming, Split, TimingOrigin};

use messages::Decoder;
use plan::Plan;
use swarm_bags::BagError;
use swarm_bags::reader::{Bag, Damage};

/// Where robot poses come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PoseSource {
    /// `geometry_msgs/PoseStamped` topics matching a pattern with one `*` that
    /// names the robot, e.g. `/cf*/pose`.
    PoseTopics(String),
    /// `tf2_msgs/TFMessage` on `/tf`: transforms whose child frame matches the
    /// pattern (e.g. `cf*`).
    Tf(String),
    /// `nav_msgs/Odometry` topics matching the pattern (e.g. `/cf*/odom`).
    Odometry(String),
    /// `motion_capture_tracking_interfaces/NamedPoseArray` on this topic
    /// (`motion_capture_tracking`'s `/poses`): every rigid body in it is a
    /// robot, named by its `name`.
    NamedPoses(String),
}

impl PoseSource {
    /// The source that a command line's flags name: a NamedPoseArray topic
    /// when `poses` is given, else `/tf` child frames when `tf` is, else
    /// Odometry topics when `odom` is, else the PoseStamped `topics`.
    pub fn from_flags(
        topics: String,
        tf: Option<String>,
        odom: Option<String>,
        poses: Option<String>,
    ) -> Self {
        match (poses, tf, odom) {
            (Some(poses), _, _) => Self::NamedPoses(poses),
            (None, Some(tf), _) => Self::Tf(tf),
            (None, None, Some(odom)) => Self::Odometry(odom),
            (None, None, None) => Self::PoseTopics(topics),
        }
    }
}

/// How to ingest.
#[derive(Debug, Clone, PartialEq)]
pub struct IngestOptions {
    /// Where poses come from.
    pub source: PoseSource,
    /// Seconds between a sample time and the nearest pose that may stand for it.
    pub tolerance_s: f64,
    /// Which of a message's times to resample on.
    pub clock: Clock,
}

/// Which clock ingestion reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Clock {
    /// Each message's publish time (the header stamp, as `swarmtwin observe`
    /// records it); its log time where the publish time is 0.
    #[default]
    Publish,
    /// Each message's log time (when the recorder received it).
    Log,
}

impl Default for IngestOptions {
    fn default() -> Self {
        Self {
            source: PoseSource::PoseTopics(swarm_msgs::topics::POSE_PATTERN.into()),
            tolerance_s: 0.5,
            clock: Clock::Publish,
        }
    }
}

/// One demonstration: the cells of every agent at every control step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Demonstration {
    /// The episode number (the marker's value, or the index without markers).
    pub episode: u32,
    /// `[step][agent]`, the start first (`steps + 1` rows).
    pub cells: Vec<Vec<Cell>>,
    /// `[step][agent]`: the action that moves between consecutive cells, `None`
    /// where no single action does (a jump).
    pub actions: Vec<Vec<Option<u8>>>,
    /// `[step][agent]`: true where the agent stayed and a blocked move would
    /// explain the stay as well (the action cannot be told from the cells).
    pub ambiguous: Vec<Vec<bool>>,
    /// For a swarm that does not hover (`timing = "sampled"`): the poses
    /// sampled, `[step][agent]` (x, y) metres, that the cells were walked
    /// from; empty for a swarm that hovers on cells.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub positions_m: Vec<Vec<[f64; 2]>>,
}

/// The poses of one episode as they come in.
#[derive(Debug, Default)]
struct EpisodeBuffer {
    episode: u32,
    start_ns: u64,
    /// Per robot: (log time, x, y).
    poses: Vec<Vec<(u64, f64, f64)>>,
}

/// Matches `text` against `pattern` with one `*`; returns what `*` stood for.
pub fn match_star<'a>(pattern: &str, text: &'a str) -> Option<&'a str> {
    let (prefix, suffix) = pattern.split_once('*')?;
    let rest = text.strip_prefix(prefix)?;
    let middle = rest.strip_suffix(suffix)?;
    (!middle.is_empty() && !middle.contains('/')).then_some(middle)
}

/// Robots sort by the number in their name (cf2 before cf10), then by name.
fn robot_key(name: &str) -> (u64, String) {
    let digits: String = name.chars().filter(char::is_ascii_digit).collect();
    (digits.parse().unwrap_or(u64::MAX), name.to_string())
}

/// Ingestion in progress: the robots met so far, the open episode and what has
/// been found.
struct Ingest<'a> {
    scenario: &'a Scenario,
    options: &'a IngestOptions,
    map: GridMap,
    /// The scenario's fixed cells, to compare `/arena/entities` with.
    entities: Vec<Cell>,
    robots: Vec<String>,
    report: QualityReport,
    current: Option<EpisodeBuffer>,
    demos: Vec<Demonstration>,
    last_seen: Vec<u64>,
    /// A marker whose episode opens at the next stamped message (publish clock).
    pending: Option<u32>,
    /// The timing, episode boundaries and hover radius to resample with.
    plan: Plan,
    /// Boundaries in `plan` passed so far.
    next_boundary: usize,
    /// Rows of kept demonstrations, and those at which every robot hovered.
    rows: u64,
    hovered_rows: u64,
}

/// Reads every demonstration of `bag` for `scenario`.
///
/// The bag is read twice: first every pose into a
/// [`timing::TimingEstimator`], then resampled with the timing chosen from it
/// ([`QualityReport::timing`]) with the scenario's `timing = "auto"`, or with
/// the scenario's numbers with `"pinned"`; either way the cells must agree
/// with the moves the first pass found.
pub fn ingest(
    bag: &Bag,
    scenario: &Scenario,
    options: &IngestOptions,
) -> Result<(Vec<Demonstration>, QualityReport), BagError> {
    let fallback = Some(scenario.motion.control_period_s);
    let first = scan::scan(bag, &options.source, options.clock, fallback)?;
    let plan = match scenario.episode.timing {
        Timing::Pinned => Plan::pinned_checked(scenario, &first.estimate),
        Timing::Auto => Plan::auto(scenario, &first.estimate),
        Timing::Sampled => Plan::sampled(scenario, &first.estimate),
    };
    let mut decoder = Decoder::new(&options.source, options.clock);
    let mut state = Ingest::new(scenario, options, plan);
    bag.read(Damage::Refuse, |m| {
        decoder.visit(m, |t, s| state.seen(t, s))
    })?;
    let (demos, mut report) = state.into_results();
    decoder.into_report(&mut report);
    report.never_moved = never_moved(&demos, &report.robots);
    if !report.never_moved.is_empty() {
        report.warnings.push(format!(
            "robot {} never moved in any of the {} complete demonstrations: a fixed entity or a parked drone, not an agent of the swarm? A learner would take it for an agent that always stays; if it is not one, leave it out (name the swarm's robots with --topics) and give it to [entities]",
            report.never_moved.join(", "),
            demos.len()
        ));
    }
    report
        .doubts
        .extend(report.discretised.as_ref().and_then(walk_in_doubt));
    Ok((demos, report))
}

/// Reading a swarm that does not hover onto cells is in doubt when its walk
/// lies farther than this many cells from the poses on average...
const MAX_OFFSET_CELLS: f64 = 0.75;
/// ...about twice what the nearest cells would (a point spread evenly over a
/// square lies 0.38 of its side from the centre on average).
const NEAREST_OFFSET_CELLS: f64 = 0.38;

/// A walk on cells that lies so far from the poses that the cells do not
/// follow the swarm: robots that lag a move behind, or crowd out of their
/// cells.
fn walk_in_doubt(d: &Discretised) -> Option<Doubt> {
    let cell = d.cell_m[0].min(d.cell_m[1]);
    (d.mean_offset_m > MAX_OFFSET_CELLS * cell).then(|| Doubt {
        what: format!(
            "read onto cells of {:.3} m every {:.2} s, the walk on cells lies {:.3} m ({:.2} cells) from the poses on average, where the nearest cells would lie {NEAREST_OFFSET_CELLS:.2} cells: {:.1}% of the samples lagged behind a pose more than one move away (up to {} moves) and {} found their cell or way held by another robot; the cells do not follow the swarm",
            d.cell_m[0],
            d.period_s,
            d.mean_offset_m,
            d.mean_offset_m / cell,
            100.0 * d.catch_up_share(),
            d.max_lag,
            d.held
        ),
        pin: "a shorter [motion] control_period_s where the robots lag, smaller cells where they crowd (`scenario from-bag --discretise --cell M --period S`)".into(),
    })
}

/// The robots (by name, `robots` in agent order) that stood in one cell for
/// the whole of every demonstration; none from a single step of poses.
fn never_moved(demos: &[Demonstration], robots: &[String]) -> Vec<String> {
    let rows: usize = demos.iter().map(|d| d.cells.len().saturating_sub(1)).sum();
    let agents = demos
        .first()
        .and_then(|d| d.cells.first())
        .map_or(0, Vec::len);
    if rows == 0 {
        return Vec::new();
    }
    robots
        .iter()
        .take(agents)
        .enumerate()
        .filter(|&(agent, _)| {
            demos.iter().all(|d| {
                let first = d.cells.first().and_then(|row| row.get(agent));
                d.cells.iter().all(|row| row.get(agent) == first)
            })
        })
        .map(|(_, name)| name.clone())
        .collect()
}
