//! Obstacle avoidance by boustrophedon: each agent sweeps the grid in lanes,
//! agents of even id along rows and odd ones along columns, setting off toward
//! the farther wall in both directions. At a lane's end it shifts one lane
//! across and turns back; an inactive UAV or a robot in the way shifts it a
//! lane early, without turning. At the last lane it turns the shifting
//! direction round. Never onto an inactive UAV: boxed in, it takes any other
//! safe neighbour, one it has not visited first.
//!
//! State: per agent, its lane axis, the direction along the lane and the
//! direction in which it shifts.

use super::memory::Memory;
use super::moves::{Plan, ahead, along};
use crate::env::{Cell, VecEnv};
use crate::policy::Policy;
use crate::rng::Rng;

#[derive(Debug, Clone, Copy, Default)]
struct Lane {
    axis: u8,
    along: i16,
    across: i16,
}

/// The boustrophedon sweeper (`sweeper`).
#[derive(Debug, Clone, Default)]
pub struct Sweeper {
    memory: Memory<(), Lane>,
    plan: Plan,
}

/// +1 when the far wall along `axis` is at the high end, else -1.
fn farther(at: Cell, axis: u8, (w, h): (i16, i16)) -> i16 {
    let (p, size) = if axis == 0 { (at.x, w) } else { (at.y, h) };
    if size - 1 - p >= p { 1 } else { -1 }
}

impl Sweeper {
    /// The move of `agent` of `e` at `at` on its lane.
    fn sweep(plan: &Plan, env: &VecEnv, e: usize, agent: usize, at: Cell, lane: &mut Lane) -> u8 {
        let safe = |c: Cell| plan.free(env, c) && !env.is_fixed(c);
        let forward = along(lane.axis, lane.along);
        if safe(ahead(at, forward)) {
            return forward;
        }
        let lane_end = !env.on_grid(ahead(at, forward));
        let mut shift = along(1 - lane.axis, lane.across);
        if !env.on_grid(ahead(at, shift)) {
            lane.across = -lane.across;
            shift = along(1 - lane.axis, lane.across);
        }
        if safe(ahead(at, shift)) {
            if lane_end {
                lane.along = -lane.along;
            }
            return shift;
        }
        let options = (1..=4u8).filter(|&a| safe(ahead(at, a)));
        let mut fallback = 0;
        for a in options {
            if !env.visited(e, agent, ahead(at, a)) {
                return a;
            }
            if fallback == 0 {
                fallback = a;
            }
        }
        fallback
    }
}

impl Policy for Sweeper {
    fn act(&mut self, env: &VecEnv, _rngs: &mut [Rng], actions: &mut [u8]) {
        let n = env.n_agents();
        let fresh = self.memory.sync(env);
        for e in 0..env.n_envs() {
            let (_, lanes) = self.memory.of(e);
            self.plan.begin(env, e);
            for (i, lane) in lanes.iter_mut().enumerate() {
                let at = env.cell(e, i);
                if fresh {
                    let axis = (i % 2) as u8;
                    *lane = Lane {
                        axis,
                        along: farther(at, axis, env.grid()),
                        across: farther(at, 1 - axis, env.grid()),
                    };
                }
                let a = Self::sweep(&self.plan, env, e, i, at, lane);
                actions[e * n + i] = a;
                self.plan.commit(env, at, a);
            }
        }
    }
}
