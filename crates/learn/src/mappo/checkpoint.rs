//! PS-MAPPO checkpoints: the networks' burn records, the optimizers' states and
//! the counters, value normaliser and settings, so that a resumed run continues
//! exactly; and the byte helpers that every trainer's checkpoints and models use.

use burn::module::Module;
use burn::optim::ModuleOptimizer;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};
use swarm_sim::Scenario;

use super::{Mappo, MappoConfig, adam};
use crate::LearnError;
use crate::advantage::ValueNorm;

/// Everything needed to continue a run exactly where it stopped.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// The actor's burn record.
    pub actor: Vec<u8>,
    /// The critic's burn record.
    pub critic: Vec<u8>,
    /// The actor optimizer's state.
    pub actor_optim: Vec<u8>,
    /// The critic optimizer's state.
    pub critic_optim: Vec<u8>,
    /// Counters, normaliser and settings.
    pub state: TrainerState,
}

/// The small part of a checkpoint, kept as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainerState {
    /// The run's seed.
    pub seed: u64,
    /// Learner episodes finished.
    pub episodes: u64,
    /// Updates done.
    pub updates: u64,
    /// The value normaliser.
    pub value_norm: ValueNorm,
    /// The settings.
    pub config: MappoConfig,
}

impl Mappo {
    /// Continues a run from a checkpoint.
    pub fn resume(scenario: &Scenario, checkpoint: &Checkpoint) -> Result<Self, LearnError> {
        let state = &checkpoint.state;
        let mut me = Self::new(scenario, state.config.clone(), state.seed)?;
        me.actor = load_record(me.actor, &checkpoint.actor, "actor")?;
        me.critic = load_record(me.critic, &checkpoint.critic, "critic")?;
        me.actor_optim = adam(&me.config)
            .from_bytes(Bytes::from_bytes_vec(checkpoint.actor_optim.clone()))
            .map_err(|e| LearnError::Checkpoint(format!("actor optimizer state: {e:?}")))?;
        me.critic_optim = adam(&me.config)
            .from_bytes(Bytes::from_bytes_vec(checkpoint.critic_optim.clone()))
            .map_err(|e| LearnError::Checkpoint(format!("critic optimizer state: {e:?}")))?;
        me.value_norm = state.value_norm.clone();
        me.episodes = state.episodes;
        me.updates = state.updates;
        Ok(me)
    }

    /// A checkpoint of the run as it stands (between updates).
    pub fn checkpoint(&self) -> Result<Checkpoint, LearnError> {
        Ok(Checkpoint {
            actor: record_bytes(&self.actor)?,
            critic: record_bytes(&self.critic)?,
            actor_optim: optim_bytes(&self.actor_optim)?,
            critic_optim: optim_bytes(&self.critic_optim)?,
            state: TrainerState {
                seed: self.seed,
                episodes: self.episodes,
                updates: self.updates,
                value_norm: self.value_norm.clone(),
                config: self.config.clone(),
            },
        })
    }
}

/// A module's burn record as bytes.
pub fn record_bytes<M: Module>(module: &M) -> Result<Vec<u8>, LearnError> {
    module
        .clone()
        .into_record()
        .into_bytes()
        .map(|b| b.to_vec())
        .map_err(|e| LearnError::Backend(format!("serialising a network: {e:?}")))
}

/// Loads `bytes` (a burn record) into `template`.
pub fn load_record<M: Module>(template: M, bytes: &[u8], what: &str) -> Result<M, LearnError> {
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes.to_vec()))
        .map_err(|e| LearnError::Checkpoint(format!("{what}: not a burn record: {e:?}")))?;
    template.try_load_record(record).map_err(|e| {
        LearnError::Checkpoint(format!("{what}: record does not fit the network: {e:?}"))
    })
}

/// An optimizer's state as bytes.
pub(crate) fn optim_bytes(optim: &ModuleOptimizer) -> Result<Vec<u8>, LearnError> {
    optim
        .clone()
        .into_bytes()
        .map(|b| b.to_vec())
        .map_err(|e| LearnError::Backend(format!("serialising an optimizer: {e:?}")))
}
