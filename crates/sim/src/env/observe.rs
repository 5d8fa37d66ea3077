//! What the agents and the critic see after each step: observations (own cell,
//! then every entity by id or the nearest few), cohesion features (the paper's
//! eq. 2: minus the normalised distance to every other entity) and the global
//! state.

use super::{ACTION_DELTAS, Cell, N_ACTIONS, VecEnv};
use crate::scenario::MemoryCue;

/// A seen entity while searching for the nearest: (Chebyshev distance, order
/// among the other entities, x, y).
pub(super) type Candidate = (i16, usize, i16, i16);

impl VecEnv {
    /// Recomputes every observation, feature vector and global state.
    pub(super) fn observe_all(&mut self) {
        let progress = self.t as f32 / self.steps as f32;
        for env in 0..self.n_envs {
            self.write_state(env, progress);
            for i in 0..self.n_agents {
                self.observe_agent(env, i);
                self.write_cues(env, i);
            }
        }
    }

    /// Global state of `env`: every agent, every fixed entity, elapsed fraction.
    fn write_state(&mut self, env: usize, progress: f32) {
        let a = self.n_agents;
        let sd = self.state_dim;
        let (inv_x, inv_y) = (self.inv_x, self.inv_y);
        let base = env * a;
        let xs = &self.x[base..base + a];
        let ys = &self.y[base..base + a];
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
    }

    /// Observation and cohesion features of agent `i` of `env`.
    fn observe_agent(&mut self, env: usize, i: usize) {
        let a = self.n_agents;
        let (od, fd) = (self.obs_dim, self.feat_dim);
        let hs = self.height as usize;
        let range = self.range;
        let (inv_x, inv_y) = (self.inv_x, self.inv_y);
        let base = env * a;
        let xs = &self.x[base..base + a];
        let ys = &self.y[base..base + a];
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
            write_nearest(&mut self.candidates, k, obs, (inv_x, inv_y));
        }
        if self.sort_agents && a > 2 {
            // Nearest first: features are minus distances, so descending.
            feat[..a - 1].sort_unstable_by(|p, q| q.total_cmp(p));
        }
    }
}

impl VecEnv {
    /// The memory cues of agent `i` of `env`, after its entity slots.
    fn write_cues(&mut self, env: usize, i: usize) {
        if self.memory.is_empty() {
            return;
        }
        let mut values = std::mem::take(&mut self.cue_scratch);
        values.clear();
        self.push_cues(env, i, &self.memory, &mut values);
        let start = (env * self.n_agents + i) * self.obs_dim + self.cue_offset;
        self.obs[start..start + values.len()].copy_from_slice(&values);
        self.cue_scratch = values;
    }

    /// Appends the values of `cues` for agent `i` of `env` to `out`.
    fn push_cues(&self, env: usize, i: usize, cues: &[MemoryCue], out: &mut Vec<f32>) {
        let at = self.cell(env, i);
        let last = usize::from(self.last_move[env * self.n_agents + i]);
        for cue in cues {
            match cue {
                MemoryCue::Visited => {
                    out.extend(ACTION_DELTAS[1..].iter().map(|&(dx, dy)| {
                        let next = Cell::new(at.x + dx, at.y + dy);
                        if !self.on_grid(next) {
                            -1.0
                        } else if self.visited(env, i, next) {
                            1.0
                        } else {
                            0.0
                        }
                    }));
                }
                MemoryCue::Time => out.push(self.t as f32 / self.steps.max(1) as f32),
                MemoryCue::LastMove => {
                    out.extend((0..N_ACTIONS).map(|a| if a == last { 1.0 } else { 0.0 }));
                }
            }
        }
    }

    /// The memory cues this environment's observations end with (`agents.memory`).
    pub fn memory(&self) -> &[MemoryCue] {
        &self.memory
    }

    /// Every agent's observation as a policy that remembers `cues` sees it
    /// (cues that need not be the scenario's): the entity part, then `cues`,
    /// `[env][agent][value]`, written over `out`.
    pub fn observations_with(&self, cues: &[MemoryCue], out: &mut Vec<f32>) {
        out.clear();
        for env in 0..self.n_envs {
            for i in 0..self.n_agents {
                let start = (env * self.n_agents + i) * self.obs_dim;
                out.extend_from_slice(&self.obs[start..start + self.cue_offset]);
                self.push_cues(env, i, cues, out);
            }
        }
    }
}

/// Writes the `k` nearest of `candidates` into the entity slots of `obs`,
/// nearest first with ties in entity order (other agents by id, then fixed
/// entities by id); slots left over read (-1, -1).
fn write_nearest(candidates: &mut [Candidate], k: usize, obs: &mut [f32], inv: (f32, f32)) {
    let (inv_x, inv_y) = inv;
    let take = k.min(candidates.len());
    if take > 0 && take < candidates.len() {
        candidates.select_nth_unstable(take - 1);
    }
    candidates[..take].sort_unstable();
    for slot in 0..k {
        let o = 2 + 2 * slot;
        match candidates.get(slot).filter(|_| slot < take) {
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
