//! The tables of a scenario file: grid, swarm, fixed entities, episode,
//! features and reward.

use serde::{Deserialize, Serialize};

/// What the fixed entities of a scenario are. The control layer treats them all as
/// observable cells that never block a move; the kind says how the motion layer
/// and the bags show them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EntityKind {
    /// UAVs hovering at fixed cells (aggregation): obstacles in the motion layer.
    ActiveUav,
    /// Home cells on the ground (homing): markers only.
    Home,
    /// Landed, inactive UAVs (obstacle avoidance): on the ground, below flying drones.
    InactiveUav,
}

impl EntityKind {
    /// Whether flying drones must keep their distance from this entity.
    pub fn blocks_flight(self) -> bool {
        matches!(self, EntityKind::ActiveUav)
    }

    /// Height of the entity's body centre, metres, given the hover height.
    pub fn height_m(self, hover_height_m: f64) -> f64 {
        match self {
            EntityKind::ActiveUav => hover_height_m,
            EntityKind::Home | EntityKind::InactiveUav => 0.0,
        }
    }
}

/// The grid of the control layer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Cells along x (`0..width`).
    pub width: u16,
    /// Cells along y (`0..height`).
    pub height: u16,
}

/// The swarm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentSpec {
    /// Number of swarm agents.
    pub count: u16,
    /// Perception range, cells, Chebyshev: entities farther away read (-1, -1).
    pub perception_range: u16,
    /// Observe only the `k` nearest entities (other agents and fixed ones) within
    /// the perception range, nearest first, instead of every entity by id: an
    /// observation of `2 + 2k` numbers whatever the swarm's size, so one policy
    /// shape serves any swarm. Unset: every entity by id (the paper's layout).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observe_nearest: Option<u16>,
    /// What each agent remembers of its own track this episode, appended to its
    /// observation in this order (`memory = ["visited", "time"]`). Empty: the
    /// observation is the current state alone (the paper's setting).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub memory: Vec<MemoryCue>,
}

/// A memory cue: something an agent's own track this episode tells it, added to
/// its observation so that a memoryless network can imitate controllers that
/// keep state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MemoryCue {
    /// For each 4-neighbour (right, left, forward, backward): 1 if the agent has
    /// stood on it this episode, 0 if not, -1 off the grid (4 values).
    Visited,
    /// The fraction of the episode elapsed (1 value).
    Time,
    /// The agent's last move, one-hot over the five actions (stop for the first
    /// step and for a move that was blocked) (5 values).
    LastMove,
}

impl MemoryCue {
    /// Every cue, in the order `--memory` lists them.
    pub const ALL: [MemoryCue; 3] = [MemoryCue::Visited, MemoryCue::Time, MemoryCue::LastMove];

    /// How many observation values the cue adds.
    pub const fn dim(self) -> usize {
        match self {
            MemoryCue::Visited => 4,
            MemoryCue::Time => 1,
            MemoryCue::LastMove => 5,
        }
    }

    /// Its name in scenario files and on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            MemoryCue::Visited => "visited",
            MemoryCue::Time => "time",
            MemoryCue::LastMove => "last_move",
        }
    }

    /// The cue called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// The fixed entities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntitySpec {
    /// What they are.
    pub kind: EntityKind,
    /// Their cells, `[x, y]`, in id order.
    pub cells: Vec<[u16; 2]>,
}

/// Episode settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeSpec {
    /// Control steps per episode.
    pub steps: u32,
    /// How ingestion finds a recording's control period, phase and episode
    /// length (`timing = "auto"` or `"pinned"`; auto when left out).
    #[serde(default)]
    pub timing: Timing,
}

/// How ingestion times a recording's control steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Timing {
    /// Ingestion infers a recording's control period, phase and episode length
    /// from the poses, and uses the scenario's own numbers (`[motion]
    /// control_period_s` and `takeoff_s`, `[episode] steps`) when they fit the
    /// inferred ones.
    #[default]
    Auto,
    /// Ingestion uses `[motion] control_period_s`, `[motion] takeoff_s` and
    /// `[episode] steps` as written.
    Pinned,
    /// For a swarm that does not hover between moves (a flock, a formation
    /// flight): each robot's pose is read every `[motion] control_period_s`
    /// from `takeoff_s` after each episode's start, as the nearest cell, and
    /// walked as the grid world moves (one move per step, never into a cell
    /// another agent holds); the report counts the steps where that lagged.
    Sampled,
}

/// Cohesion-feature settings.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// Sort the other agents' part of each feature vector nearest first (agents are
    /// homogeneous, so their order by id carries no meaning). Off by default, as in
    /// the paper.
    #[serde(default)]
    pub sort_agents: bool,
}

/// The per-agent, per-step reward.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RewardSpec {
    /// `k = 1 + #{other agents within threshold}`; `r = k c` if `k > 1`, else `-c`.
    Aggregation {
        /// Cells (Euclidean); an agent at exactly this distance counts.
        threshold: f32,
        /// Reward scale.
        #[serde(default = "one")]
        c: f32,
    },
    /// `r = c * max over homes h of (-dist(i, h))`.
    Homing {
        /// Reward scale.
        #[serde(default = "one")]
        c: f32,
    },
    /// `-collision_penalty` on an inactive UAV's cell, else `-revisit_penalty` on a
    /// cell the agent already visited this episode (the start cell counts), else 0.
    ObstacleAvoidance {
        /// Penalty for standing on an inactive UAV's cell.
        collision_penalty: f32,
        /// Penalty for standing on an already visited cell.
        revisit_penalty: f32,
    },
}

fn one() -> f32 {
    1.0
}
