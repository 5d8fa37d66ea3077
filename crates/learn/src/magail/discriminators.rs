//! MA-GAIL's discriminators `D_1..D_n`: grouped networks trained on threads of
//! their own, the binary cross-entropy loss on their logits, and the rewards
//! they give the learners (`log D - log(1 - D)`, the logit).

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

/// Threads the discriminators train on: the heads are split into this many
/// blocks (two, for the two cores this project targets). Heads share nothing,
/// so the split changes the wall time, never the results.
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

/// The discriminators: `n` heads (one with `shared_discriminator`) in
/// [`DISC_WORKERS`] blocks, each trained on a thread of its own.
pub(super) struct Discriminators {
    pub(super) blocks: Vec<Block>,
}

impl Discriminators {
    /// `heads` heads of `sizes`, drawn from `rng` in head order (as `heads`
    /// separate networks made one after another would be).
    pub(super) fn new(
        heads: usize,
        sizes: &[usize],
        rng: &mut Rng,
        device: &burn::tensor::Device,
    ) -> Self {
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
        let inputs = rollout_inputs(r, self.config.transitions, self.config.inputs);
        self.rewards_on(r.steps, r.lanes, &inputs)
    }

    pub(super) fn rewards_on(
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

    /// Trains every discriminator on mini-batches of its expert and learner
    /// rows, one thread per block; returns the accuracy on the last batch (NaN
    /// while a pool is empty).
    pub(super) fn train_discriminators(&mut self) -> Result<f64, LearnError> {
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
                        let rows = BlockRows {
                            batches: &batches[mine.clone()],
                            expert: &expert[mine.clone()],
                            learner: &learner[mine],
                        };
                        let schedule = Schedule {
                            fd,
                            half,
                            steps,
                            lr,
                        };
                        scope.spawn(move || train_block(block, rows, schedule))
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
        self.keep_learner_buffer();
        self.disc_updates += 1;
        Ok(accuracy)
    }
}
