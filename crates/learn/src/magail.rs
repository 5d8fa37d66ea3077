//! MA-GAIL with demonstration sharing, after Agunloye, Ramchurn and Soorati,
//! "Learning to Imitate Spatial Organization in Multi-robot Systems" (Algorithm 1),
//! on Song et al. 2018's multi-agent GAIL.
//!
//! * `n` discriminators `D_1..D_n`, each an MLP of two 128-unit ReLU layers on the
//!   cohesion features `f_i` (the paper's eq. 2), state only, Adam at lr 1e-5.
//! * Demonstration sharing: `D_k` learns to tell agent `k`'s learner features from
//!   the features of *all* expert agents, so a learner is rewarded for behaving
//!   like any expert.
//! * Reward: the paper writes `log D + log(1 - D)`; we read it as the standard
//!   GAIL reward `log D - log(1 - D)` with `D = P(expert)`, which is the
//!   discriminator's logit (DESIGN.md section 4).
//! * Schedule: discriminators first train after 50 learner episodes, then every
//!   50th episode up to episode 1,000, then every 500th.
//! * Generator: PS-MAPPO ([`crate::mappo`]) fed with the discriminator rewards.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Bytes, Tensor};
use serde::{Deserialize, Serialize};
use swarm_sim::{Cell, Rng, Scenario, VecEnv};

use crate::LearnError;
use crate::backend::{inference_device, training_device};
use crate::distance::{Snapshot, SnapshotSelector};
use crate::mappo::{
    Checkpoint, Mappo, MappoConfig, Rollout, UpdateStats, load_record, optim_bytes, record_bytes,
};
use crate::nets::GroupedMlp;
use crate::tensors::values;

/// What a discriminator scores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiscInputs {
    /// Cohesion features: minus normalised distances to the other agents and
    /// the fixed entities (the paper's eq. 2).
    Features,
    /// The policy's raw observation (positions; an ablation).
    Observations,
}

/// MA-GAIL settings; every field defaults to the paper's value or, where the
/// paper is silent, to ours (documented in `docs/decisions.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MagailConfig {
    /// Learner episodes (the paper: 10,000).
    pub episodes: u64,
    /// Hidden units of each of the discriminators' two layers.
    pub disc_hidden: usize,
    /// Discriminator learning rate (Adam).
    pub disc_lr: f64,
    /// First discriminator training after this many learner episodes.
    pub first_update: u64,
    /// Then every this many episodes...
    pub early_every: u64,
    /// ...up to this episode...
    pub early_until: u64,
    /// ...and every this many after it.
    pub late_every: u64,
    /// Mini-batch steps per discriminator per training.
    pub disc_steps: usize,
    /// Rows per discriminator mini-batch (half expert, half learner).
    pub disc_batch: usize,
    /// Each discriminator sees every expert agent's features (the paper's
    /// demonstration sharing); off, `D_k` sees expert agent `k`'s only.
    pub share_demonstrations: bool,
    /// One discriminator for all agents instead of `n` (an ablation).
    pub shared_discriminator: bool,
    /// Score consecutive pairs `(f_t, f_{t+1})` of cohesion features instead of
    /// single `f_t` (still state-only: no actions). A single-step discriminator
    /// cannot tell a swarm that explores from one that sits still on the same
    /// cells; a pair can (GAIfO, Torabi et al. 2018). Off is the paper's setting.
    pub transitions: bool,
    /// Learner rows per discriminator kept across trainings (the newest); 0
    /// keeps only those since the last training. A discriminator that forgets
    /// the learner's old mistakes stops penalising them, and the learner drifts
    /// back into them.
    pub learner_buffer: usize,
    /// MiB that the learner rows of all discriminators together may hold; past
    /// it each agent keeps its newest rows. Rows grow with the swarm twice over
    /// (more agents, longer features): 100,000 rows for each of 100 agents
    /// would be 10 GB, where at 3 agents they are 10 MB.
    pub learner_budget_mib: usize,
    /// Snapshots are scored from this fraction of the budget on (0 to 1)...
    pub select_from: f64,
    /// ...every this many learner episodes (0: keep the final policy only)...
    pub select_every: u64,
    /// ...on this many episodes from the demonstrations' starts; the snapshot
    /// whose swarm flies closest to the demonstrations (greedy or sampled,
    /// [`crate::distance`]) is the result. No reward is used.
    pub select_episodes: usize,
    /// Epochs of behaviour cloning on the demonstrations' inferred actions that
    /// start the shared policy before adversarial training (0: a random start,
    /// the paper's).
    pub warm_start_epochs: usize,
    /// What the discriminators see: the cohesion features (the paper's) or the
    /// raw observations (an ablation).
    pub inputs: DiscInputs,
    /// The generator.
    pub mappo: MappoConfig,
}

impl Default for MagailConfig {
    fn default() -> Self {
        Self {
            episodes: 10_000,
            disc_hidden: 128,
            disc_lr: 1e-3,
            first_update: 50,
            early_every: 50,
            early_until: 1_000,
            late_every: 500,
            disc_steps: 300,
            disc_batch: 512,
            share_demonstrations: true,
            shared_discriminator: false,
            transitions: true,
            learner_buffer: 100_000,
            learner_budget_mib: 512,
            select_from: 0.5,
            select_every: 500,
            select_episodes: 64,
            warm_start_epochs: 10,
            // Advantages left unnormalised: near the experts' behaviour the
            // discriminator's rewards are mostly noise, and rescaling noise to
            // unit variance walks the policy away from a good start.
            mappo: MappoConfig {
                advantage_norm: false,
                ..MappoConfig::default()
            },
            inputs: DiscInputs::Features,
        }
    }
}

impl MagailConfig {
    /// Checks the settings (the generator's too); the error names the field.
    pub fn validate(&self) -> Result<(), LearnError> {
        let bad = |field: &str, problem: &str| {
            Err(LearnError::Config {
                field: field.into(),
                problem: problem.into(),
            })
        };
        if !(self.disc_lr.is_finite() && self.disc_lr > 0.0) {
            return bad("disc_lr", "must be a positive number");
        }
        if !(0.0..=1.0).contains(&self.select_from) {
            return bad("select_from", "must be a fraction of the budget, 0 to 1");
        }
        for (field, value) in [
            ("episodes", self.episodes as usize),
            ("disc_hidden", self.disc_hidden),
            ("disc_steps", self.disc_steps),
            ("early_every", self.early_every as usize),
            ("late_every", self.late_every as usize),
            ("select_episodes", self.select_episodes),
            ("learner_budget_mib", self.learner_budget_mib),
        ] {
            if value == 0 {
                return bad(field, "must be at least 1");
            }
        }
        if self.disc_batch < 2 {
            return bad(
                "disc_batch",
                "must be at least 2 (half expert, half learner)",
            );
        }
        self.mappo.validate()
    }

    /// The paper's settings where it gives them: discriminators at lr 1e-5 on
    /// single cohesion-feature vectors, trained on the learner's newest rows only,
    /// and the final policy kept. [`Default`] is swarmtwin's: pairs of feature
    /// vectors, a remembering discriminator at lr 1e-3 with 300 steps per
    /// training, and the snapshot that flies closest to the demonstrations
    /// (`docs/decisions.md` measures what each change buys).
    pub fn paper() -> Self {
        Self {
            disc_lr: 1e-5,
            disc_steps: 100,
            transitions: false,
            learner_buffer: 0,
            select_every: 0,
            warm_start_epochs: 0,
            mappo: MappoConfig::default(),
            ..Self::default()
        }
    }

    /// Whether a discriminator training falls in `(before, after]` learner
    /// episodes: at `first_update`, every `early_every` up to `early_until`, then
    /// every `late_every`.
    pub fn disc_update_due(&self, before: u64, after: u64) -> bool {
        (before + 1..=after).any(|e| {
            e >= self.first_update
                && ((e <= self.early_until && e % self.early_every.max(1) == 0)
                    || (e > self.early_until && e % self.late_every.max(1) == 0)
                    || e == self.first_update)
        })
    }
}

/// The cohesion features of every agent after every step of demonstrations,
/// `[row][input]` per agent: `per_agent[k]` holds agent `k`'s rows; with
/// `transitions`, each row is the features before the step, then after it.
pub fn expert_features(
    scenario: &Scenario,
    demos: &[Vec<Vec<Cell>>],
    transitions: bool,
) -> Result<Vec<Vec<f32>>, LearnError> {
    demo_inputs(scenario, demos, transitions, DiscInputs::Features)
}

/// The discriminator inputs of every agent after every step of demonstrations,
/// per agent, as [`expert_features`] but of either kind.
pub fn demo_inputs(
    scenario: &Scenario,
    demos: &[Vec<Vec<Cell>>],
    transitions: bool,
    inputs: DiscInputs,
) -> Result<Vec<Vec<f32>>, LearnError> {
    let n = scenario.n_agents();
    let dim = inputs.dim(scenario);
    let mut per_agent = vec![Vec::new(); n];
    let mut env = VecEnv::new(scenario, 1);
    let mut before = Vec::new();
    for (d, cells) in demos.iter().enumerate() {
        for (step, row) in cells.iter().enumerate() {
            env.reset_with(std::slice::from_ref(row))
                .map_err(|e| LearnError::Shape(format!("demonstration {d}, step {step}: {e}")))?;
            let f = match inputs {
                DiscInputs::Features => env.features(),
                DiscInputs::Observations => env.observations(),
            };
            if step > 0 {
                for (k, rows) in per_agent.iter_mut().enumerate() {
                    if transitions {
                        rows.extend_from_slice(&before[k * dim..(k + 1) * dim]);
                    }
                    rows.extend_from_slice(&f[k * dim..(k + 1) * dim]);
                }
            }
            before.clear();
            before.extend_from_slice(f);
        }
    }
    Ok(per_agent)
}

impl DiscInputs {
    /// Values per agent and step.
    pub fn dim(self, scenario: &Scenario) -> usize {
        match self {
            Self::Features => scenario.feature_dim(),
            Self::Observations => scenario.obs_dim(),
        }
    }
}

/// The discriminator inputs of a rollout, `[t][lane][input]`: the features (or
/// observations) after each step, preceded by those before it with
/// `transitions`.
pub fn rollout_inputs(rollout: &Rollout, transitions: bool, inputs: DiscInputs) -> Vec<f32> {
    let (steps, lanes) = (rollout.steps, rollout.lanes);
    // `after(t)` and `before(t)`: one agent-step's values.
    let (values, first, last): (&[f32], &[f32], &[f32]) = match inputs {
        DiscInputs::Features => (&rollout.features, &rollout.initial_features, &[]),
        DiscInputs::Observations => (&rollout.obs, &[], &rollout.final_obs),
    };
    let dim = values.len() / (steps * lanes).max(1);
    let row =
        |t: usize, lane: usize| &values[(t * lanes + lane) * dim..(t * lanes + lane + 1) * dim];
    let after = |t: usize, lane: usize| -> &[f32] {
        match inputs {
            DiscInputs::Features => row(t, lane),
            DiscInputs::Observations if t + 1 < steps => row(t + 1, lane),
            DiscInputs::Observations => &last[lane * dim..(lane + 1) * dim],
        }
    };
    let before = |t: usize, lane: usize| -> &[f32] {
        match inputs {
            DiscInputs::Features if t == 0 => &first[lane * dim..(lane + 1) * dim],
            DiscInputs::Features => row(t - 1, lane),
            DiscInputs::Observations => row(t, lane),
        }
    };
    let width = if transitions { 2 } else { 1 };
    let mut out = Vec::with_capacity(width * steps * lanes * dim);
    for t in 0..steps {
        for lane in 0..lanes {
            if transitions {
                out.extend_from_slice(before(t, lane));
            }
            out.extend_from_slice(after(t, lane));
        }
    }
    out
}

/// Behaviour-clones the generator's shared actor on every agent's inferred
/// (observation, action) pairs for `epochs` epochs.
pub fn warm_start(
    generator: &mut Mappo,
    scenario: &Scenario,
    demos: &[Vec<Vec<Cell>>],
    epochs: usize,
    seed: u64,
) -> Result<(), LearnError> {
    let (mut obs, mut actions) = (Vec::new(), Vec::new());
    for agent in 0..scenario.n_agents() {
        let (o, a) = crate::bc::pairs(scenario, demos, agent)?;
        obs.extend(o);
        actions.extend(a);
    }
    let config = crate::bc::BcConfig {
        epochs,
        ..crate::bc::BcConfig::default()
    };
    let mut rng = Rng::stream(seed, 0xB0C);
    generator.reshape_actor(|actor| {
        crate::bc::fit(actor, &obs, &actions, &config, &mut rng, &mut |_, _| {}).map(|(a, _)| a)
    })
}

/// Threads the discriminators train on: the heads are split into this many
/// blocks (two, for the two cores this project targets). Heads share nothing,
/// so the split changes the wall time, never the results.
pub const DISC_WORKERS: usize = 2;

/// Discriminator heads `first..first + net.groups()`: one grouped network, so each
/// forward or backward pass is one batched matmul per layer for all of them, and
/// one Adam over their parameters (elementwise, so each head trains as it would
/// alone).
#[derive(Clone)]
struct Block {
    first: usize,
    net: GroupedMlp,
    optim: ModuleOptimizer,
}

/// The discriminators: `n` heads (one with `shared_discriminator`) in
/// [`DISC_WORKERS`] blocks, each trained on a thread of its own.
struct Discriminators {
    blocks: Vec<Block>,
}

impl Discriminators {
    /// `heads` heads of `sizes`, drawn from `rng` in head order (as `heads`
    /// separate networks made one after another would be).
    fn new(heads: usize, sizes: &[usize], rng: &mut Rng, device: &burn::tensor::Device) -> Self {
        let per_block = heads.div_ceil(DISC_WORKERS.min(heads).max(1)).max(1);
        let blocks = (0..heads)
            .step_by(per_block)
            .map(|first| Block {
                first,
                net: GroupedMlp::new(per_block.min(heads - first), sizes, 1.0, rng, device),
                optim: AdamConfig::new().init(),
            })
            .collect();
        Self { blocks }
    }

    fn heads(&self) -> usize {
        self.blocks.iter().map(|b| b.net.groups()).sum()
    }

    #[cfg(test)]
    fn head(&self, k: usize) -> Result<crate::nets::Mlp, LearnError> {
        let block = self
            .blocks
            .iter()
            .find(|b| (b.first..b.first + b.net.groups()).contains(&k))
            .ok_or_else(|| LearnError::Shape(format!("no discriminator {k}")))?;
        block.net.head(k - block.first)
    }
}

/// One discriminator training of `block`: `steps` Adam steps on the mini-batches
/// `batches` (its heads', [`draw_batches`]) of rows from `expert` and `learner`
/// (its heads' pools). Returns how many of the last batch's rows it classified
/// correctly, and of how many.
#[allow(clippy::too_many_arguments)]
fn train_block(
    block: &mut Block,
    batches: &[(Vec<u32>, Vec<u32>)],
    expert: &[&[f32]],
    learner: &[&[f32]],
    fd: usize,
    half: usize,
    steps: usize,
    lr: f64,
) -> Result<(usize, usize), LearnError> {
    let device = training_device();
    let heads = block.net.groups();
    let mut last = (0, 0);
    for step in 0..steps {
        let mut e_rows = Vec::with_capacity(heads * half * fd);
        let mut l_rows = Vec::with_capacity(heads * half * fd);
        for (k, (e_idx, l_idx)) in batches.iter().enumerate() {
            for i in step * half..(step + 1) * half {
                let (e, l) = (e_idx[i] as usize, l_idx[i] as usize);
                e_rows.extend_from_slice(&expert[k][e * fd..(e + 1) * fd]);
                l_rows.extend_from_slice(&learner[k][l * fd..(l + 1) * fd]);
            }
        }
        let e: Tensor<2> = block
            .net
            .forward(grouped(e_rows, heads, fd, &device))
            .squeeze_dim::<2>(2);
        let l: Tensor<2> = block
            .net
            .forward(grouped(l_rows, heads, fd, &device))
            .squeeze_dim::<2>(2);
        if step + 1 == steps {
            let (ev, lv) = (values(e.clone())?, values(l.clone())?);
            let correct =
                ev.iter().filter(|&&x| x > 0.0).count() + lv.iter().filter(|&&x| x <= 0.0).count();
            last = (correct, ev.len() + lv.len());
        }
        let loss = grouped_discriminator_loss(e, l);
        let grads = GradientsParams::from_grads(loss.backward(), &block.net);
        block.net = block.optim.step(lr, block.net.clone(), grads);
    }
    Ok(last)
}

/// Each head's mini-batch row indices for every step of one training:
/// `[head][step * half + i]` into its expert and its learner rows. Drawn head by
/// head, expert then learner for each row, so a seed gives every head the rows it
/// would get if the heads were trained one after another.
fn draw_batches(
    rng: &mut Rng,
    pools: &[(usize, usize)],
    steps: usize,
    half: usize,
) -> Vec<(Vec<u32>, Vec<u32>)> {
    pools
        .iter()
        .map(|&(ne, nl)| {
            let (mut e, mut l) = (
                Vec::with_capacity(steps * half),
                Vec::with_capacity(steps * half),
            );
            for _ in 0..steps * half {
                e.push(rng.below(ne as u32));
                l.push(rng.below(nl as u32));
            }
            (e, l)
        })
        .collect()
}

/// `rows` (row-major, `[groups][batch][dim]`) as a tensor.
fn grouped(rows: Vec<f32>, groups: usize, dim: usize, device: &burn::tensor::Device) -> Tensor<3> {
    let batch = rows.len() / (groups * dim).max(1);
    Tensor::from_data(
        burn::tensor::TensorData::new(rows, [groups, batch, dim]),
        device,
    )
}

/// `log(1 + exp(x))`, stable for large |x|.
fn softplus<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    let relu = x.clone().clamp_min(0.0);
    relu + (x.abs().neg().exp() + 1.0).log()
}

/// The discriminator loss on logits: binary cross-entropy with expert = 1,
/// learner = 0, i.e. `mean softplus(-expert) + mean softplus(learner)`.
pub fn discriminator_loss(expert_logits: Tensor<1>, learner_logits: Tensor<1>) -> Tensor<1> {
    softplus(expert_logits.neg()).mean() + softplus(learner_logits).mean()
}

/// [`discriminator_loss`] of each head of `[heads, batch]` logits, summed over
/// the heads: each head's gradient is that of its own loss.
pub fn grouped_discriminator_loss(expert: Tensor<2>, learner: Tensor<2>) -> Tensor<1> {
    let per_head = softplus(expert.neg()).mean_dim(1) + softplus(learner).mean_dim(1);
    per_head.sum()
}

/// Everything needed to continue an MA-GAIL run exactly where it stopped.
#[derive(Debug, Clone)]
pub struct MagailCheckpoint {
    /// The generator's checkpoint.
    pub generator: Checkpoint,
    /// The discriminators' burn records, one per block of heads (one grouped
    /// network each, [`DISC_WORKERS`] blocks).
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

/// The MA-GAIL trainer.
pub struct Magail {
    config: MagailConfig,
    generator: Mappo,
    discriminators: Discriminators,
    /// Expert features per agent (with sharing, every pool is the union).
    /// Expert rows per discriminator; with sharing, every entry is the same
    /// allocation (n copies of every agent's rows would cost n^2 memory).
    expert: Vec<std::sync::Arc<[f32]>>,
    /// Learner features per agent since the last discriminator training.
    learner: Vec<Vec<f32>>,
    n_agents: usize,
    /// Length of a discriminator input (features, or a pair of them).
    input_dim: usize,
    disc_updates: u64,
    rng: Rng,
    seed: u64,
    selector: SnapshotSelector,
}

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

impl Magail {
    /// A trainer for `scenario` imitating `demos` (cells `[demo][step][agent]`).
    pub fn new(
        scenario: &Scenario,
        demos: &[Vec<Vec<Cell>>],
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
        let expert: Vec<std::sync::Arc<[f32]>> =
            if config.share_demonstrations || config.shared_discriminator {
                let all: std::sync::Arc<[f32]> = per_agent.concat().into();
                vec![all; n]
            } else {
                per_agent.into_iter().map(Into::into).collect()
            };
        let device = training_device();
        let mut rng = Rng::stream(seed, u64::MAX - 1);
        let count = if config.shared_discriminator { 1 } else { n };
        let h = config.disc_hidden;
        let discriminators = Discriminators::new(count, &[fd, h, h, 1], &mut rng, &device);
        let selector = SnapshotSelector::new(scenario, demos, config.select_episodes, seed)?
            .scheduled(&config);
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
        Ok(Self {
            seed,
            selector,
            generator,
            discriminators,
            expert,
            learner: vec![Vec::new(); n],
            n_agents: n,
            input_dim: fd,
            disc_updates: 0,
            rng,
            config,
        })
    }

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
        demos: &[Vec<Vec<Cell>>],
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
        let blocks = &mut me.discriminators.blocks;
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

    /// The generator (its policy is the reconstructed behaviour).
    pub fn generator(&self) -> &Mappo {
        &self.generator
    }

    /// Learner episodes so far.
    pub fn episodes(&self) -> u64 {
        self.generator.episodes()
    }

    /// The expert feature rows discriminator `k` trains against.
    pub fn expert_pool(&self, k: usize) -> &[f32] {
        &self.expert[k.min(self.expert.len() - 1)][..]
    }

    /// Learner rows each agent may keep under `learner_budget_mib`.
    pub fn learner_cap_rows(&self) -> usize {
        let bytes = self.config.learner_budget_mib.saturating_mul(1 << 20);
        (bytes / (self.n_agents * self.input_dim * std::mem::size_of::<f32>()).max(1)).max(1)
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

    /// The rewards of the last rollout: `D_k`'s logit on agent `k`'s inputs.
    pub fn rewards(&self) -> Result<Vec<f32>, LearnError> {
        let r = self.generator.rollout();
        let inputs = rollout_inputs(r, self.config.transitions, self.config.inputs);
        self.rewards_on(r.steps, r.lanes, &inputs)
    }

    fn rewards_on(
        &self,
        steps: usize,
        lanes: usize,
        inputs: &[f32],
    ) -> Result<Vec<f32>, LearnError> {
        let (fd, n) = (self.input_dim, self.n_agents);
        let heads = self.discriminators.heads();
        let mut out = vec![0.0f32; steps * lanes];
        for block in &self.discriminators.blocks {
            // Head `k` scores agent `k`'s rows (every agent's with one head);
            // lanes hold the agents in turn, so each head gets as many rows.
            let mine = block.first..block.first + block.net.groups();
            let mut rows = Vec::with_capacity(inputs.len() / heads * mine.len());
            let mut slots = Vec::with_capacity(steps * lanes / heads * mine.len());
            for k in mine {
                // Agent `k`'s lanes are every `n`th from `k`; one head takes all.
                let (first, stride) = if heads == 1 { (0, 1) } else { (k, n) };
                for t in 0..steps {
                    for lane in (first..lanes).step_by(stride) {
                        let i = t * lanes + lane;
                        rows.extend_from_slice(&inputs[i * fd..(i + 1) * fd]);
                        slots.push(i);
                    }
                }
            }
            let net = block.net.valid();
            let groups = net.groups();
            let logits = values(net.forward(grouped(rows, groups, fd, &inference_device())))?;
            for (slot, logit) in slots.into_iter().zip(logits) {
                out[slot] = logit;
            }
        }
        Ok(out)
    }

    fn train_discriminators(&mut self) -> Result<f64, LearnError> {
        let (fd, half) = (self.input_dim, (self.config.disc_batch / 2).max(1));
        let heads = self.discriminators.heads();
        let (steps, lr) = (self.config.disc_steps, self.config.disc_lr);
        // One shared discriminator sees every agent's learner rows.
        let everyone: Vec<f32>;
        let learner: Vec<&[f32]> = if heads == 1 && self.n_agents > 1 {
            everyone = self.learner.concat();
            vec![&everyone]
        } else {
            self.learner.iter().map(Vec::as_slice).collect()
        };
        let expert: Vec<&[f32]> = (0..heads).map(|k| &self.expert[k][..]).collect();
        let pools: Vec<(usize, usize)> = expert
            .iter()
            .zip(&learner)
            .map(|(e, l)| (e.len() / fd, l.len() / fd))
            .collect();
        let mut accuracy = f64::NAN;
        // Every agent gathers rows at the same pace: all heads have rows or none.
        if pools.iter().all(|&(ne, nl)| ne > 0 && nl > 0) {
            let batches = draw_batches(&mut self.rng, &pools, steps, half);
            let results = std::thread::scope(|scope| {
                let jobs: Vec<_> = self
                    .discriminators
                    .blocks
                    .iter_mut()
                    .map(|block| {
                        let mine = block.first..block.first + block.net.groups();
                        let (b, e, l) = (
                            &batches[mine.clone()],
                            &expert[mine.clone()],
                            &learner[mine],
                        );
                        scope.spawn(move || train_block(block, b, e, l, fd, half, steps, lr))
                    })
                    .collect();
                jobs.into_iter()
                    .map(|job| {
                        job.join().unwrap_or_else(|_| {
                            Err(LearnError::Backend(
                                "a discriminator training thread panicked".into(),
                            ))
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()
            })?;
            let (correct, total) = results
                .iter()
                .fold((0, 0), |(c, t), &(c2, t2)| (c + c2, t + t2));
            accuracy = correct as f64 / total.max(1) as f64;
        }
        let keep = self.config.learner_buffer * fd;
        for rows in &mut self.learner {
            let excess = rows.len().saturating_sub(keep);
            rows.drain(..excess);
        }
        self.disc_updates += 1;
        Ok(accuracy)
    }

    /// One iteration of Algorithm 1: roll out, train the discriminators when the
    /// schedule says so, reward the learners with the logits, update the policy.
    pub fn iterate(&mut self) -> Result<IterationStats, LearnError> {
        let before = self.generator.episodes();
        let (transitions, kind) = (self.config.transitions, self.config.inputs);
        let rollout = self.generator.collect()?;
        let true_return = rollout
            .episode_returns
            .iter()
            .map(|&r| f64::from(r))
            .sum::<f64>()
            / rollout.episode_returns.len().max(1) as f64;
        let (steps, lanes, fd, n) = (rollout.steps, rollout.lanes, self.input_dim, self.n_agents);
        let inputs = rollout_inputs(rollout, transitions, kind);
        for t in 0..steps {
            for lane in 0..lanes {
                let i = t * lanes + lane;
                self.learner[lane % n].extend_from_slice(&inputs[i * fd..(i + 1) * fd]);
            }
        }
        let cap = self.learner_cap_rows() * fd;
        for rows in &mut self.learner {
            let excess = rows.len().saturating_sub(cap);
            rows.drain(..excess);
        }
        let after = self.generator.episodes();
        let due = self.config.disc_update_due(before, after);
        let disc_accuracy = if due {
            self.train_discriminators()?
        } else {
            f64::NAN
        };
        let rewards = self.rewards_on(steps, lanes, &inputs)?;
        let disc_reward =
            rewards.iter().map(|&r| f64::from(r)).sum::<f64>() / rewards.len().max(1) as f64;
        let update = self.generator.update(&rewards)?;
        let policy = self.generator.policy();
        let selection = self.selector.tick(
            std::slice::from_ref(&policy),
            after,
            after >= self.config.episodes,
        )?;
        Ok(IterationStats {
            selection,
            episodes: after,
            true_return,
            disc_reward,
            disc_trained: due,
            disc_accuracy,
            update,
        })
    }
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

/// The GAIL reward for a discriminator output `d = P(expert)`:
/// `log d - log(1 - d)`, which is the logit that [`Magail::rewards`] returns.
pub fn gail_reward(d: f64) -> f64 {
    d.ln() - (1.0 - d).ln()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensors::{scalar, vector};

    #[test]
    fn the_schedule_is_the_papers() {
        let c = MagailConfig::default();
        let due: Vec<u64> = (1..=3000)
            .filter(|&e| c.disc_update_due(e - 1, e))
            .collect();
        let mut want: Vec<u64> = (1..=20).map(|k| 50 * k).collect();
        want.extend([1500, 2000, 2500, 3000]);
        assert_eq!(due, want);
        // Batched episodes: a window that contains a scheduled episode is due.
        assert!(c.disc_update_due(32, 64));
        assert!(!c.disc_update_due(1000, 1400));
        assert!(c.disc_update_due(1480, 1512));
    }

    #[test]
    fn the_loss_and_the_reward_have_the_right_sign() {
        let device = inference_device();
        // A discriminator sure of both (expert logit +5, learner -5) has low loss.
        let good = scalar(discriminator_loss(
            vector(vec![5.0], &device),
            vector(vec![-5.0], &device),
        ))
        .unwrap();
        let bad = scalar(discriminator_loss(
            vector(vec![-5.0], &device),
            vector(vec![5.0], &device),
        ))
        .unwrap();
        assert!(good < 0.02 && bad > 9.9, "{good} {bad}");
        // softplus(0) = ln 2 on each side.
        let even = scalar(discriminator_loss(
            vector(vec![0.0], &device),
            vector(vec![0.0], &device),
        ))
        .unwrap();
        assert!((even - 2.0 * 2f32.ln()).abs() < 1e-6);
        // The reward is the logit: positive where D believes "expert".
        for logit in [-3.0f64, 0.0, 2.5] {
            let d = 1.0 / (1.0 + (-logit).exp());
            assert!((gail_reward(d) - logit).abs() < 1e-9);
        }
    }

    #[test]
    fn rollout_inputs_pair_each_step_with_the_one_before() {
        // Two steps, one lane, one value per step.
        let r = Rollout {
            steps: 2,
            lanes: 1,
            obs: vec![10.0, 11.0],
            final_obs: vec![12.0],
            features: vec![1.0, 2.0],
            initial_features: vec![0.0],
            ..Rollout::default()
        };
        let f = DiscInputs::Features;
        let o = DiscInputs::Observations;
        assert_eq!(rollout_inputs(&r, false, f), [1.0, 2.0]);
        assert_eq!(rollout_inputs(&r, true, f), [0.0, 1.0, 1.0, 2.0]);
        // Observations are recorded before each step: after step t is t + 1's.
        assert_eq!(rollout_inputs(&r, false, o), [11.0, 12.0]);
        assert_eq!(rollout_inputs(&r, true, o), [10.0, 11.0, 11.0, 12.0]);
    }

    /// The grouped discriminators against `n` separate networks, each trained
    /// alone with its own Adam on the same mini-batches: the same logits.
    #[test]
    fn grouped_discriminators_train_as_separate_ones() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let demos: Vec<Vec<Vec<Cell>>> = swarm_sim::run_episodes(
            &scenario,
            &mut swarm_sim::RandomPolicy,
            4,
            3,
            &swarm_sim::Init::Random,
            true,
        )
        .unwrap()
        .into_iter()
        .filter_map(|e| e.cells)
        .collect();
        let config = MagailConfig {
            first_update: 1,
            early_every: 1,
            disc_steps: 12,
            disc_batch: 64,
            disc_hidden: 32,
            warm_start_epochs: 0,
            select_every: 0,
            mappo: MappoConfig {
                n_envs: 2,
                ..MappoConfig::default()
            },
            ..MagailConfig::default()
        };
        let mut run = Magail::new(&scenario, &demos, config.clone(), 5).unwrap();
        let device = training_device();
        let mut heads: Vec<crate::nets::Mlp> = (0..3)
            .map(|k| run.discriminators.head(k).unwrap())
            .collect();
        let mut rng = run.rng.clone();
        let stats = run.iterate().unwrap();
        assert!(stats.disc_trained);
        // The rows the training saw: the first rollout's, and every expert's.
        let fd = run.input_dim;
        let pools: Vec<(usize, usize)> = (0..3)
            .map(|k| (run.expert[k].len() / fd, run.learner[k].len() / fd))
            .collect();
        let half = config.disc_batch / 2;
        let batches = draw_batches(&mut rng, &pools, config.disc_steps, half);
        for (k, head) in heads.iter_mut().enumerate() {
            let mut optim = AdamConfig::new().init();
            for step in 0..config.disc_steps {
                let (mut e_rows, mut l_rows) = (Vec::new(), Vec::new());
                for i in step * half..(step + 1) * half {
                    let (e, l) = (batches[k].0[i] as usize, batches[k].1[i] as usize);
                    e_rows.extend_from_slice(&run.expert[k][e * fd..(e + 1) * fd]);
                    l_rows.extend_from_slice(&run.learner[k][l * fd..(l + 1) * fd]);
                }
                let e = head
                    .forward(crate::tensors::matrix(e_rows, half, fd, &device))
                    .squeeze_dim::<1>(1);
                let l = head
                    .forward(crate::tensors::matrix(l_rows, half, fd, &device))
                    .squeeze_dim::<1>(1);
                let grads =
                    GradientsParams::from_grads(discriminator_loss(e, l).backward(), &*head);
                *head = optim.step(config.disc_lr, head.clone(), grads);
            }
        }
        // Score the learner's rows with both.
        let mut worst = 0.0f32;
        for (k, head) in heads.iter().enumerate() {
            let rows = run.learner[k].clone();
            let n = rows.len() / fd;
            let want =
                values(head.forward(crate::tensors::matrix(rows.clone(), n, fd, &device))).unwrap();
            let got = values(
                run.discriminators
                    .head(k)
                    .unwrap()
                    .forward(crate::tensors::matrix(rows, n, fd, &device)),
            )
            .unwrap();
            for (a, b) in got.iter().zip(&want) {
                worst = worst.max((a - b).abs() / (1.0 + b.abs()));
            }
        }
        // Training moved the heads (the comparison is not of untrained nets).
        let first_row = |d: &Discriminators| {
            let row = crate::tensors::matrix(run.learner[0][..fd].to_vec(), 1, fd, &device);
            values(d.head(0).unwrap().forward(row)).unwrap()
        };
        let untrained = Magail::new(&scenario, &demos, config, 5).unwrap();
        let (before, after) = (
            first_row(&untrained.discriminators),
            first_row(&run.discriminators),
        );
        assert!((before[0] - after[0]).abs() > 1e-3, "{before:?} {after:?}");
        assert!(
            worst < 1e-5,
            "grouped and separate discriminators differ by {worst}"
        );
    }

    #[test]
    fn sharing_feeds_every_discriminator_all_experts() {
        let scenario = Scenario::resolve("homing").unwrap();
        let demo: Vec<Vec<Cell>> = (0..=50)
            .map(|t| vec![Cell::new(0, t % 10), Cell::new(5, 5), Cell::new(9, 0)])
            .collect();
        let demos = vec![demo];
        // Pairs (f_t, f_{t+1}) by default: 50 steps of two feature vectors.
        let per_agent = expert_features(&scenario, &demos, true).unwrap();
        assert_eq!(per_agent[0].len(), 50 * 2 * scenario.feature_dim());
        let singles = expert_features(&scenario, &demos, false).unwrap();
        assert_eq!(singles[0].len(), 50 * scenario.feature_dim());
        // The second half of a pair is the single row of the same step.
        let fd = scenario.feature_dim();
        assert_eq!(per_agent[1][fd..2 * fd], singles[1][..fd]);
        assert_eq!(per_agent[1][2 * fd + fd..4 * fd], singles[1][fd..2 * fd]);
        // ...and its first half the row of the step before.
        assert_eq!(per_agent[1][2 * fd..3 * fd], singles[1][..fd]);
        let mut config = MagailConfig {
            mappo: MappoConfig {
                n_envs: 2,
                ..MappoConfig::default()
            },
            ..MagailConfig::default()
        };
        let shared = Magail::new(&scenario, &demos, config.clone(), 0).unwrap();
        for k in 0..3 {
            assert_eq!(shared.expert_pool(k), per_agent.concat().as_slice());
        }
        config.share_demonstrations = false;
        let apart = Magail::new(&scenario, &demos, config, 0).unwrap();
        for (k, rows) in per_agent.iter().enumerate() {
            assert_eq!(apart.expert_pool(k), rows.as_slice());
        }
    }
}
