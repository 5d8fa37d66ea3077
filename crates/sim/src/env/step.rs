//! Resetting and stepping a [`VecEnv`]: start cells (random or given), the
//! agents' moves in id order, and the visited-cell bookkeeping.

use super::{ACTION_DELTAS, Cell, EnvError, N_ACTIONS, Reward, VecEnv};
use crate::rng::Rng;

impl VecEnv {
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
        self.check_starts(starts)?;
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

    /// Advances every environment one step to the cells a recording shows,
    /// `cells[env][agent]`, as a step that ended there would: the cells are
    /// visited, each agent's last move is the action that explains it (stop
    /// when none does), and observations, features and states are recomputed
    /// (rewards are not). Demonstrations are read this way, so that what an
    /// agent remembers of its track (`agents.memory`) is what it would
    /// remember flying it. Past the episode's last step the clock stays there.
    pub fn follow(&mut self, cells: &[Vec<Cell>]) -> Result<(), EnvError> {
        self.check_starts(cells)?;
        let a = self.n_agents;
        let grid = self.width as usize * self.height as usize;
        for (env, row) in cells.iter().enumerate() {
            self.occupancy[env * grid..(env + 1) * grid].fill(0);
            for (agent, cell) in row.iter().enumerate() {
                let i = env * a + agent;
                self.last_move[i] = Cell::new(self.x[i], self.y[i])
                    .action_to(*cell)
                    .unwrap_or(0);
                self.place(env, agent, *cell);
            }
        }
        self.t = (self.t + 1).min(self.steps);
        self.observe_all();
        Ok(())
    }

    /// Refuses start cells that are too few or too many, off the grid or shared.
    fn check_starts(&self, starts: &[Vec<Cell>]) -> Result<(), EnvError> {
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
        self.last_move[env * a..(env + 1) * a].fill(0);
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
    pub(super) fn mark_visited(&mut self, slot: usize, cell: Cell) -> bool {
        let bit = self.grid_index(cell);
        let word = &mut self.visited[slot * self.words + bit / 64];
        let mask = 1u64 << (bit % 64);
        let was = *word & mask != 0;
        *word |= mask;
        was
    }

    /// Applies one action per agent (`actions[env * n_agents + agent]`), then
    /// computes rewards, observations, features and states.
    pub fn step(&mut self, actions: &[u8]) -> Result<(), EnvError> {
        self.check_actions(actions)?;
        self.move_agents(actions);
        self.t += 1;
        self.reward_all();
        if !matches!(self.reward, Reward::Obstacle { .. }) {
            // Keep the visited sets for coverage and scripted explorers.
            self.mark_all_visited();
        }
        self.observe_all();
        Ok(())
    }

    /// Refuses an action slice of the wrong length, an action out of range, or a
    /// step after the end of the episode.
    fn check_actions(&self, actions: &[u8]) -> Result<(), EnvError> {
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
        Ok(())
    }

    /// Moves every agent, one at a time in id order; a move off the grid or into
    /// an occupied cell leaves the agent where it is.
    fn move_agents(&mut self, actions: &[u8]) {
        let a = self.n_agents;
        let (w, h) = (self.width, self.height);
        let cells = w as usize * h as usize;
        for env in 0..self.n_envs {
            let occupancy = &mut self.occupancy[env * cells..(env + 1) * cells];
            for agent in 0..a {
                let i = env * a + agent;
                self.last_move[i] = 0;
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
                self.last_move[i] = actions[i];
            }
        }
    }

    /// Marks every agent's current cell as visited.
    fn mark_all_visited(&mut self) {
        for slot in 0..self.n_envs * self.n_agents {
            let cell = Cell::new(self.x[slot], self.y[slot]);
            self.mark_visited(slot, cell);
        }
    }
}
