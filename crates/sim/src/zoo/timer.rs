//! Aggregation on a timer: the swarm first scouts, each agent on a persistent
//! random walk (a heading kept for 2 to 5 steps, a new one drawn when it runs
//! out or the way is blocked). When the swarm's clock reaches a fifth of the
//! episode, the agent nearest the swarm's centre becomes the anchor and stops,
//! and every other agent is given a cell of a block beside the anchor, on the
//! side towards the grid's centre, and walks there.
//!
//! State: per environment, the clock and the anchor; per agent, its heading,
//! the steps left on it, and its cell in the block.

use super::memory::Memory;
use super::moves::{Plan, ahead, manhattan};
use crate::env::{Cell, VecEnv};
use crate::policy::Policy;
use crate::rng::Rng;

#[derive(Debug, Clone, Copy, Default)]
struct Clock {
    ticks: u32,
    anchor: Option<usize>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Scout {
    heading: u8,
    left: u8,
    target: Option<Cell>,
}

/// The scout-then-gather swarm (`timer`).
#[derive(Debug, Clone, Default)]
pub struct Timer {
    memory: Memory<Clock, Scout>,
    plan: Plan,
}

/// The step of the episode at which the swarm stops scouting.
pub fn gather_at(episode_steps: u32) -> u32 {
    episode_steps / 5
}

/// One scouting move of the agent at `at`: its heading while it has steps left
/// on it and the way is free, else a new heading among the free ones.
fn scout(plan: &Plan, env: &VecEnv, at: Cell, s: &mut Scout, rng: &mut Rng) -> u8 {
    if s.left > 0 && s.heading != 0 && plan.free(env, ahead(at, s.heading)) {
        s.left -= 1;
        return s.heading;
    }
    let mut free = [0u8; 4];
    let mut k = 0;
    for a in 1..=4u8 {
        if plan.free(env, ahead(at, a)) {
            free[k] = a;
            k += 1;
        }
    }
    if k == 0 {
        return 0;
    }
    s.heading = free[rng.below(k as u32) as usize];
    s.left = 1 + rng.below(4) as u8;
    s.heading
}

/// Gives each agent but the anchor a cell of the block beside the anchor
/// (nearest free cell first, agents in id order).
fn assign_block(env: &VecEnv, e: usize, anchor: usize, scouts: &mut [Scout]) {
    let n = env.n_agents();
    let (w, h) = env.grid();
    let a = env.cell(e, anchor);
    let (sx, sy) = (
        if a.x < w / 2 { 1 } else { -1 },
        if a.y < h / 2 { 1 } else { -1 },
    );
    let r = (n as f64).sqrt().ceil() as i16 + 1;
    let mut offsets: Vec<(i16, i16)> = (-r..=r)
        .flat_map(|dx| (-r..=r).map(move |dy| (dx, dy)))
        .filter(|&o| o != (0, 0))
        .collect();
    // The quadrant towards the grid's centre first, then ring by ring.
    offsets.sort_by_key(|&(dx, dy)| {
        (
            dx * sx < 0 || dy * sy < 0,
            dx.abs().max(dy.abs()),
            dx * dx + dy * dy,
            dx.abs(),
        )
    });
    let mut cells: Vec<Option<Cell>> = offsets
        .iter()
        .map(|&(dx, dy)| Cell::new(a.x + dx * sx, a.y + dy * sy))
        .filter(|&c| env.on_grid(c))
        .take(n - 1)
        .map(Some)
        .collect();
    for (i, scout) in scouts.iter_mut().enumerate() {
        if i == anchor {
            scout.target = Some(a);
            continue;
        }
        let at = env.cell(e, i);
        let best = (0..cells.len())
            .filter(|&k| cells[k].is_some())
            .min_by_key(|&k| cells[k].map_or(i32::MAX, |c| manhattan(at, c)));
        scout.target = best.and_then(|k| cells[k].take());
    }
}

/// The agent nearest the swarm's centre (the first on ties).
fn central(env: &VecEnv, e: usize) -> usize {
    let n = env.n_agents();
    let (sx, sy) = (0..n).fold((0f32, 0f32), |(x, y), i| {
        let c = env.cell(e, i);
        (x + f32::from(c.x), y + f32::from(c.y))
    });
    let (cx, cy) = (sx / n as f32, sy / n as f32);
    let d = |i: usize| {
        let c = env.cell(e, i);
        (f32::from(c.x) - cx).powi(2) + (f32::from(c.y) - cy).powi(2)
    };
    (0..n).min_by(|&i, &j| d(i).total_cmp(&d(j))).unwrap_or(0)
}

impl Policy for Timer {
    fn act(&mut self, env: &VecEnv, rngs: &mut [Rng], actions: &mut [u8]) {
        let n = env.n_agents();
        self.memory.sync(env);
        let switch = gather_at(env.episode_steps());
        for (e, rng) in rngs.iter_mut().enumerate().take(env.n_envs()) {
            let (clock, scouts) = self.memory.of(e);
            if clock.ticks >= switch && clock.anchor.is_none() {
                let anchor = central(env, e);
                clock.anchor = Some(anchor);
                assign_block(env, e, anchor, scouts);
            }
            self.plan.begin(env, e);
            for (i, s) in scouts.iter_mut().enumerate() {
                let at = env.cell(e, i);
                let a = match (clock.anchor, s.target) {
                    (None, _) => scout(&self.plan, env, at, s, rng),
                    (Some(_), Some(t)) => self.plan.toward_or_around(env, at, t),
                    (Some(_), None) => 0,
                };
                actions[e * n + i] = a;
                self.plan.commit(env, at, a);
            }
            clock.ticks += 1;
        }
    }
}
