//! What a zoo controller remembers between steps: one value per environment and
//! one per agent of each, back to their defaults whenever an episode starts.

use crate::env::VecEnv;

/// Per-episode state: `E` per environment, `A` per agent.
#[derive(Debug, Clone, Default)]
pub(crate) struct Memory<E, A> {
    envs: Vec<E>,
    agents: Vec<A>,
    n_agents: usize,
}

impl<E: Clone + Default, A: Clone + Default> Memory<E, A> {
    /// Forgets everything when `env` stands at the first step of its episodes
    /// (every environment of a [`VecEnv`] is reset together, and only a reset
    /// sets the step counter to 0) or has another shape than last time (a new
    /// batch, or a first call mid-episode); true when it did, and the caller
    /// then fills in each episode's starting state.
    pub(crate) fn sync(&mut self, env: &VecEnv) -> bool {
        let fresh =
            env.t() == 0 || self.envs.len() != env.n_envs() || self.n_agents != env.n_agents();
        if fresh {
            self.n_agents = env.n_agents();
            self.envs.clear();
            self.envs.resize(env.n_envs(), E::default());
            self.agents.clear();
            self.agents
                .resize(env.n_envs() * env.n_agents(), A::default());
        }
        fresh
    }

    /// Environment `e`'s state and its agents' states.
    pub(crate) fn of(&mut self, e: usize) -> (&mut E, &mut [A]) {
        let n = self.n_agents;
        (&mut self.envs[e], &mut self.agents[e * n..(e + 1) * n])
    }
}
