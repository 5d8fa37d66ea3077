//! MA-GAIL with demonstration sharing, after Agunloye, Ramchurn and Soorati,
//! "Learning to Imitate Spatial Organization in Multi-robot Systems" (Algorithm 1),
//! on Song et al. 2018's multi-agent GAIL.
//!
//! * `n` discriminators `D_1..D_n`, each an MLP of two 128-unit ReLU layers on the
//!   cohesion features `f_i` (the paper's eq. 2), state only, Adam at lr 1e-5 in
//!   the paper ([`MagailConfig::paper`]).
//! * Demonstration sharing: `D_k` learns to tell agent `k`'s learner features from
//!   the features of *all* expert agents, so a learner is rewarded for behaving
//!   like any expert.
//! * Reward: the paper writes `log D + log(1 - D)`; we read it as the standard
//!   GAIL reward `log D - log(1 - D)` with `D = P(expert)`, which is the
//!   discriminator's logit.
//! * Schedule: discriminators first train after 50 learner episodes, then every
//!   50th episode up to episode 1,000, then every 500th.
//! * Generator: PS-MAPPO ([`crate::mappo`]) fed with the discriminator rewards.
//!
//! The settings are in `config`, the discriminator inputs in `inputs`, the
//! networks, their training and rewards in `discriminators`, the learner rows
//! they remember in `memory`, checkpoints in `checkpoint`, the behaviour-cloning
//! start in `warm_start`, and what PS-AIRL shares with this trainer in
//! `imitator`.

use std::sync::Arc;

use swarm_sim::{Rng, Scenario, Track};

use crate::LearnError;
use crate::backend::training_device;
use crate::distance::{Snapshot, SnapshotSelector};
use crate::mappo::Mappo;

mod checkpoint;
mod config;
mod discriminators;
mod imitator;
mod inputs;
mod memory;
#[cfg(test)]
mod tests;
mod warm_start;

pub use checkpoint::{MagailCheckpoint, MagailState};
pub use config::{DiscInputs, MagailConfig};
use discriminators::Discriminators;
pub(crate) use discriminators::classified;
pub use discriminators::{
    DISC_WORKERS, discriminator_loss, gail_reward, grouped_discriminator_loss,
};
pub use imitator::{Imitator, IterationStats};
pub(crate) use imitator::{generator_and_selector, mean, update_and_select};
pub use inputs::{demo_inputs, expert_features, rollout_inputs};
pub use warm_start::warm_start;

/// The MA-GAIL trainer.
pub struct Magail {
    config: MagailConfig,
    generator: Mappo,
    discriminators: Discriminators,
    /// Expert rows per discriminator; with sharing, every entry is the same
    /// allocation, the union of every agent's rows (n copies of them would cost
    /// n^2 memory).
    expert: Vec<Arc<[f32]>>,
    /// Learner rows per agent, the newest kept across trainings
    /// ([`MagailConfig::learner_buffer`]).
    learner: Vec<Vec<f32>>,
    n_agents: usize,
    /// Length of a discriminator input (features, or a pair of them).
    input_dim: usize,
    /// The memory cues' values at the end of each observation.
    memory_dim: usize,
    disc_updates: u64,
    rng: Rng,
    seed: u64,
    selector: SnapshotSelector,
}

impl Magail {
    /// A trainer for `scenario` imitating `demos` (cells `[demo][step][agent]`).
    pub fn new(
        scenario: &Scenario,
        demos: &[Track],
        config: MagailConfig,
        seed: u64,
    ) -> Result<Self, LearnError> {
        if demos.is_empty() {
            return Err(LearnError::Shape(
                "MA-GAIL needs at least one demonstration".into(),
            ));
        }
        let n = scenario.n_agents();
        let fd = config.inputs.dim(scenario) * if config.transitions { 2 } else { 1 };
        let per_agent = demo_inputs(scenario, demos, config.transitions, config.inputs)?;
        let expert: Vec<Arc<[f32]>> = if config.share_demonstrations || config.shared_discriminator
        {
            let all: Arc<[f32]> = per_agent.concat().into();
            vec![all; n]
        } else {
            per_agent.into_iter().map(Into::into).collect()
        };
        let device = training_device();
        let mut rng = Rng::stream(seed, u64::MAX - 1);
        let count = if config.shared_discriminator { 1 } else { n };
        let h = config.disc_hidden;
        let discriminators = Discriminators::new(count, &[fd, h, h, 1], &mut rng, &device);
        let (generator, selector) = generator_and_selector(scenario, demos, &config, seed)?;
        Ok(Self {
            seed,
            selector,
            generator,
            discriminators,
            expert,
            learner: vec![Vec::new(); n],
            n_agents: n,
            input_dim: fd,
            memory_dim: scenario.memory_dim(),
            disc_updates: 0,
            rng,
            config,
        })
    }

    /// The generator (its policy is the reconstructed behaviour).
    pub fn generator(&self) -> &Mappo {
        &self.generator
    }

    /// Learner episodes so far.
    pub fn episodes(&self) -> u64 {
        self.generator.episodes()
    }

    /// The snapshot closest to the demonstrations so far (the final policy is
    /// always offered when the budget is spent).
    pub fn best(&self) -> Option<&Snapshot> {
        self.selector.best()
    }

    /// Whether the budget of learner episodes is spent.
    pub fn done(&self) -> bool {
        self.episodes() >= self.config.episodes
    }

    /// One iteration of Algorithm 1: roll out, train the discriminators when the
    /// schedule says so, reward the learners with the logits, update the policy.
    pub fn iterate(&mut self) -> Result<IterationStats, LearnError> {
        let before = self.generator.episodes();
        let (transitions, kind) = (self.config.transitions, self.config.inputs);
        let rollout = self.generator.collect()?;
        let true_return = mean(&rollout.episode_returns);
        let (steps, lanes) = (rollout.steps, rollout.lanes);
        let inputs = rollout_inputs(rollout, transitions, kind, self.memory_dim);
        self.remember(steps, lanes, &inputs);
        let after = self.generator.episodes();
        let due = self.config.disc_update_due(before, after);
        let (disc_accuracy, rewards) = self.train_and_reward(due, steps, lanes, &inputs)?;
        update_and_select(
            &mut self.generator,
            &mut self.selector,
            &rewards,
            self.config.episodes,
            true_return,
            disc_accuracy,
        )
    }
}

impl Imitator for Magail {
    fn iterate(&mut self) -> Result<IterationStats, LearnError> {
        Magail::iterate(self)
    }
    fn done(&self) -> bool {
        Magail::done(self)
    }
    fn generator(&self) -> &Mappo {
        &self.generator
    }
    fn best(&self) -> Option<&Snapshot> {
        self.selector.best()
    }
    fn checkpoint(&self) -> Result<Option<MagailCheckpoint>, LearnError> {
        Magail::checkpoint(self).map(Some)
    }
}
