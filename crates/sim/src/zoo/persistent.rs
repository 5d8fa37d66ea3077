//! Homing with persistence: when the episode starts each agent is given a home
//! (the closest agent-home pairs first, an agent or home once), and it walks
//! there in two straight legs: along the axis with the longer way to go until
//! level with its home, then along the other. Blocked for [`GIVE_WAY`] steps in
//! a row, it switches to its other leg where it has one, else steps round.
//! Agents beyond the number of homes head for the nearest one and wait by it.
//!
//! State: per agent, its home, its leg and how long it has been blocked.

use super::memory::Memory;
use super::moves::{Plan, ahead, along};
use crate::env::{Cell, VecEnv};
use crate::policy::Policy;
use crate::rng::Rng;

/// Blocked steps after which an agent switches legs.
pub const GIVE_WAY: u8 = 2;

#[derive(Debug, Clone, Copy, Default)]
struct Walker {
    home: Option<Cell>,
    axis: Option<u8>,
    blocked: u8,
}

/// The two-leg homing swarm (`persistent`).
#[derive(Debug, Clone, Default)]
pub struct Persistent {
    memory: Memory<(), Walker>,
    plan: Plan,
}

/// Gives homes to the agents of environment `e`: the closest pair first (agents
/// then homes by id on ties).
fn assign(env: &VecEnv, e: usize, walkers: &mut [Walker]) {
    let homes: Vec<Cell> = env.fixed_cells().collect();
    let mut pairs: Vec<(f32, usize, usize)> = (0..walkers.len())
        .flat_map(|i| (0..homes.len()).map(move |k| (i, k)))
        .map(|(i, k)| (env.distance(env.cell(e, i), homes[k]), i, k))
        .collect();
    pairs.sort_by(|p, q| p.0.total_cmp(&q.0).then((p.1, p.2).cmp(&(q.1, q.2))));
    let mut taken = vec![false; homes.len()];
    for (_, i, k) in pairs {
        if walkers[i].home.is_none() && !taken[k] {
            walkers[i].home = Some(homes[k]);
            taken[k] = true;
        }
    }
}

/// The offset still to go along `axis` (0 x, 1 y).
fn offset(at: Cell, to: Cell, axis: u8) -> i16 {
    if axis == 0 { to.x - at.x } else { to.y - at.y }
}

impl Persistent {
    /// The move of the walker at `at` toward `to`, keeping or switching its leg.
    fn leg(plan: &mut Plan, env: &VecEnv, at: Cell, to: Cell, w: &mut Walker) -> u8 {
        let longer = if offset(at, to, 1).abs() > offset(at, to, 0).abs() {
            1
        } else {
            0
        };
        let axis = match w.axis {
            Some(a) if offset(at, to, a) != 0 => a,
            Some(a) => 1 - a,
            None => longer,
        };
        w.axis = Some(axis);
        let a = along(axis, offset(at, to, axis));
        if a == 0 || plan.free(env, ahead(at, a)) {
            w.blocked = 0;
            return a;
        }
        w.blocked += 1;
        let other = along(1 - axis, offset(at, to, 1 - axis));
        if w.blocked < GIVE_WAY {
            return 0;
        }
        if other != 0 && plan.free(env, ahead(at, other)) {
            w.axis = Some(1 - axis);
            w.blocked = 0;
            return other;
        }
        // No other leg: a way round, keeping the leg.
        match plan.route(env, at, to) {
            Some(a) => {
                w.blocked = 0;
                a
            }
            None => 0,
        }
    }
}

impl Policy for Persistent {
    fn act(&mut self, env: &VecEnv, _rngs: &mut [Rng], actions: &mut [u8]) {
        let n = env.n_agents();
        let fresh = self.memory.sync(env);
        for e in 0..env.n_envs() {
            let (_, walkers) = self.memory.of(e);
            if fresh {
                assign(env, e, walkers);
            }
            self.plan.begin(env, e);
            for (i, w) in walkers.iter_mut().enumerate() {
                let at = env.cell(e, i);
                let to = w.home.or_else(|| {
                    env.fixed_cells()
                        .min_by(|a, b| env.distance(at, *a).total_cmp(&env.distance(at, *b)))
                });
                let a = match to {
                    Some(to) if to != at => Self::leg(&mut self.plan, env, at, to, w),
                    _ => 0,
                };
                actions[e * n + i] = a;
                self.plan.commit(env, at, a);
            }
        }
    }
}
