//! The control layer: the paper's Dec-POMDP grid world, vectorised over many
//! environments in flat arrays (struct of arrays), with no allocation per step.
//!
//! All environments run in lockstep: they are reset together and an episode ends
//! for all of them after `episode.steps` steps. Moves resolve one agent at a time in
//! id order; a move off the grid or into a cell another agent holds leaves the agent
//! in place; rewards, observations and cohesion features (the paper's eq. 2) are
//! computed on the state after the step.

use crate::rng::Rng;
use crate::scenario::{RewardSpec, Scenario};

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

#[derive(Debug, Clone, Copy)]
enum Reward {
    Aggregation { threshold_sq: i32, c: f32 },
    Homing { c: f32 },
    Obstacle { collision: f32, revisit: f32 },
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
    candidates: Vec<(i16, usize, i16, i16)>,
    obs_dim: usize,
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
    /// `n_envs` copies of `scenario`, all agents parked until the first reset.
    pub fn new(scenario: &Scenario, n_envs: usize) -> Self {
        let n_agents = scenario.n_agents();
        let n_fixed = scenario.n_fixed();
        let (w, h) = (scenario.grid.width, scenario.grid.height);
        let (wi, hi) = (usize::from(w), usize::from(h));
        let diagonal = (f32::from(w - 1).powi(2) + f32::from(h - 1).powi(2)).sqrt();
        let mut dist = vec![0.0; wi * hi];
        for dx in 0..wi {
            for dy in 0..hi {
                dist[dx * hi + dy] = ((dx * dx + dy * dy) as f32).sqrt();
            }
        }
        let neg_norm_dist = dist.iter().map(|d| -d / diagonal).collect();
        let fixed_x: Vec<i16> = scenario
            .entities
            .cells
            .iter()
            .map(|c| c[0] as i16)
            .collect();
        let fixed_y: Vec<i16> = scenario
            .entities
            .cells
            .iter()
            .map(|c| c[1] as i16)
            .collect();
        let mut fixed_cell = vec![false; wi * hi];
        for (&fx, &fy) in fixed_x.iter().zip(&fixed_y) {
            fixed_cell[fy as usize * wi + fx as usize] = true;
        }
        let reward = match scenario.reward {
            RewardSpec::Aggregation { threshold, c } => Reward::Aggregation {
                // Distances between cells are sqrt of integers: compare squares.
                threshold_sq: (threshold * threshold).floor() as i32,
                c,
            },
            RewardSpec::Homing { c } => Reward::Homing { c },
            RewardSpec::ObstacleAvoidance {
                collision_penalty,
                revisit_penalty,
            } => Reward::Obstacle {
                collision: collision_penalty,
                revisit: revisit_penalty,
            },
        };
        let words = (wi * hi).div_ceil(64);
        let slots = n_envs * n_agents;
        Self {
            n_envs,
            n_agents,
            n_fixed,
            width: w as i16,
            height: h as i16,
            range: scenario.agents.perception_range.min(i16::MAX as u16) as i16,
            steps: scenario.episode.steps,
            t: scenario.episode.steps,
            reward,
            sort_agents: scenario.features.sort_agents,
            nearest: scenario.agents.observe_nearest.map(usize::from),
            candidates: Vec::with_capacity(n_agents + n_fixed),
            obs_dim: scenario.obs_dim(),
            feat_dim: scenario.feature_dim(),
            state_dim: scenario.state_dim(),
            inv_x: 1.0 / f32::from(w - 1),
            inv_y: 1.0 / f32::from(h - 1),
            neg_norm_dist,
            dist,
            fixed_x,
            fixed_y,
            fixed_cell,
            x: vec![0; slots],
            y: vec![0; slots],
            occupancy: vec![0; n_envs * wi * hi],
            visited: vec![0; slots * words],
            words,
            obs: vec![0.0; slots * scenario.obs_dim()],
            features: vec![0.0; slots * scenario.feature_dim()],
            state: vec![0.0; n_envs * scenario.state_dim()],
            rewards: vec![0.0; slots],
            returns: vec![0.0; slots],
        }
    }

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
        self.fixed_cell[cell.y as usize * self.width as usize + cell.x as usize]
    }
    /// Whether agent `agent` of `env` has stood on `cell` (on the grid) this episode.
    pub fn visited(&self, env: usize, agent: usize, cell: Cell) -> bool {
        let bit = cell.y as usize * self.width as usize + cell.x as usize;
        let base = (env * self.n_agents + agent) * self.words;
        self.visited[base + bit / 64] & (1 << (bit % 64)) != 0
    }
    /// Euclidean distance between two cells, in cells.
    pub fn distance(&self, a: Cell, b: Cell) -> f32 {
        let (dx, dy) = ((a.x - b.x).unsigned_abs(), (a.y - b.y).unsigned_abs());
        self.dist[usize::from(dx) * self.height as usize + usize::from(dy)]
    }

    fn cell_index(&self, env: usize, cell: Cell) -> usize {
        let (w, h) = (self.width as usize, self.height as usize);
        env * w * h + cell.y as usize * w + cell.x as usize
    }

    /// Starts a new episode in every environment from random distinct cells that no
    /// agent and no fixed entity holds; environment `e` draws from `rngs[e]`.
    pub fn reset_random(&mut self, rngs: &mut [Rng]) {
        let (w, h) = (self.width as u32, self.height as u32);
        for env in 0..self.n_envs {
            self.clear_env(env);
            let rng = &mut rngs[env % rngs.len().max(1)];
            for agent in 0..self.n_agents {
                loop {
                    let cell = Cell::new(rng.below(w) as i16, rng.below(h) as i16);
                    if !self.is_fixed(cell) && self.occupant(env, cell).is_none() {
                        self.place(env, agent, cell);
                        break;
                    }
                }
            }
        }
        self.t = 0;
        self.observe_all();
    }

    /// Starts a new episode in every environment from given cells,
    /// `starts[env][agent]` (e.g. the initial states of recorded demonstrations).
    pub fn reset_with(&mut self, starts: &[Vec<Cell>]) -> Result<(), EnvError> {
        if starts.len() != self.n_envs {
            return Err(EnvError::BadStart {
                env: starts.len().min(self.n_envs),
                problem: format!(
                    "{} initial states for {} environments",
                    starts.len(),
                    self.n_envs
                ),
            });
        }
        for (env, cells) in starts.iter().enumerate() {
            if cells.len() != self.n_agents {
                return Err(EnvError::BadStart {
                    env,
                    problem: format!("{} cells for {} agents", cells.len(), self.n_agents),
                });
            }
            for (i, cell) in cells.iter().enumerate() {
                if !self.on_grid(*cell) {
                    return Err(EnvError::BadStart {
                        env,
                        problem: format!("agent {i} at ({}, {}) is off the grid", cell.x, cell.y),
                    });
                }
                if cells[..i].contains(cell) {
                    return Err(EnvError::BadStart {
                        env,
                        problem: format!("two agents share cell ({}, {})", cell.x, cell.y),
                    });
                }
            }
        }
        for (env, cells) in starts.iter().enumerate() {
            self.clear_env(env);
            for (agent, cell) in cells.iter().enumerate() {
                self.place(env, agent, *cell);
            }
        }
        self.t = 0;
        self.observe_all();
        Ok(())
    }

    fn clear_env(&mut self, env: usize) {
        let cells = self.width as usize * self.height as usize;
        self.occupancy[env * cells..(env + 1) * cells].fill(0);
        let a = self.n_agents;
        let words = self.words;
        self.visited[env * a * words..(env + 1) * a * words].fill(0);
        self.returns[env * a..(env + 1) * a].fill(0.0);
        self.rewards[env * a..(env + 1) * a].fill(0.0);
    }

    fn place(&mut self, env: usize, agent: usize, cell: Cell) {
        let i = env * self.n_agents + agent;
        self.x[i] = cell.x;
        self.y[i] = cell.y;
        let index = self.cell_index(env, cell);
        self.occupancy[index] = agent as u16 + 1;
        self.mark_visited(i, cell);
    }

    /// Sets the visited bit; returns whether it was already set.
    #[inline]
    fn mark_visited(&mut self, slot: usize, cell: Cell) -> bool {
        let bit = cell.y as usize * self.width as usize + cell.x as usize;
        let word = &mut self.visited[slot * self.words + bit / 64];
        let mask = 1u64 << (bit % 64);
        let was = *word & mask != 0;
        *word |= mask;
        was
    }

    /// Applies one action per agent (`actions[env * n_agents + agent]`), then
    /// computes rewards, observations, features and states.
    pub fn step(&mut self, actions: &[u8]) -> Result<(), EnvError> {
        let expected = self.n_envs * self.n_agents;
        if actions.len() != expected {
            return Err(EnvError::ActionCount {
                expected,
                got: actions.len(),
            });
        }
        if let Some(i) = actions.iter().position(|&a| usize::from(a) >= N_ACTIONS) {
            return Err(EnvError::BadAction {
                env: i / self.n_agents,
                agent: i % self.n_agents,
                action: actions[i],
            });
        }
        if self.done() {
            return Err(EnvError::EpisodeOver { steps: self.steps });
        }
        let a = self.n_agents;
        let (w, h) = (self.width, self.height);
        let cells = w as usize * h as usize;
        for env in 0..self.n_envs {
            let occupancy = &mut self.occupancy[env * cells..(env + 1) * cells];
            for agent in 0..a {
                let i = env * a + agent;
                let (dx, dy) = ACTION_DELTAS[usize::from(actions[i])];
                if dx == 0 && dy == 0 {
                    continue;
                }
                let (nx, ny) = (self.x[i] + dx, self.y[i] + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let to = ny as usize * w as usize + nx as usize;
                if occupancy[to] != 0 {
                    continue;
                }
                occupancy[self.y[i] as usize * w as usize + self.x[i] as usize] = 0;
                occupancy[to] = agent as u16 + 1;
                self.x[i] = nx;
                self.y[i] = ny;
            }
        }
        self.t += 1;
        self.reward_all();
        self.observe_all();
        Ok(())
    }

    fn reward_all(&mut self) {
        let a = self.n_agents;
        let hs = self.height as usize;
        match self.reward {
            Reward::Aggregation { threshold_sq, c } => {
                for env in 0..self.n_envs {
                    let base = env * a;
                    for i in 0..a {
                        let (xi, yi) = (i32::from(self.x[base + i]), i32::from(self.y[base + i]));
                        let mut k = 1;
                        for j in 0..a {
                            let dx = i32::from(self.x[base + j]) - xi;
                            let dy = i32::from(self.y[base + j]) - yi;
                            k += i32::from(j != i && dx * dx + dy * dy <= threshold_sq);
                        }
                        let r = if k > 1 { k as f32 * c } else { -c };
                        self.rewards[base + i] = r;
                        self.returns[base + i] += r;
                    }
                }
            }
            Reward::Homing { c } => {
                for slot in 0..self.n_envs * a {
                    let (xi, yi) = (self.x[slot], self.y[slot]);
                    let mut best = f32::INFINITY;
                    for (&fx, &fy) in self.fixed_x.iter().zip(&self.fixed_y) {
                        let d = self.dist[usize::from((fx - xi).unsigned_abs()) * hs
                            + usize::from((fy - yi).unsigned_abs())];
                        best = best.min(d);
                    }
                    let r = -c * best;
                    self.rewards[slot] = r;
                    self.returns[slot] += r;
                }
            }
            Reward::Obstacle { collision, revisit } => {
                let w = self.width as usize;
                for slot in 0..self.n_envs * a {
                    let cell = Cell::new(self.x[slot], self.y[slot]);
                    let seen = self.mark_visited(slot, cell);
                    let r = if self.fixed_cell[cell.y as usize * w + cell.x as usize] {
                        -collision
                    } else if seen {
                        -revisit
                    } else {
                        0.0
                    };
                    self.rewards[slot] = r;
                    self.returns[slot] += r;
                }
            }
        }
        if !matches!(self.reward, Reward::Obstacle { .. }) {
            // Keep the visited sets for coverage and scripted explorers.
            for slot in 0..self.n_envs * a {
                let cell = Cell::new(self.x[slot], self.y[slot]);
                self.mark_visited(slot, cell);
            }
        }
    }

    fn observe_all(&mut self) {
        let a = self.n_agents;
        let (od, fd, sd) = (self.obs_dim, self.feat_dim, self.state_dim);
        let hs = self.height as usize;
        let range = self.range;
        let (inv_x, inv_y) = (self.inv_x, self.inv_y);
        let progress = self.t as f32 / self.steps as f32;
        for env in 0..self.n_envs {
            let base = env * a;
            let xs = &self.x[base..base + a];
            let ys = &self.y[base..base + a];
            // Global state: every agent, every fixed entity, elapsed fraction.
            let state = &mut self.state[env * sd..(env + 1) * sd];
            let mut k = 0;
            for (&x, &y) in xs
                .iter()
                .zip(ys)
                .chain(self.fixed_x.iter().zip(&self.fixed_y))
            {
                state[k] = f32::from(x) * inv_x;
                state[k + 1] = f32::from(y) * inv_y;
                k += 2;
            }
            state[k] = progress;
            for i in 0..a {
                let (xi, yi) = (xs[i], ys[i]);
                let obs = &mut self.obs[(base + i) * od..(base + i + 1) * od];
                let feat = &mut self.features[(base + i) * fd..(base + i + 1) * fd];
                obs[0] = f32::from(xi) * inv_x;
                obs[1] = f32::from(yi) * inv_y;
                let others = xs
                    .iter()
                    .zip(ys)
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, p)| p)
                    .chain(self.fixed_x.iter().zip(&self.fixed_y));
                let by_id = self.nearest.is_none();
                self.candidates.clear();
                for (f, (&x, &y)) in others.enumerate() {
                    let (dx, dy) = ((x - xi).unsigned_abs(), (y - yi).unsigned_abs());
                    let chebyshev = dx.max(dy) as i16;
                    let seen = chebyshev <= range;
                    if by_id {
                        let o = 2 + 2 * f;
                        obs[o] = if seen { f32::from(x) * inv_x } else { -1.0 };
                        obs[o + 1] = if seen { f32::from(y) * inv_y } else { -1.0 };
                    } else if seen {
                        self.candidates.push((chebyshev, f, x, y));
                    }
                    feat[f] = self.neg_norm_dist[usize::from(dx) * hs + usize::from(dy)];
                }
                if let Some(k) = self.nearest {
                    // Nearest first; ties in entity order (other agents by id,
                    // then fixed entities by id).
                    let take = k.min(self.candidates.len());
                    if take > 0 && take < self.candidates.len() {
                        self.candidates.select_nth_unstable(take - 1);
                    }
                    self.candidates[..take].sort_unstable();
                    for slot in 0..k {
                        let o = 2 + 2 * slot;
                        match self.candidates.get(slot).filter(|_| slot < take) {
                            Some(&(_, _, x, y)) => {
                                obs[o] = f32::from(x) * inv_x;
                                obs[o + 1] = f32::from(y) * inv_y;
                            }
                            None => {
                                obs[o] = -1.0;
                                obs[o + 1] = -1.0;
                            }
                        }
                    }
                }
                if self.sort_agents && a > 2 {
                    // Nearest first: features are minus distances, so descending.
                    feat[..a - 1].sort_unstable_by(|p, q| q.total_cmp(p));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(name: &str) -> Scenario {
        Scenario::resolve(name).unwrap()
    }

    #[test]
    fn nearest_observations_list_the_closest_entities_first() {
        let mut s = scenario("aggregation");
        s.agents.observe_nearest = Some(2);
        assert_eq!(s.obs_dim(), 6);
        let mut env = VecEnv::new(&s, 1);
        env.reset_with(&[vec![Cell::new(0, 0), Cell::new(1, 0), Cell::new(5, 5)]])
            .unwrap();
        let o = env.observations();
        let g = 1.0 / 9.0;
        // Agent 0: agent 1 (1 cell) then agent 2 (5 cells); the UAVs are 7 away.
        assert_eq!(&o[0..6], &[0.0, 0.0, g, 0.0, 5.0 * g, 5.0 * g]);
        // Agent 2: both UAVs are 3 cells away, nearer than the agents (5).
        assert_eq!(
            &o[12..18],
            &[5.0 * g, 5.0 * g, 2.0 * g, 7.0 * g, 7.0 * g, 2.0 * g]
        );
        // Agent 1 at (1, 0): agent 0 (1), agent 2 (5); UAV (2, 7) is 7 away, (7, 2) 6.
        assert_eq!(&o[6..12], &[g, 0.0, 0.0, 0.0, 5.0 * g, 5.0 * g]);
        // Fewer entities in range than slots read (-1, -1).
        s.agents.observe_nearest = Some(5);
        let mut env = VecEnv::new(&s, 1);
        env.reset_with(&[vec![Cell::new(0, 0), Cell::new(1, 0), Cell::new(9, 9)]])
            .unwrap();
        let o = &env.observations()[0..12];
        assert_eq!(&o[2..4], &[g, 0.0]);
        assert!(o[4..].iter().all(|&v| v == -1.0), "{o:?}");
    }

    #[test]
    fn the_larger_swarms_step() {
        for s in Scenario::large().unwrap() {
            let mut env = VecEnv::new(&s, 2);
            env.reset_random(&mut [Rng::new(1), Rng::new(2)]);
            assert_eq!(env.observations().len(), 2 * s.n_agents() * 14);
            let actions = vec![1u8; 2 * s.n_agents()];
            env.step(&actions).unwrap();
            assert!(env.rewards().iter().all(|r| r.is_finite()));
        }
    }

    fn env_at(name: &str, cells: &[(i16, i16)]) -> VecEnv {
        let s = scenario(name);
        let mut env = VecEnv::new(&s, 1);
        let starts = vec![cells.iter().map(|&(x, y)| Cell::new(x, y)).collect()];
        env.reset_with(&starts).unwrap();
        env
    }

    #[test]
    fn moves_are_blocked_by_agents_and_walls() {
        let mut env = env_at("aggregation", &[(0, 0), (1, 0), (5, 5)]);
        // Agent 0 left (off grid), agent 1 left (into agent 0), agent 2 right.
        env.step(&[2, 2, 1]).unwrap();
        assert_eq!(env.cell(0, 0), Cell::new(0, 0));
        assert_eq!(env.cell(0, 1), Cell::new(1, 0));
        assert_eq!(env.cell(0, 2), Cell::new(6, 5));
    }

    #[test]
    fn moves_resolve_in_id_order() {
        // Agent 0 moves right into the cell agent 1 leaves only after agent 0 tried:
        // it stays; agent 1 moves on.
        let mut env = env_at("aggregation", &[(0, 0), (1, 0), (5, 5)]);
        env.step(&[1, 1, 0]).unwrap();
        assert_eq!(env.cell(0, 0), Cell::new(0, 0));
        assert_eq!(env.cell(0, 1), Cell::new(2, 0));
        // Agent 1 leaves first, then agent 0 can follow it.
        let mut env = env_at("aggregation", &[(1, 0), (0, 0), (5, 5)]);
        env.step(&[1, 1, 0]).unwrap();
        assert_eq!(env.cell(0, 0), Cell::new(2, 0));
        assert_eq!(env.cell(0, 1), Cell::new(1, 0));
    }

    #[test]
    fn aggregation_reward_by_hand() {
        // (0,0), (1,1) within 1.5 of each other (sqrt 2); (5,5) alone.
        let mut env = env_at("aggregation", &[(0, 0), (1, 1), (5, 5)]);
        env.step(&[0, 0, 0]).unwrap();
        assert_eq!(env.rewards(), &[2.0, 2.0, -1.0]);
        // An L of three: everyone within 1.5 of both others.
        let mut env = env_at("aggregation", &[(0, 0), (1, 0), (0, 1)]);
        env.step(&[0, 0, 0]).unwrap();
        assert_eq!(env.rewards(), &[3.0, 3.0, 3.0]);
        // A row of three: the ends are 2 apart.
        let mut env = env_at("aggregation", &[(0, 0), (1, 0), (2, 0)]);
        env.step(&[0, 0, 0]).unwrap();
        assert_eq!(env.rewards(), &[2.0, 3.0, 2.0]);
        assert!((env.episode_return(0) - 7.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn homing_reward_by_hand() {
        // Homes at (7,7), (8,7), (7,8).
        let mut env = env_at("homing", &[(7, 7), (0, 0), (8, 9)]);
        env.step(&[0, 0, 0]).unwrap();
        let r = env.rewards();
        assert_eq!(r[0], 0.0);
        assert!((r[1] - -(98f32).sqrt()).abs() < 1e-6);
        assert!((r[2] - -(2f32).sqrt()).abs() < 1e-6);
    }

    #[test]
    fn obstacle_reward_by_hand() {
        // Inactive UAVs at (3,3), (6,4), (4,7). Agent 0 steps onto (3,3); agent 1
        // stops (its start cell counts as visited); agent 2 steps onto a new cell.
        let mut env = env_at("obstacle_avoidance", &[(2, 3), (0, 0), (9, 9)]);
        env.step(&[1, 0, 2]).unwrap();
        assert_eq!(env.rewards(), &[-10.0, -0.1, 0.0]);
        // Back to where agent 2 came from: visited.
        env.step(&[2, 3, 1]).unwrap();
        assert_eq!(env.rewards(), &[-0.1, 0.0, -0.1]);
    }

    #[test]
    fn observations_and_features_by_hand() {
        let s = scenario("aggregation");
        let mut env = VecEnv::new(&s, 1);
        env.reset_with(&[vec![Cell::new(0, 0), Cell::new(9, 9), Cell::new(3, 4)]])
            .unwrap();
        let obs = &env.observations()[..10];
        let n = 1.0 / 9.0;
        // Own (0,0); agent 1 at (9,9) is 9 cells away (> 6): hidden; agent 2 seen;
        // active UAVs at (2,7) seen (7 > 6? Chebyshev max(2,7) = 7: hidden) and (7,2)
        // (max(7,2) = 7: hidden).
        assert_eq!(
            obs,
            &[
                0.0,
                0.0,
                -1.0,
                -1.0,
                3.0 * n,
                4.0 * n,
                -1.0,
                -1.0,
                -1.0,
                -1.0
            ]
        );
        let diag = (2.0f32 * 81.0).sqrt();
        let f = &env.features()[..4];
        let expect = [
            -(162f32).sqrt() / diag,
            -5.0 / diag,
            -(53f32).sqrt() / diag,
            -(53f32).sqrt() / diag,
        ];
        for (a, b) in f.iter().zip(expect) {
            assert!((a - b).abs() < 1e-6, "{f:?} vs {expect:?}");
        }
    }

    #[test]
    fn bad_actions_are_refused() {
        let mut env = env_at("aggregation", &[(0, 0), (1, 0), (2, 0)]);
        assert!(matches!(
            env.step(&[0, 0]),
            Err(EnvError::ActionCount {
                expected: 3,
                got: 2
            })
        ));
        assert!(matches!(
            env.step(&[0, 5, 0]),
            Err(EnvError::BadAction {
                agent: 1,
                action: 5,
                ..
            })
        ));
        for _ in 0..50 {
            env.step(&[0, 0, 0]).unwrap();
        }
        assert!(env.done());
        assert!(matches!(
            env.step(&[0, 0, 0]),
            Err(EnvError::EpisodeOver { .. })
        ));
    }

    #[test]
    fn bad_starts_are_refused() {
        let s = scenario("homing");
        let mut env = VecEnv::new(&s, 1);
        let err = env
            .reset_with(&[vec![Cell::new(0, 0), Cell::new(0, 0), Cell::new(1, 1)]])
            .unwrap_err();
        assert!(err.to_string().contains("share cell (0, 0)"), "{err}");
        let err = env
            .reset_with(&[vec![Cell::new(0, 0), Cell::new(10, 0), Cell::new(1, 1)]])
            .unwrap_err();
        assert!(err.to_string().contains("off the grid"), "{err}");
    }

    #[test]
    fn sorted_features_put_the_nearest_agent_first() {
        let mut s = scenario("aggregation");
        s.features.sort_agents = true;
        let mut env = VecEnv::new(&s, 1);
        env.reset_with(&[vec![Cell::new(0, 0), Cell::new(9, 9), Cell::new(1, 0)]])
            .unwrap();
        let f = &env.features()[..2];
        assert!(f[0] > f[1], "{f:?}");
    }

    #[test]
    fn action_to_inverts_the_deltas() {
        let c = Cell::new(4, 4);
        for (a, (dx, dy)) in ACTION_DELTAS.iter().enumerate() {
            assert_eq!(c.action_to(Cell::new(4 + dx, 4 + dy)), Some(a as u8));
        }
        assert_eq!(c.action_to(Cell::new(6, 4)), None);
    }
}
