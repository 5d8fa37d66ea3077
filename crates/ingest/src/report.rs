//! The quality report: everything odd that ingestion met.

use std::collections::BTreeMap;

use serde::Serialize;

use super::timing::{RecordingTiming, Split};

/// A stretch without poses from one robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gap {
    /// The robot.
    pub robot: String,
    /// Episode.
    pub episode: u32,
    /// Control step whose sample had no pose within the tolerance.
    pub step: usize,
}

/// Messages of one topic that did not decode as its type.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct UndecodableTopic {
    /// How many.
    pub count: u64,
    /// The first one's decoding error.
    pub first_error: String,
}

/// Why the demonstrations may be wrong although every step had a pose: what
/// is in doubt, and the number to pin so that it is not.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Doubt {
    /// What is in doubt, one sentence.
    pub what: String,
    /// What to pin, and how.
    pub pin: String,
}

/// How a swarm that does not hover was read onto cells (`timing =
/// "sampled"`), over the demonstrations kept.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Discretised {
    /// The cells' size along x and y, metres.
    pub cell_m: [f64; 2],
    /// Seconds between samples.
    pub period_s: f64,
    /// Agent steps read.
    pub agent_steps: u64,
    /// Agent steps that ended off the pose's nearest cell because it lay more
    /// than one move away: the walk caught up over the next steps.
    pub catch_up: u64,
    /// Agent steps whose nearest cell, or the move toward it, another agent
    /// held (the agents stood apart instead).
    pub held: u64,
    /// The most moves an agent lagged behind its pose.
    pub max_lag: u32,
    /// The mean distance from a pose to its cell's centre, metres: what the
    /// cells hide of where the robots were.
    pub mean_offset_m: f64,
}

impl Discretised {
    /// Nothing read yet, on `map` every `timing.control_period_s`.
    pub(crate) fn of(map: &swarm_sim::GridMap, timing: &RecordingTiming) -> Self {
        Self {
            cell_m: [map.cell_x_m, map.cell_y_m],
            period_s: timing.control_period_s,
            agent_steps: 0,
            catch_up: 0,
            held: 0,
            max_lag: 0,
            mean_offset_m: 0.0,
        }
    }

    /// One episode's walk of `agents` agents, with no cell or period yet.
    pub(crate) fn of_walk(w: &super::walk::Walk, agents: usize) -> Self {
        let steps = (w.cells.len() * agents) as u64;
        Self {
            cell_m: [0.0; 2],
            period_s: 0.0,
            agent_steps: steps,
            catch_up: w.catch_up,
            held: w.held,
            max_lag: w.max_lag,
            mean_offset_m: if steps == 0 {
                0.0
            } else {
                w.offset_sum_m / steps as f64
            },
        }
    }

    /// Adds an episode's walk.
    pub(crate) fn add(&mut self, w: &Self) {
        let total = self.agent_steps + w.agent_steps;
        if total > 0 {
            self.mean_offset_m = (self.mean_offset_m * self.agent_steps as f64
                + w.mean_offset_m * w.agent_steps as f64)
                / total as f64;
        }
        self.agent_steps = total;
        self.catch_up += w.catch_up;
        self.held += w.held;
        self.max_lag = self.max_lag.max(w.max_lag);
    }

    /// The share of agent steps that lagged behind their pose.
    pub fn catch_up_share(&self) -> f64 {
        self.catch_up as f64 / self.agent_steps.max(1) as f64
    }
}

/// Everything odd that ingestion met.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct QualityReport {
    /// Robot names found (the `*` of the pattern), in agent order.
    pub robots: Vec<String>,
    /// Pose messages read per robot.
    pub poses_per_robot: BTreeMap<String, u64>,
    /// Episodes found.
    pub episodes_found: usize,
    /// Episodes turned into demonstrations.
    pub episodes_kept: usize,
    /// Samples without a pose within the tolerance.
    pub gaps: Vec<Gap>,
    /// Steps where a robot moved more than one cell.
    pub jumps: usize,
    /// Robots with no pose at all in an episode: (episode, robot).
    pub missing_robots: Vec<(u32, String)>,
    /// Poses with NaN or infinite coordinates (skipped).
    pub non_finite: u64,
    /// Poses outside the arena (skipped; an arena offset or a wrong scenario).
    pub off_arena: u64,
    /// Samples where two robots stood in one cell (the episode is left out).
    pub shared_cells: u64,
    /// Robots beyond the scenario's agent count (the first by number are used).
    pub extra_robots: usize,
    /// Poses whose log time is earlier than the robot's previous one.
    pub out_of_order: u64,
    /// Messages that did not decode as their type (skipped).
    pub undecodable: u64,
    /// The undecodable messages per topic, with the first error.
    pub undecodable_topics: BTreeMap<String, UndecodableTopic>,
    /// Stays that a blocked move would also explain (the action cannot be told
    /// from the cells); jumps are counted apart.
    pub ambiguous_actions: usize,
    /// Whether `/arena/entities` disagreed with the scenario's fixed cells.
    pub entities_mismatch: bool,
    /// Whether episodes were split at markers (else at silences and resets, or
    /// by fixed length).
    pub used_markers: bool,
    /// Without markers: what ended each episode but the last (a silence, a
    /// reset, a flight to the next starts, a landing).
    pub splits: Vec<Split>,
    /// The timing the poses were resampled with, and where it came from.
    pub timing: RecordingTiming,
    /// Robots that stood in one cell for the whole of every complete
    /// demonstration: a fixed entity or a parked drone, more likely than a
    /// swarm agent that always stops.
    pub never_moved: Vec<String>,
    /// Episodes left out because their cells disagree with the swarm's move
    /// events at more steps than noise explains: (episode, such steps). A
    /// step disagrees where a cell changed with no move on the grid at its
    /// goal, or a move on the grid changed no cell.
    pub off_the_fit: Vec<(u32, usize)>,
    /// For a swarm that does not hover (`timing = "sampled"`): how its poses
    /// were read onto cells.
    pub discretised: Option<Discretised>,
    /// Where the timing or the episode boundaries are in doubt: `bag check`
    /// exits 1 and the commands that learn refuse while any is.
    pub doubts: Vec<Doubt>,
    /// What the user should know about the recording, one sentence each: a
    /// channel whose schema is not the type it claims, a timing that fell back
    /// to the scenario's, episodes cut by fixed length.
    pub warnings: Vec<String>,
}
