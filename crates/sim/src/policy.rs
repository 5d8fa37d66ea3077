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
