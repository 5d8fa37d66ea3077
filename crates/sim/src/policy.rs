//! Policies that drive a [`VecEnv`]: the random swarm, epsilon noise around any
//! policy, and (in [`crate::scripted`]) the hand-written reference swarms.

use crate::env::{N_ACTIONS, VecEnv};
use crate::rng::Rng;

/// Chooses one action per agent per environment.
pub trait Policy {
    /// Fills `actions[env * n_agents + agent]` for the current state of `env`;
    /// environment `e` draws any randomness from `rngs[e]`, so an episode's actions
    /// do not depend on which other episodes run beside it.
    fn act(&mut self, env: &VecEnv, rngs: &mut [Rng], actions: &mut [u8]);
}

/// Every action uniformly at random (the paper's epsilon = 1 swarm).
#[derive(Debug, Clone, Copy, Default)]
pub struct RandomPolicy;

impl Policy for RandomPolicy {
    fn act(&mut self, env: &VecEnv, rngs: &mut [Rng], actions: &mut [u8]) {
        let a = env.n_agents();
        for (e, chunk) in actions.chunks_exact_mut(a).enumerate() {
            let rng = &mut rngs[e];
            for slot in chunk {
                *slot = rng.below(N_ACTIONS as u32) as u8;
            }
        }
    }
}

/// Every agent stays where it is: a swarm that never moves, one of the two
/// baselines that no one would call a twin.
#[derive(Debug, Clone, Copy, Default)]
pub struct StillPolicy;

impl Policy for StillPolicy {
    fn act(&mut self, _env: &VecEnv, _rngs: &mut [Rng], actions: &mut [u8]) {
        actions.fill(0);
    }
}

/// Every action uniformly at random among those that do not lead onto a
/// fixed entity's cell (staying is always one): a random swarm that never
/// steps on what it should avoid, the other baseline that no one would call
/// a twin.
#[derive(Debug, Clone, Copy, Default)]
pub struct AvoidingRandomPolicy;

impl Policy for AvoidingRandomPolicy {
    fn act(&mut self, env: &VecEnv, rngs: &mut [Rng], actions: &mut [u8]) {
        let a = env.n_agents();
        for (e, chunk) in actions.chunks_exact_mut(a).enumerate() {
            let rng = &mut rngs[e];
            for (agent, slot) in chunk.iter_mut().enumerate() {
                let at = env.cell(e, agent);
                let mut allowed = [0u8; N_ACTIONS];
                let mut n = 0;
                for (k, &(dx, dy)) in crate::env::ACTION_DELTAS.iter().enumerate() {
                    let to = crate::env::Cell::new(at.x + dx, at.y + dy);
                    if k == 0 || !env.is_fixed(to) {
                        allowed[n] = k as u8;
                        n += 1;
                    }
                }
                *slot = allowed[rng.below(n as u32) as usize];
            }
        }
    }
}

/// Replaces each action of `inner` by a uniformly random one with probability
/// `epsilon` (noisy experts).
#[derive(Debug, Clone)]
pub struct EpsilonPolicy<P> {
    /// The policy made noisy.
    pub inner: P,
    /// Probability of a random action, in `[0, 1]`.
    pub epsilon: f32,
}

impl<P: Policy> Policy for EpsilonPolicy<P> {
    fn act(&mut self, env: &VecEnv, rngs: &mut [Rng], actions: &mut [u8]) {
        self.inner.act(env, rngs, actions);
        if self.epsilon <= 0.0 {
            return;
        }
        let a = env.n_agents();
        for (e, chunk) in actions.chunks_exact_mut(a).enumerate() {
            let rng = &mut rngs[e];
            for slot in chunk {
                if rng.unit_f32() < self.epsilon {
                    *slot = rng.below(N_ACTIONS as u32) as u8;
                }
            }
        }
    }
}

impl<P: Policy + ?Sized> Policy for Box<P> {
    fn act(&mut self, env: &VecEnv, rngs: &mut [Rng], actions: &mut [u8]) {
        (**self).act(env, rngs, actions);
    }
}
