//! Obstacle avoidance by a persistent wanderer: each agent keeps a heading for
//! 2 to 5 steps, then draws a new one; it never turns back while it has
//! another way, and avoids the last [`RECALL`] cells it stood on. It never
//! steps onto an inactive UAV or into a robot; with every way shut it waits.
//!
//! State: per agent, its heading, the steps left on it, and a ring of the cells
//! it stood on last (its own short memory, not the grid world's visited sets).

use super::memory::Memory;
use super::moves::{Plan, ahead, reverse};
use crate::env::{Cell, VecEnv};
use crate::policy::Policy;
use crate::rng::Rng;

/// How many of its last cells an agent remembers.
pub const RECALL: usize = 16;

#[derive(Debug, Clone, Copy, Default)]
struct Walk {
    heading: u8,
    left: u8,
    recent: [Option<Cell>; RECALL],
    next: usize,
}

impl Walk {
    fn remember(&mut self, c: Cell) {
        self.recent[self.next] = Some(c);
        self.next = (self.next + 1) % RECALL;
    }

    fn recalls(&self, c: Cell) -> bool {
        self.recent.contains(&Some(c))
    }
}

/// The persistent wanderer (`wanderer`).
#[derive(Debug, Clone, Default)]
pub struct Wanderer {
    memory: Memory<(), Walk>,
    plan: Plan,
}

impl Wanderer {
    /// The move of the agent at `at`: on along its heading while it may, else a
    /// new heading drawn from the best tier of safe moves (not back, not
    /// remembered; then not remembered; then not back; then any).
    fn wander(plan: &Plan, env: &VecEnv, at: Cell, w: &mut Walk, rng: &mut Rng) -> u8 {
        let safe = |a: u8| {
            let c = ahead(at, a);
            plan.free(env, c) && !env.is_fixed(c)
        };
        if w.heading != 0 && w.left > 0 && safe(w.heading) && !w.recalls(ahead(at, w.heading)) {
            w.left -= 1;
            return w.heading;
        }
        // The best tier a move is in: 0 not back and not remembered, 1 not
        // remembered, 2 not back, 3 any.
        let back = reverse(w.heading);
        let tier = |a: u8| match (a == back, w.recalls(ahead(at, a))) {
            (false, false) => 0,
            (true, false) => 1,
            (false, true) => 2,
            (true, true) => 3,
        };
        let best = (1..=4u8).filter(|&a| safe(a)).map(tier).min();
        if let Some(best) = best {
            let mut options = [0u8; 4];
            let mut k = 0;
            for a in (1..=4u8).filter(|&a| safe(a) && tier(a) == best) {
                options[k] = a;
                k += 1;
            }
            let a = options[rng.below(k as u32) as usize];
            w.heading = a;
            w.left = 1 + rng.below(4) as u8;
            return a;
        }
        0
    }
}

impl Policy for Wanderer {
    fn act(&mut self, env: &VecEnv, rngs: &mut [Rng], actions: &mut [u8]) {
        let n = env.n_agents();
        let fresh = self.memory.sync(env);
        for (e, rng) in rngs.iter_mut().enumerate().take(env.n_envs()) {
            let (_, walks) = self.memory.of(e);
            self.plan.begin(env, e);
            for (i, w) in walks.iter_mut().enumerate() {
                let at = env.cell(e, i);
                if fresh {
                    w.remember(at);
                }
                let a = Self::wander(&self.plan, env, at, w, rng);
                actions[e * n + i] = a;
                let to = self.plan.commit(env, at, a);
                w.remember(to);
            }
        }
    }
}
