//! Homing in a convoy: the agent nearest a home when the episode starts leads
//! and heads for its nearest home; every other agent, in id order, follows the
//! one before it in the convoy, stepping toward the cell that one left at the
//! last step. Once its predecessor stands on its home, a follower claims the
//! nearest home that nobody holds or has claimed, goes there and stays (with
//! every home claimed it waits behind its predecessor).
//!
//! State: per agent, whom it follows, where it stood at the last step and the
//! home it claimed.

use super::memory::Memory;
use super::moves::Plan;
use crate::env::{Cell, VecEnv};
use crate::policy::Policy;
use crate::rng::Rng;

#[derive(Debug, Clone, Copy, Default)]
struct Car {
    follows: Option<usize>,
    last: Option<Cell>,
    home: Option<Cell>,
}

/// The follow-the-leader convoy (`convoy`).
#[derive(Debug, Clone, Default)]
pub struct Convoy {
    memory: Memory<(), Car>,
    plan: Plan,
    homes: Vec<Cell>,
}

/// The home nearest `at` among those `open` accepts (the first on ties).
fn nearest(env: &VecEnv, at: Cell, homes: &[Cell], open: impl Fn(Cell) -> bool) -> Option<Cell> {
    homes
        .iter()
        .copied()
        .filter(|&h| open(h))
        .min_by(|a, b| env.distance(at, *a).total_cmp(&env.distance(at, *b)))
}

/// Forms the convoy of environment `e`: the leader (nearest a home) claims its
/// nearest home, the others follow in id order.
fn form(env: &VecEnv, e: usize, homes: &[Cell], cars: &mut [Car]) {
    let gap = |i: usize| {
        nearest(env, env.cell(e, i), homes, |_| true)
            .map_or(f32::INFINITY, |h| env.distance(env.cell(e, i), h))
    };
    let n = cars.len();
    let Some(leader) = (0..n).min_by(|&i, &j| gap(i).total_cmp(&gap(j))) else {
        return;
    };
    let mut before = leader;
    for i in (0..n).filter(|&i| i != leader) {
        cars[i].follows = Some(before);
        before = i;
    }
    cars[leader].home = nearest(env, env.cell(e, leader), homes, |_| true);
}

/// Once its predecessor stands on its home, a follower without one claims the
/// nearest home that nobody holds or has claimed.
fn peel_off(env: &VecEnv, e: usize, i: usize, homes: &[Cell], cars: &mut [Car]) {
    let Some(p) = cars[i].follows else {
        return;
    };
    if cars[i].home.is_some() || cars[p].home != Some(env.cell(e, p)) {
        return;
    }
    let open = |h: Cell| {
        cars.iter().all(|c| c.home != Some(h)) && env.occupant(e, h).is_none_or(|o| o == i)
    };
    cars[i].home = nearest(env, env.cell(e, i), homes, open);
}

impl Policy for Convoy {
    fn act(&mut self, env: &VecEnv, _rngs: &mut [Rng], actions: &mut [u8]) {
        let n = env.n_agents();
        let fresh = self.memory.sync(env);
        self.homes.clear();
        self.homes.extend(env.fixed_cells());
        let homes = &self.homes;
        for e in 0..env.n_envs() {
            let (_, cars) = self.memory.of(e);
            if fresh {
                form(env, e, homes, cars);
            }
            self.plan.begin(env, e);
            for i in 0..n {
                let at = env.cell(e, i);
                peel_off(env, e, i, homes, cars);
                let target = match (cars[i].home, cars[i].follows) {
                    (Some(h), _) => h,
                    (None, Some(p)) => cars[p].last.unwrap_or(env.cell(e, p)),
                    (None, None) => at,
                };
                let a = self.plan.toward_or_around(env, at, target);
                actions[e * n + i] = a;
                self.plan.commit(env, at, a);
            }
            for (i, car) in cars.iter_mut().enumerate() {
                car.last = Some(env.cell(e, i));
            }
        }
    }
}
