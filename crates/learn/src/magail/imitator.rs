//! What the adversarial imitators (MA-GAIL, PS-AIRL) share: the [`Imitator`]
//! trait the binaries drive, the [`IterationStats`] of each iteration, and the
//! generator with its snapshot selector, made and driven alike by both.

use serde::Serialize;
use swarm_sim::{Scenario, Track};

use super::{MagailCheckpoint, MagailConfig, warm_start};
use crate::LearnError;
use crate::distance::{Snapshot, SnapshotSelector};
use crate::mappo::{Mappo, UpdateStats};

/// What one iteration (a rollout and an update) did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IterationStats {
    /// Learner episodes so far.
    pub episodes: u64,
    /// Mean true return of the rollout (when the scenario's reward is known).
    pub true_return: f64,
    /// Mean discriminator reward per agent per step.
    pub disc_reward: f64,
    /// Whether the discriminators trained this iteration.
    pub disc_trained: bool,
    /// Discriminator accuracy on the last training batch (expert and learner).
    pub disc_accuracy: f64,
    /// The generator's update.
    pub update: UpdateStats,
    /// When a snapshot was scored: its swarm's distance to the demonstrations,
    /// greedy and sampled.
    pub selection: Option<(f64, f64)>,
}

/// An adversarial imitation trainer (MA-GAIL, PS-AIRL) as the binaries drive it.
pub trait Imitator {
    /// One rollout and update.
    fn iterate(&mut self) -> Result<IterationStats, LearnError>;
    /// Whether the budget is spent.
    fn done(&self) -> bool;
    /// The generator.
    fn generator(&self) -> &Mappo;
    /// The snapshot whose swarm flew closest to the demonstrations.
    fn best(&self) -> Option<&Snapshot>;
    /// A checkpoint to resume from, where the trainer supports it (MA-GAIL).
    fn checkpoint(&self) -> Result<Option<MagailCheckpoint>, LearnError> {
        Ok(None)
    }
}

/// The mean of `values`, in `f64` (0 for none; `swarm_sim::stats::mean`).
pub(crate) fn mean(values: &[f32]) -> f64 {
    swarm_sim::stats::mean(&values.iter().map(|&v| f64::from(v)).collect::<Vec<_>>())
}

/// The generator (PS-MAPPO on `config.mappo`, behaviour-cloned first when
/// `warm_start_epochs` asks for it) and the snapshot selector on `config`'s
/// schedule, of an imitator of `demos` run from `seed`.
pub(crate) fn generator_and_selector(
    scenario: &Scenario,
    demos: &[Track],
    config: &MagailConfig,
    seed: u64,
) -> Result<(Mappo, SnapshotSelector), LearnError> {
    let selector =
        SnapshotSelector::new(scenario, demos, config.select_episodes, seed)?.scheduled(config);
    let mut generator = Mappo::new(scenario, config.mappo.clone(), seed)?;
    if config.warm_start_epochs > 0 {
        warm_start(
            &mut generator,
            scenario,
            demos,
            config.warm_start_epochs,
            seed,
        )?;
    }
    Ok((generator, selector))
}

/// The end of an iteration, after the rollout and any discriminator training
/// (`disc_accuracy`: `None` when none was due): the generator's update on the
/// discriminator `rewards`, then the policy offered to `selector` when a snapshot
/// is due or the budget of `episodes` is spent.
pub(crate) fn update_and_select(
    generator: &mut Mappo,
    selector: &mut SnapshotSelector,
    rewards: &[f32],
    episodes: u64,
    true_return: f64,
    disc_accuracy: Option<f64>,
) -> Result<IterationStats, LearnError> {
    let after = generator.episodes();
    let disc_reward = mean(rewards);
    let update = generator.update(rewards)?;
    let policy = generator.policy();
    let selection = selector.tick(std::slice::from_ref(&policy), after, after >= episodes)?;
    Ok(IterationStats {
        episodes: after,
        true_return,
        disc_reward,
        disc_trained: disc_accuracy.is_some(),
        disc_accuracy: disc_accuracy.unwrap_or(f64::NAN),
        update,
        selection,
    })
}
