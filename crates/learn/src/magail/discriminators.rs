//! MA-GAIL's discriminators `D_1..D_n`: grouped networks trained on threads of
//! their own, the binary cross-entropy loss on their logits, and the rewards
//! they give the learners (`log D - log(1 - D)`, the logit), scored on the
//! same threads right after any training.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::Tensor;
use swarm_sim::Rng;

use super::Magail;
use super::inputs::rollout_inputs;
use crate::LearnError;
use crate::backend::{inference_device, training_device};
use crate::nets::GroupedMlp;
use crate::tensors::values;

/// Cores the discriminators are shared out for (two, the cores this project
/// targets): the heads are split into blocks of `heads / DISC_WORKERS` (at least
/// one), each block trained and scoring on a thread of its own. Heads share
/// nothing, so the split changes the wall time, never the results.
pub const DISC_WORKERS: usize = 2;

/// Discriminator heads `first..first + net.groups()`: one grouped network, so each
/// forward or backward pass is one batched matmul per layer for all of them, and
/// one Adam over their parameters (elementwise, so each head trains as it would
/// alone).
#[derive(Clone)]
pub(super) struct Block {
    pub(super) first: usize,
    pub(super) net: GroupedMlp,
    pub(super) optim: ModuleOptimizer,
}

/// The discriminators: `n` heads (one with `shared_discriminator`) in blocks
/// of [`block_size`], each trained on a thread of its own.
pub(super) struct Discriminators {
    pub(super) blocks: Vec<Block>,
}

/// Heads per block for `heads` heads: an even share of [`DISC_WORKERS`]
/// threads, rounded down. An even count makes [`DISC_WORKERS`] blocks; an odd
/// one a block more for the rest, so that 3 heads train as three blocks of one,
/// the three threads sharing the two cores, rather than as two heads on one
/// thread while the other idles for half the training.
pub(super) fn block_size(heads: usize) -> usize {
    (heads / DISC_WORKERS).max(1)
}

impl Discriminators {
    /// `heads` heads of `sizes` in blocks of [`block_size`], drawn from `rng` in
    /// head order (as `heads` separate networks made one after another would
    /// be).
    pub(super) fn new(
        heads: usize,
        sizes: &[usize],
        rng: &mut Rng,
        device: &burn::tensor::Device,
    ) -> Self {
        Self::in_blocks(heads, block_size(heads), sizes, rng, device)
    }

    /// As [`Discriminators::new`], in blocks of `per_block` heads (a checkpoint
    /// written with another split continues in its own).
    pub(super) fn in_blocks(
        heads: usize,
        per_block: usize,
        sizes: &[usize],
        rng: &mut Rng,
        device: &burn::tensor::Device,
    ) -> Self {
        let per_block = per_block.max(1);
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

    pub(super) fn heads(&self) -> usize {
        self.blocks.iter().map(|b| b.net.groups()).sum()
    }

    #[cfg(test)]
    pub(super) fn head(&self, k: usize) -> Result<crate::nets::Mlp, LearnError> {
        let block = self
            .blocks
            .iter()
            .find(|b| (b.first..b.first + b.net.groups()).contains(&k))
            .ok_or_else(|| LearnError::Shape(format!("no discriminator {k}")))?;
        block.net.head(k - block.first)
    }
}

/// One block's share of a training: its heads' mini-batches and row pools.
#[derive(Clone, Copy)]
struct BlockRows<'a> {
    batches: &'a [(Vec<u32>, Vec<u32>)],
    expert: &'a [&'a [f32]],
    learner: &'a [&'a [f32]],
}

/// How a discriminator training goes: rows `fd` wide, `half` expert and `half`
/// learner rows a step, `steps` Adam steps at learning rate `lr`.
#[derive(Clone, Copy)]
struct Schedule {
    fd: usize,
    half: usize,
    steps: usize,
    lr: f64,
}

/// One discriminator training of `block`: `steps` Adam steps on the mini-batches
/// `batches` (its heads', [`draw_batches`]) of rows from `expert` and `learner`
/// (its heads' pools). Returns how many of the last batch's rows it classified
/// correctly, and of how many.
fn train_block(
    block: &mut Block,
    rows: BlockRows<'_>,
    schedule: Schedule,
) -> Result<(usize, usize), LearnError> {
    let BlockRows {
        batches,
        expert,
        learner,
    } = rows;
    let Schedule {
        fd,
        half,
        steps,
        lr,
    } = schedule;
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
            last = classified(&values(e.clone())?, &values(l.clone())?);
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
pub(super) fn draw_batches(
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

/// How many of a batch's logits a discriminator got right (expert rows above
/// 0, learner rows at or below it), and of how many.
pub(crate) fn classified(expert_logits: &[f32], learner_logits: &[f32]) -> (usize, usize) {
    let correct = expert_logits.iter().filter(|&&x| x > 0.0).count()
        + learner_logits.iter().filter(|&&x| x <= 0.0).count();
    (correct, expert_logits.len() + learner_logits.len())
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

/// The GAIL reward for a discriminator output `d = P(expert)`:
/// `log d - log(1 - d)`, which is the logit that [`Magail::rewards`] returns.
pub fn gail_reward(d: f64) -> f64 {
    d.ln() - (1.0 - d).ln()
}

impl Magail {
    /// The rewards of the last rollout: `D_k`'s logit on agent `k`'s inputs.
    pub fn rewards(&self) -> Result<Vec<f32>, LearnError> {
        let r = self.generator.rollout();
        let inputs = rollout_inputs(
            r,
            self.config.transitions,
            self.config.inputs,
            self.memory_dim,
        );
        let scoring = self.scoring(r.steps, r.lanes, &inputs);
        let mut out = vec![0.0f32; r.steps * r.lanes];
        for block in &self.discriminators.blocks {
            let (slots, logits) = score_block(block, &scoring)?;
            scatter(&mut out, &slots, &logits);
        }
        Ok(out)
    }

    /// What scoring a rollout's `inputs` (`[t][lane][input]`) needs.
    fn scoring<'a>(&self, steps: usize, lanes: usize, inputs: &'a [f32]) -> Scoring<'a> {
        Scoring {
            inputs,
            steps,
            lanes,
            fd: self.input_dim,
            agents: self.n_agents,
            heads: self.discriminators.heads(),
        }
    }

    /// The discriminators' part of an iteration, one thread per block: with
    /// `train`, every discriminator trains on mini-batches of its expert and
    /// learner rows; then each scores its agents' rows of the rollout's `inputs`
    /// (`[t][lane][input]`, `steps x lanes` rows). Returns the accuracy on the
    /// last training batch (none without `train`; NaN while a pool is empty)
    /// and the rewards, `[t][lane]`.
    pub(super) fn train_and_reward(
        &mut self,
        train: bool,
        steps: usize,
        lanes: usize,
        inputs: &[f32],
    ) -> Result<(Option<f64>, Vec<f32>), LearnError> {
        let (fd, half) = (self.input_dim, (self.config.disc_batch / 2).max(1));
        let heads = self.discriminators.heads();
        let schedule = Schedule {
            fd,
            half,
            steps: self.config.disc_steps,
            lr: self.config.disc_lr,
        };
        // One shared discriminator sees every agent's learner rows.
        let everyone: Vec<f32>;
        let learner: Vec<&[f32]> = if heads == 1 && self.n_agents > 1 && train {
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
        // Every agent gathers rows at the same pace: all heads have rows or none.
        let batches = (train && pools.iter().all(|&(ne, nl)| ne > 0 && nl > 0))
            .then(|| draw_batches(&mut self.rng, &pools, schedule.steps, half));
        let scoring = self.scoring(steps, lanes, inputs);
        let jobs: Vec<BlockJob<'_>> = self
            .discriminators
            .blocks
            .iter()
            .map(|block| {
                let mine = block.first..block.first + block.net.groups();
                BlockJob {
                    training: batches.as_ref().map(|batches| {
                        let rows = BlockRows {
                            batches: &batches[mine.clone()],
                            expert: &expert[mine.clone()],
                            learner: &learner[mine],
                        };
                        (rows, schedule)
                    }),
                    scoring,
                }
            })
            .collect();
        let results = run_blocks(&mut self.discriminators.blocks, &jobs)?;
        let mut rewards = vec![0.0f32; steps * lanes];
        let (mut correct, mut total) = (0, 0);
        for (classified, slots, logits) in results {
            correct += classified.0;
            total += classified.1;
            scatter(&mut rewards, &slots, &logits);
        }
        if !train {
            return Ok((None, rewards));
        }
        let accuracy = if batches.is_some() {
            correct as f64 / total.max(1) as f64
        } else {
            f64::NAN
        };
        self.keep_learner_buffer();
        self.disc_updates += 1;
        Ok((Some(accuracy), rewards))
    }
}

/// A rollout's discriminator inputs and how they are laid out: `steps x lanes`
/// rows of `fd`, lane `l` being agent `l % agents`, scored by `heads` heads.
#[derive(Clone, Copy)]
struct Scoring<'a> {
    inputs: &'a [f32],
    steps: usize,
    lanes: usize,
    fd: usize,
    agents: usize,
    heads: usize,
}

/// What one block does in an iteration: train (when due), then score.
struct BlockJob<'a> {
    training: Option<(BlockRows<'a>, Schedule)>,
    scoring: Scoring<'a>,
}

/// A block's result: its last batch classified (correct, of how many), and
/// the rollout rows it scored with their logits.
type BlockResult = ((usize, usize), Vec<usize>, Vec<f32>);

/// Runs `jobs[b]` on `blocks[b]`, each block on a thread of its own (the last
/// on this one).
fn run_blocks(blocks: &mut [Block], jobs: &[BlockJob<'_>]) -> Result<Vec<BlockResult>, LearnError> {
    let run = |block: &mut Block, job: &BlockJob<'_>| -> Result<BlockResult, LearnError> {
        let classified = match job.training {
            Some((rows, schedule)) => train_block(block, rows, schedule)?,
            None => (0, 0),
        };
        let (slots, logits) = score_block(block, &job.scoring)?;
        Ok((classified, slots, logits))
    };
    let Some((last, others)) = blocks.split_last_mut() else {
        return Ok(Vec::new());
    };
    std::thread::scope(|scope| {
        let handles: Vec<_> = others
            .iter_mut()
            .zip(jobs)
            .map(|(block, job)| scope.spawn(move || run(block, job)))
            .collect();
        let mine = jobs
            .last()
            .ok_or_else(|| LearnError::Shape("no job for the last discriminator block".into()))
            .and_then(|job| run(last, job));
        let mut results = handles
            .into_iter()
            .map(|handle| {
                handle.join().unwrap_or_else(|_| {
                    Err(LearnError::Backend(
                        "a discriminator training thread panicked".into(),
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        results.push(mine?);
        Ok(results)
    })
}

/// `block`'s logits on its heads' agents' rows of a rollout, with the rows'
/// indices (`t * lanes + lane`): head `k` scores agent `k`'s rows (every
/// agent's with one head); lanes hold the agents in turn, so each head gets as
/// many rows.
fn score_block(block: &Block, s: &Scoring<'_>) -> Result<(Vec<usize>, Vec<f32>), LearnError> {
    let fd = s.fd;
    let groups = block.net.groups();
    let mut rows = Vec::with_capacity(s.inputs.len() / s.heads.max(1) * groups);
    let mut slots = Vec::with_capacity(s.steps * s.lanes / s.heads.max(1) * groups);
    for k in block.first..block.first + groups {
        // Agent `k`'s lanes are every `n`th from `k`; one head takes all.
        let (first, stride) = if s.heads == 1 { (0, 1) } else { (k, s.agents) };
        for t in 0..s.steps {
            for lane in (first..s.lanes).step_by(stride) {
                let i = t * s.lanes + lane;
                rows.extend_from_slice(&s.inputs[i * fd..(i + 1) * fd]);
                slots.push(i);
            }
        }
    }
    let net = block.net.valid();
    let logits = values(net.forward(grouped(rows, groups, fd, &inference_device())))?;
    Ok((slots, logits))
}

/// `out[slots[i]] = logits[i]`.
fn scatter(out: &mut [f32], slots: &[usize], logits: &[f32]) {
    for (&slot, &logit) in slots.iter().zip(logits) {
        out[slot] = logit;
    }
}
