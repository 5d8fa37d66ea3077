//! MA-GAIL checkpoints: the generator's, each block of discriminators' record
//! and optimizer state, the learner rows they remember, the sampler's state and
//! the closest snapshot, so that a resumed run continues exactly.

use burn::optim::AdamConfig;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};
use swarm_sim::{Rng, Scenario, Track};

use super::discriminators::{Block, Discriminators};
use super::{Magail, MagailConfig};
use crate::LearnError;
use crate::backend::training_device;
use crate::distance::Snapshot;
use crate::mappo::{Checkpoint, Mappo, load_record, optim_bytes, record_bytes};

/// Everything needed to continue an MA-GAIL run exactly where it stopped.
#[derive(Debug, Clone)]
pub struct MagailCheckpoint {
    /// The generator's checkpoint.
    pub generator: Checkpoint,
    /// The discriminators' burn records, one per block of heads (one grouped
    /// network each, blocks of `heads / DISC_WORKERS` heads).
    pub discriminators: Vec<Vec<u8>>,
    /// Each block's optimizer state.
    pub disc_optims: Vec<Vec<u8>>,
    /// The learner rows each discriminator remembers.
    pub learner: Vec<Vec<f32>>,
    /// The closest snapshot so far, its record (the rest is in `state`).
    pub best_record: Option<Vec<u8>>,
    /// Counters, random state and settings.
    pub state: MagailState,
}

/// The small part of an MA-GAIL checkpoint, kept as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MagailState {
    /// The run's seed.
    pub seed: u64,
    /// The settings.
    pub config: MagailConfig,
    /// Discriminator trainings so far.
    pub disc_updates: u64,
    /// The discriminators' mini-batch sampler.
    pub rng: [u64; 4],
    /// Learner episodes at which the next snapshot is scored.
    pub next_selection: u64,
    /// The closest snapshot so far: sampled actions, distance, episodes.
    pub best: Option<(bool, f64, u64)>,
}

impl Magail {
    /// A checkpoint of the run as it stands (between iterations).
    pub fn checkpoint(&self) -> Result<MagailCheckpoint, LearnError> {
        let best = self.selector.best();
        Ok(MagailCheckpoint {
            generator: self.generator.checkpoint()?,
            discriminators: self
                .discriminators
                .blocks
                .iter()
                .map(|b| record_bytes(&b.net))
                .collect::<Result<_, _>>()?,
            disc_optims: self
                .discriminators
                .blocks
                .iter()
                .map(|b| optim_bytes(&b.optim))
                .collect::<Result<_, _>>()?,
            learner: self.learner.clone(),
            best_record: best.map(|b| b.record.clone()),
            state: MagailState {
                seed: self.seed,
                config: self.config.clone(),
                disc_updates: self.disc_updates,
                rng: self.rng.state(),
                next_selection: self.selector.next_due(),
                best: best.map(|b| (b.stochastic, b.distance, b.episodes)),
            },
        })
    }

    /// Continues a run from `checkpoint`, with the same demonstrations.
    pub fn resume(
        scenario: &Scenario,
        demos: &[Track],
        checkpoint: &MagailCheckpoint,
    ) -> Result<Self, LearnError> {
        let state = &checkpoint.state;
        let fresh = MagailConfig {
            // The generator is restored below: no need to clone it again.
            warm_start_epochs: 0,
            ..state.config.clone()
        };
        let mut me = Self::new(scenario, demos, fresh, state.seed)?;
        me.config = state.config.clone();
        me.generator = Mappo::resume(scenario, &checkpoint.generator)?;
        let saved = checkpoint.discriminators.len();
        if saved > 0 && saved != me.discriminators.blocks.len() {
            // Written with another split of the heads into blocks (the split
            // never changes the results): continue in the checkpoint's.
            let (heads, h) = (me.discriminators.heads(), me.config.disc_hidden);
            me.discriminators = Discriminators::in_blocks(
                heads,
                heads.div_ceil(saved),
                &[me.input_dim, h, h, 1],
                &mut Rng::new(0),
                &training_device(),
            );
        }
        restore_blocks(&mut me.discriminators.blocks, checkpoint)?;
        if checkpoint.learner.len() != me.n_agents {
            return Err(LearnError::Checkpoint(format!(
                "the checkpoint remembers learner rows of {} agents; the scenario has {}",
                checkpoint.learner.len(),
                me.n_agents
            )));
        }
        me.learner = checkpoint.learner.clone();
        me.disc_updates = state.disc_updates;
        me.rng = Rng::from_state(state.rng);
        me.selector.restore(
            state.next_selection,
            match (&state.best, &checkpoint.best_record) {
                (Some((stochastic, distance, episodes)), Some(record)) => Some(Snapshot {
                    record: record.clone(),
                    stochastic: *stochastic,
                    distance: *distance,
                    episodes: *episodes,
                }),
                _ => None,
            },
        );
        Ok(me)
    }
}

/// Loads each block of discriminators' record and optimizer state from
/// `checkpoint`, which must hold as many blocks as `blocks`.
fn restore_blocks(blocks: &mut [Block], checkpoint: &MagailCheckpoint) -> Result<(), LearnError> {
    if checkpoint.discriminators.len() != blocks.len()
        || checkpoint.disc_optims.len() != blocks.len()
    {
        return Err(LearnError::Checkpoint(format!(
            "the checkpoint holds {} blocks of discriminators and {} optimizer states; this run has {}",
            checkpoint.discriminators.len(),
            checkpoint.disc_optims.len(),
            blocks.len()
        )));
    }
    for (k, (block, (record, optim))) in blocks
        .iter_mut()
        .zip(
            checkpoint
                .discriminators
                .iter()
                .zip(&checkpoint.disc_optims),
        )
        .enumerate()
    {
        let what = format!("discriminator block {k}");
        block.net = load_record(block.net.clone(), record, &what)?;
        block.optim = AdamConfig::new()
            .init()
            .from_bytes(Bytes::from_bytes_vec(optim.clone()))
            .map_err(|e| LearnError::Checkpoint(format!("{what} optimizer state: {e:?}")))?;
    }
    Ok(())
}
