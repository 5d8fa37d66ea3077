//! The first pass over a bag: every pose into a [`TimingEstimator`], episodes
//! at markers, the last `/arena/entities`; and [`survey`], what a recording
//! tells without a scenario.

use std::collections::HashMap;

use serde::Serialize;

use super::messages::{Decoder, Seen};
use super::plan::{late_moves, off_the_grid};
use super::report::Doubt;
use super::timing::{
    FlowSummary, InferredTiming, Lattice, MIN_HOVER_SHARE, TimingEstimate, TimingEstimator,
};
use super::{Clock, PoseSource, robot_key};
use swarm_bags::BagError;
use swarm_bags::reader::{Bag, Damage};

/// The first pass in progress.
#[derive(Debug, Default)]
pub(super) struct Scan {
    estimator: TimingEstimator,
    names: HashMap<String, usize>,
    robots: Vec<String>,
    /// A marker whose episode opens at the next stamped message (publish clock).
    pending: bool,
    clock: Clock,
    entities: Option<Vec<[f64; 3]>>,
}

/// What the first pass found.
#[derive(Debug)]
pub(super) struct Scanned {
    /// The timing and hovers.
    pub estimate: TimingEstimate,
    /// The robots, in agent order.
    pub robots: Vec<String>,
    /// The last `/arena/entities` positions.
    pub entities: Option<Vec<[f64; 3]>>,
    /// Messages read.
    pub messages: u64,
}

impl Scan {
    fn open_pending(&mut self, t: u64) {
        if std::mem::take(&mut self.pending) {
            self.estimator.episode_start(t);
        }
    }

    fn seen(&mut self, t: u64, s: Seen<'_>) {
        match s {
            Seen::Marker(_) if self.clock == Clock::Publish => self.pending = true,
            Seen::Marker(_) => self.estimator.episode_start(t),
            Seen::Entities(array) => {
                self.open_pending(t);
                let at = |p: &swarm_msgs::geometry_msgs::Pose| {
                    [p.position.x, p.position.y, p.position.z]
                };
                self.entities = Some(array.poses.iter().map(at).collect());
            }
            Seen::Pose { robot, position } => {
                self.open_pending(t);
                let index = self.robot_index(robot);
                self.estimator.pose(index, t, position);
            }
            Seen::Unusable { robot } => {
                self.robot_index(robot);
            }
        }
    }

    /// The index of `robot`, met now or before.
    fn robot_index(&mut self, robot: &str) -> usize {
        let next = self.names.len();
        *self.names.entry(robot.to_string()).or_insert_with(|| {
            self.robots.push(robot.to_string());
            next
        })
    }
}

/// Reads every pose of `bag` into a [`TimingEstimator`]; `fallback_period_s`
/// stands for the period where the moves cannot tell it
/// ([`TimingEstimator::finish`]).
pub(super) fn scan(
    bag: &Bag,
    source: &PoseSource,
    clock: Clock,
    fallback_period_s: Option<f64>,
) -> Result<Scanned, BagError> {
    let mut decoder = Decoder::new(source, clock);
    let mut scan = Scan {
        clock,
        ..Scan::default()
    };
    let read = bag.read(Damage::Refuse, |m| decoder.visit(m, |t, s| scan.seen(t, s)))?;
    let mut robots = scan.robots;
    robots.sort_by_key(|name| robot_key(name));
    Ok(Scanned {
        estimate: scan.estimator.finish(fallback_period_s),
        robots,
        entities: scan.entities,
        messages: read.messages,
    })
}

/// What a recording tells without a scenario (for `scenario from-bag`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Survey {
    /// The robots (the `*` of the pattern), in agent order.
    pub robots: Vec<String>,
    /// Episodes: marked, or split at silences and resets.
    pub episodes: usize,
    /// Whether the bag has `/arena/episode` markers.
    pub used_markers: bool,
    /// The control period, phase and steps, when enough moves told them.
    pub timing: Option<InferredTiming>,
    /// The grid the robots hovered on: cell sizes from the hovers, width and
    /// height covering `extent_m` (every cell a robot was in).
    pub lattice: Option<Lattice>,
    /// Why no lattice was found, when none was.
    pub lattice_problem: Option<String>,
    /// The last `/arena/entities` positions (x, y, z); `None` without the topic.
    pub entities: Option<Vec<[f64; 3]>>,
    /// The robots' median height while hovering, metres.
    pub hover_height_m: Option<f64>,
    /// Min x, max x, min y, max y of where the robots were, metres: every pose
    /// (each episode's first ones, hovers and moves) but those of a jump far
    /// faster than any move (a glitch or a reset's first pose).
    pub extent_m: [f64; 4],
    /// Poses per second of a robot, when known.
    pub pose_rate_hz: Option<f64>,
    /// Messages in the bag.
    pub messages: u64,
    /// Moves seen, whether or not a grid of goals explained them.
    pub moves: usize,
    /// Where the inferred timing or episodes are in doubt.
    pub doubts: Vec<Doubt>,
    /// The share of the time recorded that the robots hovered.
    pub hover_share: Option<f64>,
    /// How the robots moved: speeds and spacing (for a swarm that does not
    /// hover, the cell and period to read it onto a grid with).
    pub flow: Option<FlowSummary>,
    /// The median of the episodes' seconds, start to last pose.
    pub episode_s: Option<f64>,
}

impl Survey {
    /// Whether the robots do not hover between moves (a flock, a formation
    /// flight): they hovered less than [`MIN_HOVER_SHARE`] of the time.
    pub fn continuous(&self) -> bool {
        self.hover_share.is_some_and(|s| s < MIN_HOVER_SHARE)
    }
}

impl Survey {
    /// The survey of what a first pass found.
    pub fn of(
        estimate: &TimingEstimate,
        robots: Vec<String>,
        entities: Option<Vec<[f64; 3]>>,
        messages: u64,
    ) -> Self {
        let mut doubts = Vec::new();
        if let Some(t) = &estimate.inferred {
            doubts.extend(off_the_grid(t));
            if let Some(steps) = t.steps {
                doubts.extend(late_moves(estimate, t.control_period_s, t.phase_s, steps));
            }
        }
        let (lattice, lattice_problem) = match estimate.lattice() {
            Ok(l) => (Some(l), None),
            Err(why) => (None, Some(why)),
        };
        Self {
            robots,
            episodes: estimate.episodes,
            used_markers: estimate.used_markers,
            timing: estimate.inferred.clone(),
            lattice,
            lattice_problem,
            entities,
            hover_height_m: estimate.hover_height_m(),
            extent_m: estimate.extent_m(),
            pose_rate_hz: estimate.pose_rate_hz,
            messages,
            moves: estimate.moves,
            doubts,
            hover_share: estimate.hover_share(),
            flow: estimate.flow,
            episode_s: estimate.median_duration_s(),
        }
    }
}

/// Surveys `bag`: its robots, episodes, timing, grid, fixed entities, hover
/// height and pose rate, from the poses `source` names (publish clock).
pub fn survey(bag: &Bag, source: &PoseSource) -> Result<Survey, BagError> {
    let s = scan(bag, source, Clock::Publish, None)?;
    Ok(Survey::of(&s.estimate, s.robots, s.entities, s.messages))
}
