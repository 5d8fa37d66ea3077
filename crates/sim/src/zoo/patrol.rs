//! Aggregation by a leader and its followers: agent 0 patrols a rectangle
//! inside the grid, corner after corner, and every other agent holds its own
//! slot of a formation behind and beside the leader, turned with the leader's
//! heading. The leader waits while its formation is incomplete and sets off
//! again once every follower holds its slot, or after [`PATIENCE`] steps of
//! waiting.
//!
//! State: per environment, the corner the leader heads for and how long it has
//! waited.

use super::memory::Memory;
use super::moves::{Plan, ahead, along};
use crate::env::{ACTION_DELTAS, Cell, VecEnv};
use crate::policy::Policy;
use crate::rng::Rng;

/// Steps the leader waits for stragglers before it moves on.
pub const PATIENCE: u32 = 6;

#[derive(Debug, Clone, Copy, Default)]
struct Leg {
    corner: usize,
    waited: u32,
}

/// The leader-and-followers patrol (`patrol`).
#[derive(Debug, Clone, Default)]
pub struct Patrol {
    memory: Memory<Leg, ()>,
    plan: Plan,
}

/// The followers' slots as (forward, left) offsets from the leader, nearest
/// first and those behind it before those beside it, never straight ahead
/// (which would block the leader); and the radius they span.
fn formation(followers: usize) -> (Vec<(i16, i16)>, i16) {
    let mut r = 1i16;
    loop {
        let mut slots: Vec<(i16, i16)> = (-r..=r)
            .flat_map(|a| (-r..=r).map(move |b| (a, b)))
            .filter(|&(a, b)| !(b == 0 && a >= 0))
            .collect();
        if slots.len() >= followers {
            slots.sort_by_key(|&(a, b)| (a * a + b * b, a, b.abs(), b));
            slots.truncate(followers);
            return (slots, r);
        }
        r += 1;
    }
}

/// The patrol's corners, counter-clockwise, `margin` cells in from the edges.
fn corners(env: &VecEnv, margin: i16) -> [Cell; 4] {
    let (w, h) = env.grid();
    let m = margin.min((w - 1) / 2).min((h - 1) / 2).max(0);
    let (x1, y1) = (w - 1 - m, h - 1 - m);
    [
        Cell::new(m, m),
        Cell::new(x1, m),
        Cell::new(x1, y1),
        Cell::new(m, y1),
    ]
}

/// Where the leader heads for `goal`: along x until level with it, then along y
/// (stop when there).
fn heading(from: Cell, goal: Cell) -> u8 {
    if goal.x != from.x {
        along(0, goal.x - from.x)
    } else {
        along(1, goal.y - from.y)
    }
}

/// The cell of slot `(a, b)` (forward, left) of a leader at `at` heading `h`.
fn slot_cell(at: Cell, h: u8, (a, b): (i16, i16)) -> Cell {
    let (fx, fy) = ACTION_DELTAS[usize::from(if h == 0 { 1 } else { h })];
    let (lx, ly) = (-fy, fx);
    Cell::new(at.x + a * fx + b * lx, at.y + a * fy + b * ly)
}

impl Policy for Patrol {
    fn act(&mut self, env: &VecEnv, _rngs: &mut [Rng], actions: &mut [u8]) {
        let n = env.n_agents();
        let fresh = self.memory.sync(env);
        let (slots, radius) = formation(n - 1);
        let corners = corners(env, radius);
        for e in 0..env.n_envs() {
            let (leg, _) = self.memory.of(e);
            let leader = env.cell(e, 0);
            if fresh {
                *leg = Leg::default();
                leg.corner = (0..4)
                    .min_by_key(|&k| super::moves::manhattan(leader, corners[k]))
                    .unwrap_or(0);
            }
            if leader == corners[leg.corner] {
                leg.corner = (leg.corner + 1) % 4;
            }
            let goal = corners[leg.corner];
            let h = heading(leader, goal);
            let assembled = (1..n).all(|i| env.cell(e, i) == slot_cell(leader, h, slots[i - 1]));
            self.plan.begin(env, e);
            let mut a0 = 0;
            if assembled || leg.waited >= PATIENCE {
                a0 = if self.plan.free(env, ahead(leader, h)) {
                    h
                } else {
                    self.plan.toward(env, leader, goal, |_| true)
                };
            }
            leg.waited = if a0 == 0 { leg.waited + 1 } else { 0 };
            actions[e * n] = a0;
            let next = self.plan.commit(env, leader, a0);
            let frame = if a0 == 0 { h } else { a0 };
            for i in 1..n {
                let at = env.cell(e, i);
                let target = slot_cell(next, frame, slots[i - 1]);
                let a = self.plan.toward_or_around(env, at, target);
                actions[e * n + i] = a;
                self.plan.commit(env, at, a);
            }
        }
    }
}
