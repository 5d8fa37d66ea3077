//! The PPO update: advantages and returns by GAE on the last rollout, then the
//! actor (clipped surrogate with an entropy bonus) and the critic (clipped Huber
//! value loss) trained on two threads at once over the epochs' mini-batches.

use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor};
use serde::Serialize;
use swarm_sim::Rng;

use super::rollout::{critic_rows, shares_state};
use super::{Mappo, MappoConfig, Rollout, clip_global_norm, clipped_surrogate_loss, value_loss};
use crate::LearnError;
use crate::advantage::{gae, standardise};
use crate::nets::Mlp;
use crate::tensors::{gather_rows, indices, matrix, scalar, vector};

/// What one update did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct UpdateStats {
    /// Mean surrogate policy loss over the epochs.
    pub policy_loss: f32,
    /// Mean value loss over the epochs.
    pub value_loss: f32,
    /// Mean policy entropy, nats.
    pub entropy: f32,
    /// Mean of the rewards the update was given (per agent per step).
    pub mean_reward: f32,
}

impl Mappo {
    /// One PPO update on the last rollout with `rewards[t][lane]` (the true rewards
    /// for an expert, discriminator rewards for MA-GAIL).
    pub fn update(&mut self, rewards: &[f32]) -> Result<UpdateStats, LearnError> {
        let (steps, lanes) = (self.rollout.steps, self.rollout.lanes);
        check_rewards(rewards, steps, lanes)?;
        let cfg = self.config.clone();
        let (adv, returns) = self.advantages_and_returns(rewards, &cfg);
        let batch = steps * lanes;
        let mut shuffle = Rng::stream(self.seed ^ 0x5EED, self.updates);
        let minibatches =
            minibatch_indices(batch, cfg.num_mini_batches, cfg.ppo_epochs, &mut shuffle);
        let ((policy_loss, entropy), value_loss) =
            self.train_networks(&adv, &returns, &minibatches, &cfg)?;
        self.updates += 1;
        Ok(UpdateStats {
            policy_loss,
            value_loss,
            entropy,
            mean_reward: rewards.iter().sum::<f32>() / rewards.len().max(1) as f32,
        })
    }

    /// GAE advantages and value targets of the last rollout under `rewards`:
    /// the critic's values denormalised, the value normaliser updated with the
    /// returns and the returns normalised (with `value_norm`), the advantages
    /// standardised (with `advantage_norm`).
    fn advantages_and_returns(
        &mut self,
        rewards: &[f32],
        cfg: &MappoConfig,
    ) -> (Vec<f32>, Vec<f32>) {
        let mut denorm = self.rollout.values.clone();
        if cfg.value_norm {
            self.value_norm.denormalise(&mut denorm);
        }
        let (mut adv, mut returns) = gae(
            rewards,
            &denorm,
            self.rollout.lanes,
            cfg.gamma as f32,
            cfg.gae_lambda as f32,
        );
        if cfg.value_norm {
            self.value_norm.update(&returns);
            self.value_norm.normalise(&mut returns);
        }
        if cfg.advantage_norm {
            standardise(&mut adv);
        }
        (adv, returns)
    }

    /// Trains the actor (on a thread of its own) and the critic at once on
    /// `minibatches`; returns the actor's mean policy loss and entropy, and the
    /// critic's mean value loss.
    fn train_networks(
        &mut self,
        adv: &[f32],
        returns: &[f32],
        minibatches: &[Vec<Vec<usize>>],
        cfg: &MappoConfig,
    ) -> Result<((f32, f32), f32), LearnError> {
        let device = self.device.clone();
        let dims = CriticDims {
            state: self.state_dim,
            obs: self.obs_dim,
            agents: self.n_agents,
        };
        let od = self.obs_dim;
        let rollout = &self.rollout;
        let (actor, actor_optim) = (&mut self.actor, &mut self.actor_optim);
        let (critic, critic_optim) = (&mut self.critic, &mut self.critic_optim);
        let (actor_result, critic_result) = std::thread::scope(|scope| {
            let actor_job = scope.spawn(|| {
                let epochs = Epochs {
                    rollout,
                    minibatches,
                    cfg,
                    device: &device,
                };
                train_actor(actor, actor_optim, &epochs, adv, od)
            });
            let epochs = Epochs {
                rollout,
                minibatches,
                cfg,
                device: &device,
            };
            let critic_out = train_critic(critic, critic_optim, &epochs, returns, dims);
            let actor_out = actor_job.join().unwrap_or_else(|_| {
                Err(LearnError::Backend(
                    "the actor update thread panicked".into(),
                ))
            });
            (actor_out, critic_out)
        });
        let actor_losses = actor_result?;
        let value_loss = critic_result?;
        Ok((actor_losses, value_loss))
    }
}

/// Refuses rewards that do not fit a rollout of `steps x lanes` or are not finite.
fn check_rewards(rewards: &[f32], steps: usize, lanes: usize) -> Result<(), LearnError> {
    if rewards.len() != steps * lanes {
        return Err(LearnError::Shape(format!(
            "{} rewards for a rollout of {steps} steps x {lanes} agents",
            rewards.len()
        )));
    }
    if let Some(i) = rewards.iter().position(|v| !v.is_finite()) {
        return Err(LearnError::Shape(format!("reward {i} is {}", rewards[i])));
    }
    Ok(())
}

/// `epochs` passes, each a shuffled split of `0..batch` into `parts` mini-batches.
/// With one mini-batch the order is left as is (the loss is a mean).
pub(super) fn minibatch_indices(
    batch: usize,
    parts: usize,
    epochs: usize,
    rng: &mut Rng,
) -> Vec<Vec<Vec<usize>>> {
    (0..epochs)
        .map(|_| {
            let mut order: Vec<usize> = (0..batch).collect();
            if parts > 1 {
                for i in (1..batch).rev() {
                    let j = rng.below(i as u32 + 1) as usize;
                    order.swap(i, j);
                }
            }
            let size = batch.div_ceil(parts);
            order.chunks(size.max(1)).map(<[usize]>::to_vec).collect()
        })
        .collect()
}

/// What both networks' epochs go over: the rollout, its mini-batches (row
/// indices per epoch), the settings and the device.
struct Epochs<'a> {
    rollout: &'a Rollout,
    minibatches: &'a [Vec<Vec<usize>>],
    cfg: &'a MappoConfig,
    device: &'a Device,
}

/// PPO's actor epochs: the clipped surrogate with the entropy bonus on each
/// mini-batch, advantages `adv`, observations `od` wide; returns the mean
/// policy loss and the mean entropy.
fn train_actor(
    actor: &mut Mlp,
    optim: &mut ModuleOptimizer,
    epochs: &Epochs<'_>,
    adv: &[f32],
    od: usize,
) -> Result<(f32, f32), LearnError> {
    let Epochs {
        rollout: r,
        minibatches,
        cfg,
        device,
    } = *epochs;
    let (mut loss_sum, mut entropy_sum, mut count) = (0.0f32, 0.0f32, 0usize);
    let single = minibatches.first().is_some_and(|e| e.len() == 1);
    // With a single mini-batch every epoch sees the same tensors: upload them once.
    let mut cached = None;
    for epoch in minibatches {
        for rows in epoch {
            let (obs, act, old, a) = match (&cached, single) {
                (Some(c), true) => Clone::clone(c),
                _ => {
                    let t = (
                        matrix(gather_rows(&r.obs, od, rows), rows.len(), od, device),
                        indices(
                            &rows.iter().map(|&i| r.actions[i]).collect::<Vec<_>>(),
                            device,
                        ),
                        vector(rows.iter().map(|&i| r.log_probs[i]).collect(), device),
                        vector(rows.iter().map(|&i| adv[i]).collect(), device),
                    );
                    if single {
                        cached = Some(t.clone());
                    }
                    t
                }
            };
            let logp_all = log_softmax(actor.forward(obs), 1);
            let entropy = (logp_all.clone().exp() * logp_all.clone())
                .sum_dim(1)
                .mean()
                .neg();
            let logp: Tensor<1> = logp_all.gather(1, act).squeeze_dim::<1>(1);
            let policy_loss = clipped_surrogate_loss(logp, old, a, cfg.clip as f32);
            let loss = policy_loss.clone() - entropy.clone().mul_scalar(cfg.entropy_coef as f32);
            loss_sum += scalar(policy_loss)?;
            entropy_sum += scalar(entropy)?;
            count += 1;
            let mut grads = GradientsParams::from_grads(loss.backward(), actor);
            clip_global_norm(actor, &mut grads, cfg.max_grad_norm as f32);
            *actor = optim.step(cfg.actor_lr, actor.clone(), grads);
        }
    }
    Ok((
        loss_sum / count.max(1) as f32,
        entropy_sum / count.max(1) as f32,
    ))
}

/// The critic's input: the global state (one per environment and step) then
/// the agent's observation.
#[derive(Debug, Clone, Copy)]
struct CriticDims {
    state: usize,
    obs: usize,
    agents: usize,
}

/// The critic's epochs: the value loss against `returns` on each mini-batch;
/// returns the mean loss.
fn train_critic(
    critic: &mut Mlp,
    optim: &mut ModuleOptimizer,
    epochs: &Epochs<'_>,
    returns: &[f32],
    dims: CriticDims,
) -> Result<f32, LearnError> {
    let Epochs {
        rollout: r,
        minibatches,
        cfg,
        device,
    } = *epochs;
    let (mut loss_sum, mut count) = (0.0f32, 0usize);
    let (sd, od, n) = (dims.state, dims.obs, dims.agents);
    // One mini-batch is the whole rollout: in rollout order, each state is
    // multiplied once for its `n` agents ([`Mlp::forward_shared`]); small swarms
    // join each agent's rows, uploaded once for every epoch.
    let single = minibatches.first().is_some_and(|e| e.len() == 1);
    let whole = (single && shares_state(n)).then(|| {
        (
            matrix(r.states.clone(), r.states.len() / sd.max(1), sd, device),
            matrix(r.obs.clone(), r.obs.len() / od.max(1), od, device),
            vector(r.values.clone(), device),
            vector(returns.to_vec(), device),
        )
    });
    let mut cached = None;
    for epoch in minibatches {
        for rows in epoch {
            let (v, v_old, target) = match (&whole, &cached) {
                (Some((states, obs, v_old, target)), _) => (
                    critic.forward_shared(states.clone(), obs.clone(), n),
                    v_old.clone(),
                    target.clone(),
                ),
                (None, Some((input, v_old, target))) if single => (
                    critic.forward(Tensor::clone(input)),
                    Tensor::clone(v_old),
                    Tensor::clone(target),
                ),
                (None, _) => {
                    let input = matrix(
                        critic_rows(&r.states, &r.obs, sd, od, n, rows),
                        rows.len(),
                        sd + od,
                        device,
                    );
                    let v_old = vector(rows.iter().map(|&i| r.values[i]).collect(), device);
                    let target = vector(rows.iter().map(|&i| returns[i]).collect(), device);
                    if single {
                        cached = Some((input.clone(), v_old.clone(), target.clone()));
                    }
                    (critic.forward(input), v_old, target)
                }
            };
            let v: Tensor<1> = v.squeeze_dim::<1>(1);
            let clip = cfg.clipped_value_loss.then_some(cfg.clip as f32);
            let loss = value_loss(v, v_old, target, clip, cfg.huber_delta as f32)
                .mul_scalar(cfg.value_loss_coef as f32);
            loss_sum += scalar(loss.clone())?;
            count += 1;
            let mut grads = GradientsParams::from_grads(loss.backward(), critic);
            clip_global_norm(critic, &mut grads, cfg.max_grad_norm as f32);
            *critic = optim.step(cfg.critic_lr, critic.clone(), grads);
        }
    }
    Ok(loss_sum / count.max(1) as f32)
}
