//! The control layer: the paper's Dec-POMDP grid world, vectorised over many
//! environments in flat arrays (struct of arrays), with no allocation per step.
//!
//! All environments run in lockstep: they are reset together and an episode ends
//! for all of them after `episode.steps` steps. Moves resolve one agent at a time in
//! id order; a move off the grid or into a cell another agent holds leaves the agent
//! in place; rewards, observations and cohesion features (the paper's eq. 2) are
//! computed on the state after the step.
//!
//! The grid world is split by concern: `build` turns a scenario into the
//! precomputed tables, `step` resets and moves agents, `rewards` scores the three
//! scenarios and `observe` writes observations, cohesion features and the global
//! state.

mod build;
mod observe;
mod rewards;
mod step;
#[cfg(test)]
mod tests;

use rewards::Reward;

/// Number of actions: 0 stop, 1 right (+x), 2 left (-x), 3 forward (+y), 4 backward (-y).
pub const N_ACTIONS: usize = 5;

/// The cell offset (dx, dy) of each action.
pub const ACTION_DELTAS: [(i16, i16); N_ACTIONS] = [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)];

/// A grid cell.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct Cell {
    /// Column, `0..width`.
    pub x: i16,
    /// Row, `0..height`.
    pub y: i16,
}

impl Cell {
    /// The cell at (x, y).
    pub const fn new(x: i16, y: i16) -> Self {
        Self { x, y }
    }

    /// The action that moves from `self` to the 4-neighbour `to`, if it is one (or
    /// stop for the same cell).
    pub fn action_to(self, to: Cell) -> Option<u8> {
        let delta = (to.x - self.x, to.y - self.y);
        ACTION_DELTAS
            .iter()
            .position(|d| *d == delta)
            .map(|a| a as u8)
    }
}

/// Why a step or a reset was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvError {
    /// The action slice has the wrong length.
    #[error("expected {expected} actions (environments x agents), got {got}")]
    ActionCount {
        /// n_envs * n_agents.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// An action is not in `0..5`.
    #[error("action {action} for environment {env}, agent {agent} is not one of 0..5")]
    BadAction {
        /// Environment index.
        env: usize,
        /// Agent id.
        agent: usize,
        /// The value.
        action: u8,
    },
    /// Initial cells that cannot start an episode.
    #[error("initial state for environment {env}: {problem}")]
    BadStart {
        /// Environment index.
        env: usize,
        /// What is wrong.
        problem: String,
    },
    /// Stepping past the end of the episode.
    #[error("the episode is over after {steps} steps; reset before stepping again")]
    EpisodeOver {
        /// Episode length.
        steps: u32,
    },
}

/// Many copies of one scenario's grid world, stepped together.
#[derive(Debug, Clone)]
pub struct VecEnv {
    n_envs: usize,
    n_agents: usize,
    n_fixed: usize,
    width: i16,
    height: i16,
    range: i16,
    steps: u32,
    t: u32,
    reward: Reward,
    sort_agents: bool,
    /// Observe only this many nearest entities (`agents.observe_nearest`).
    nearest: Option<usize>,
    /// Scratch for the nearest-entity search: (Chebyshev distance, order, x, y).
    candidates: Vec<observe::Candidate>,
    obs_dim: usize,
    /// Where the memory cues start in an observation.
    cue_offset: usize,
    /// The memory cues, in observation order (`agents.memory`).
    memory: Vec<crate::scenario::MemoryCue>,
    /// Each agent's last move as the action that made it (0 for none or a
    /// blocked one), `[env * n_agents + agent]`.
    last_move: Vec<u8>,
    /// Scratch for one agent's cue values.
    cue_scratch: Vec<f32>,
    feat_dim: usize,
    state_dim: usize,
    /// 1 / (width - 1), 1 / (height - 1).
    inv_x: f32,
    inv_y: f32,
    /// -euclid(dx, dy) / diagonal, indexed `dx * height + dy` (dx, dy >= 0).
    neg_norm_dist: Vec<f32>,
    /// euclid(dx, dy), same indexing.
    dist: Vec<f32>,
    fixed_x: Vec<i16>,
    fixed_y: Vec<i16>,
    /// For each cell, whether a fixed entity stands on it (obstacle avoidance).
    fixed_cell: Vec<bool>,
    /// Agent positions, `[env * n_agents + agent]`.
    x: Vec<i16>,
    y: Vec<i16>,
    /// Cell occupancy per environment: agent id + 1, or 0 when free.
    occupancy: Vec<u16>,
    /// Visited-cell bitsets, `[(env * n_agents + agent) * words + w]`.
    visited: Vec<u64>,
    words: usize,
    obs: Vec<f32>,
    features: Vec<f32>,
    state: Vec<f32>,
    rewards: Vec<f32>,
    returns: Vec<f32>,
}

impl VecEnv {
    /// Number of environments.
    pub fn n_envs(&self) -> usize {
        self.n_envs
    }
    /// Agents per environment.
    pub fn n_agents(&self) -> usize {
        self.n_agents
    }
    /// Fixed entities per environment.
    pub fn n_fixed(&self) -> usize {
        self.n_fixed
    }
    /// Grid width and height.
    pub fn grid(&self) -> (i16, i16) {
        (self.width, self.height)
    }
    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Feature length.
    pub fn feature_dim(&self) -> usize {
        self.feat_dim
    }
    /// Global-state length.
    pub fn state_dim(&self) -> usize {
        self.state_dim
    }
    /// Steps taken in the current episode.
    pub fn t(&self) -> u32 {
        self.t
    }
    /// Steps per episode.
    pub fn episode_steps(&self) -> u32 {
        self.steps
    }
    /// Whether the current episode has ended (also true before the first reset).
    pub fn done(&self) -> bool {
        self.t >= self.steps
    }

    /// Observations, `[env][agent][obs_dim]`, flat.
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }
    /// Cohesion features, `[env][agent][feature_dim]`, flat.
    pub fn features(&self) -> &[f32] {
        &self.features
    }
    /// Global states for a centralised critic, `[env][state_dim]`, flat.
    pub fn states(&self) -> &[f32] {
        &self.state
    }
    /// Rewards of the last step, `[env][agent]`.
    pub fn rewards(&self) -> &[f32] {
        &self.rewards
    }
    /// Each agent's summed reward this episode, `[env][agent]`.
    pub fn agent_returns(&self) -> &[f32] {
        &self.returns
    }
    /// The episode return of environment `env` so far: each agent's sum, averaged
    /// over agents (the figure every command reports).
    pub fn episode_return(&self, env: usize) -> f32 {
        let a = self.n_agents;
        self.returns[env * a..(env + 1) * a].iter().sum::<f32>() / a as f32
    }

    /// Where agent `agent` of environment `env` stands.
    pub fn cell(&self, env: usize, agent: usize) -> Cell {
        let i = env * self.n_agents + agent;
        Cell::new(self.x[i], self.y[i])
    }
    /// The fixed entities' cells, in id order.
    pub fn fixed_cells(&self) -> impl Iterator<Item = Cell> + '_ {
        self.fixed_x
            .iter()
            .zip(&self.fixed_y)
            .map(|(&x, &y)| Cell::new(x, y))
    }
    /// Whether `cell` is on the grid.
    pub fn on_grid(&self, cell: Cell) -> bool {
        cell.x >= 0 && cell.y >= 0 && cell.x < self.width && cell.y < self.height
    }
    /// The agent standing on `cell` in environment `env`, if any (`cell` on the grid).
    pub fn occupant(&self, env: usize, cell: Cell) -> Option<usize> {
        let index = self.cell_index(env, cell);
        self.occupancy[index].checked_sub(1).map(usize::from)
    }
    /// Whether a fixed entity stands on `cell` (on the grid).
    pub fn is_fixed(&self, cell: Cell) -> bool {
        self.on_grid(cell) && self.fixed_cell[self.grid_index(cell)]
    }
    /// Whether agent `agent` of `env` has stood on `cell` (on the grid) this episode.
    pub fn visited(&self, env: usize, agent: usize, cell: Cell) -> bool {
        let bit = self.grid_index(cell);
        let base = (env * self.n_agents + agent) * self.words;
        self.visited[base + bit / 64] & (1 << (bit % 64)) != 0
    }
    /// Euclidean distance between two cells, in cells.
    pub fn distance(&self, a: Cell, b: Cell) -> f32 {
        let (dx, dy) = ((a.x - b.x).unsigned_abs(), (a.y - b.y).unsigned_abs());
        self.dist[usize::from(dx) * self.height as usize + usize::from(dy)]
    }

    /// Row-major index of `cell` (on the grid) within one environment's grid.
    #[inline]
    fn grid_index(&self, cell: Cell) -> usize {
        cell.y as usize * self.width as usize + cell.x as usize
    }

    /// Index of `cell` (on the grid) of environment `env` in the occupancy array.
    fn cell_index(&self, env: usize, cell: Cell) -> usize {
        let (w, h) = (self.width as usize, self.height as usize);
        env * w * h + self.grid_index(cell)
    }
}
