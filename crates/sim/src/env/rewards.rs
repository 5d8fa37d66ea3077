//! The three scenario rewards, computed on the state after a step and summed
//! into each agent's return.

use super::{Cell, VecEnv};
use crate::scenario::RewardSpec;

/// A scenario's reward with its parameters in the form the step loop uses.
#[derive(Debug, Clone, Copy)]
pub(super) enum Reward {
    Aggregation { threshold_sq: i32, c: f32 },
    Homing { c: f32 },
    Obstacle { collision: f32, revisit: f32 },
}

impl Reward {
    /// The reward a scenario file specifies.
    pub(super) fn of(spec: &RewardSpec) -> Self {
        match *spec {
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
        }
    }
}

impl VecEnv {
    /// Sets every agent's reward for the step just taken and adds it to its return.
    pub(super) fn reward_all(&mut self) {
        match self.reward {
            Reward::Aggregation { threshold_sq, c } => self.reward_aggregation(threshold_sq, c),
            Reward::Homing { c } => self.reward_homing(c),
            Reward::Obstacle { collision, revisit } => self.reward_obstacle(collision, revisit),
        }
    }

    /// `k = 1 + #{other agents within the threshold}`; `k c` if `k > 1`, else `-c`.
    fn reward_aggregation(&mut self, threshold_sq: i32, c: f32) {
        let a = self.n_agents;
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

    /// `-c` times the distance to the nearest home.
    fn reward_homing(&mut self, c: f32) {
        let hs = self.height as usize;
        for slot in 0..self.n_envs * self.n_agents {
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

    /// `-collision` on an inactive UAV's cell, else `-revisit` on a visited cell,
    /// else 0; marks the cell visited.
    fn reward_obstacle(&mut self, collision: f32, revisit: f32) {
        for slot in 0..self.n_envs * self.n_agents {
            let cell = Cell::new(self.x[slot], self.y[slot]);
            let seen = self.mark_visited(slot, cell);
            let r = if self.is_fixed(cell) {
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
