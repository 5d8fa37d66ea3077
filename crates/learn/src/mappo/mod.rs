//! PS-MAPPO: multi-agent PPO with one actor shared by all agents and a centralised
//! critic, after Yu et al. 2022, "The Surprising Effectiveness of PPO in
//! Cooperative Multi-Agent Games" (NeurIPS Datasets and Benchmarks), with the
//! defaults of their code: Adam (lr 5e-4, eps 1e-5), 15 PPO epochs, 1 mini-batch,
//! clip 0.2, gamma 0.99, GAE lambda 0.95, entropy 0.01, Huber value loss (delta 10,
//! coefficient 1) with value clipping, gradient norm 10, value normalisation,
//! 64 hidden ReLU units, orthogonal initialisation.
//!
//! * Actor: `o_i -> logits over the 5 actions`, shared by every agent.
//! * Critic: the agent-specific global state `[s, o_i]` (every position and the
//!   elapsed fraction, then the agent's own observation) `-> V_i`, since each agent
//!   earns its own reward.
//! * Rollouts: `n_envs` episodes at once in one [`VecEnv`], one batched forward per
//!   step; episode `k` of the run draws from the seed's `k`-th streams, so a run
//!   resumed from a checkpoint continues exactly.
//! * Updates: the actor and the critic have separate optimizers and losses that do
//!   not interact within an update, so they train on two threads at once.
//!
//! The generator of MA-GAIL is this trainer fed with discriminator rewards:
//! [`Mappo::collect`] then [`Mappo::update`] with any per-agent rewards.
//!
//! The settings are in `config`, the rollout buffer and its collection in
//! `rollout`, the PPO update in `update`, its losses in `losses`, and
//! checkpoints in `checkpoint`.

use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::tensor::Device;
use swarm_sim::{N_ACTIONS, Rng, Scenario, VecEnv};

use crate::LearnError;
use crate::advantage::ValueNorm;
use crate::backend::training_device;
use crate::nets::Mlp;

mod checkpoint;
mod config;
mod losses;
mod rollout;
#[cfg(test)]
mod tests;
mod update;

pub(crate) use checkpoint::optim_bytes;
pub use checkpoint::{Checkpoint, TrainerState, load_record, record_bytes};
pub use config::MappoConfig;
pub use losses::{clip_global_norm, clipped_surrogate_loss, huber, value_loss};
pub use rollout::{Rollout, SHARED_STATE_MIN_AGENTS, greedy, sample};
pub use update::UpdateStats;

/// The PS-MAPPO trainer for one scenario.
pub struct Mappo {
    config: MappoConfig,
    n_agents: usize,
    obs_dim: usize,
    state_dim: usize,
    feature_dim: usize,
    actor: Mlp,
    critic: Mlp,
    actor_optim: ModuleOptimizer,
    critic_optim: ModuleOptimizer,
    value_norm: ValueNorm,
    env: VecEnv,
    seed: u64,
    episodes: u64,
    updates: u64,
    rollout: Rollout,
    device: Device,
}

/// Adam with the settings' epsilon (fresh moments).
fn adam(config: &MappoConfig) -> ModuleOptimizer {
    AdamConfig::new()
        .with_epsilon(config.adam_eps as f32)
        .init()
}

impl Mappo {
    /// A fresh trainer: networks initialised from `seed`.
    pub fn new(scenario: &Scenario, config: MappoConfig, seed: u64) -> Result<Self, LearnError> {
        config.validate()?;
        let device = training_device();
        let (od, sd) = (scenario.obs_dim(), scenario.state_dim());
        let h = config.hidden;
        let mut rng = Rng::stream(seed, u64::MAX);
        let actor = Mlp::new(
            &[od, h, h, N_ACTIONS],
            config.actor_output_gain,
            &mut rng,
            &device,
        );
        let critic = Mlp::new(&[sd + od, h, h, 1], 1.0, &mut rng, &device);
        Ok(Self {
            n_agents: scenario.n_agents(),
            obs_dim: od,
            state_dim: sd,
            feature_dim: scenario.feature_dim(),
            actor,
            critic,
            actor_optim: adam(&config),
            critic_optim: adam(&config),
            value_norm: ValueNorm::new(0.99999),
            env: VecEnv::new(scenario, config.n_envs),
            seed,
            episodes: 0,
            updates: 0,
            rollout: Rollout::default(),
            device,
            config,
        })
    }

    /// The settings.
    pub fn config(&self) -> &MappoConfig {
        &self.config
    }
    /// Learner episodes finished.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }
    /// Updates done.
    pub fn updates(&self) -> u64 {
        self.updates
    }
    /// The last rollout.
    pub fn rollout(&self) -> &Rollout {
        &self.rollout
    }
    /// Cohesion-feature length.
    pub fn feature_dim(&self) -> usize {
        self.feature_dim
    }

    /// Replaces the actor by what `f` makes of it (on the training device), e.g.
    /// a behaviour-cloning warm start. Call before the first update: the
    /// optimizer's moments are reset.
    pub fn reshape_actor(
        &mut self,
        f: impl FnOnce(Mlp) -> Result<Mlp, LearnError>,
    ) -> Result<(), LearnError> {
        self.actor = f(self.actor.clone())?;
        self.actor_optim = adam(&self.config);
        Ok(())
    }

    /// The shared actor for inference (no gradients).
    pub fn policy(&self) -> Mlp {
        self.actor.valid()
    }

    /// The actor's burn record, for a model file.
    pub fn actor_record(&self) -> Result<Vec<u8>, LearnError> {
        record_bytes(&self.actor)
    }
}
