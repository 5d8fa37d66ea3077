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

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::store::ModuleRecord;
use burn::tensor::activation::log_softmax;
use burn::tensor::{Bytes, Device, Tensor};
use serde::{Deserialize, Serialize};
use swarm_sim::episode::{init_stream, policy_stream};
use swarm_sim::{N_ACTIONS, Rng, Scenario, VecEnv};

use crate::LearnError;
use crate::advantage::{ValueNorm, gae, standardise};
use crate::backend::{inference_device, training_device};
use crate::nets::Mlp;
use crate::tensors::{indices, matrix, scalar, values, vector};

/// PS-MAPPO settings. Every field has the MAPPO paper's default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MappoConfig {
    /// Episodes rolled out side by side per update.
    pub n_envs: usize,
    /// Actor learning rate (Adam).
    pub actor_lr: f64,
    /// Critic learning rate (Adam).
    pub critic_lr: f64,
    /// Adam's epsilon.
    pub adam_eps: f64,
    /// PPO epochs per update.
    pub ppo_epochs: usize,
    /// Mini-batches per epoch.
    pub num_mini_batches: usize,
    /// PPO clip range.
    pub clip: f64,
    /// Discount.
    pub gamma: f64,
    /// GAE lambda.
    pub gae_lambda: f64,
    /// Entropy bonus coefficient.
    pub entropy_coef: f64,
    /// Value-loss coefficient.
    pub value_loss_coef: f64,
    /// Huber delta of the value loss.
    pub huber_delta: f64,
    /// Clip the value update like the policy (MAPPO's `use_clipped_value_loss`).
    pub clipped_value_loss: bool,
    /// Global gradient-norm limit (each network separately).
    pub max_grad_norm: f64,
    /// Normalise value targets with running statistics (MAPPO's ValueNorm).
    pub value_norm: bool,
    /// Standardise advantages over each update's batch.
    pub advantage_norm: bool,
    /// Hidden units per layer (two hidden layers).
    pub hidden: usize,
    /// Gain of the actor's output layer at initialisation.
    pub actor_output_gain: f64,
}

impl Default for MappoConfig {
    fn default() -> Self {
        Self {
            n_envs: 32,
            actor_lr: 5e-4,
            critic_lr: 5e-4,
            adam_eps: 1e-5,
            ppo_epochs: 15,
            num_mini_batches: 1,
            clip: 0.2,
            gamma: 0.99,
            gae_lambda: 0.95,
            entropy_coef: 0.01,
            value_loss_coef: 1.0,
            huber_delta: 10.0,
            clipped_value_loss: true,
            max_grad_norm: 10.0,
            value_norm: true,
            advantage_norm: true,
            hidden: 64,
            actor_output_gain: 0.01,
        }
    }
}

impl MappoConfig {
    /// Checks the settings; the error names the field.
    pub fn validate(&self) -> Result<(), LearnError> {
        let bad = |field: &str, problem: String| {
            Err(LearnError::Config {
                field: field.into(),
                problem,
            })
        };
        if self.n_envs == 0 {
            return bad("n_envs", "must be at least 1".into());
        }
        if self.ppo_epochs == 0 {
            return bad("ppo_epochs", "must be at least 1".into());
        }
        if self.num_mini_batches == 0 {
            return bad("num_mini_batches", "must be at least 1".into());
        }
        if self.hidden == 0 {
            return bad("hidden", "must be at least 1".into());
        }
        for (field, v) in [("actor_lr", self.actor_lr), ("critic_lr", self.critic_lr)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("{v}; must be > 0"));
            }
        }
        for (field, v, lo, hi) in [
            ("gamma", self.gamma, 0.0, 1.0),
            ("gae_lambda", self.gae_lambda, 0.0, 1.0),
            ("clip", self.clip, 0.0, 10.0),
        ] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return bad(field, format!("{v}; must be in [{lo}, {hi}]"));
            }
        }
        Ok(())
    }
}

/// One rollout: `steps` steps of `lanes = n_envs * n_agents` agents, step-major.
#[derive(Debug, Clone, Default)]
pub struct Rollout {
    /// Steps per episode.
    pub steps: usize,
    /// Environments x agents.
    pub lanes: usize,
    /// Observations before each step, `[t][lane][obs_dim]`.
    pub obs: Vec<f32>,
    /// The global state before each step, `[t][env][state_dim]`: with an
    /// agent's observation, its critic's input (kept once per environment, not
    /// once per agent: at 100 agents that is 100 times less).
    pub states: Vec<f32>,
    /// Cohesion features after each step, `[t][lane][feature_dim]` (what a
    /// state-only discriminator scores for that step's reward).
    pub features: Vec<f32>,
    /// Cohesion features at the episodes' starts, `[lane][feature_dim]`.
    pub initial_features: Vec<f32>,
    /// Observations after the last step, `[lane][obs_dim]`.
    pub final_obs: Vec<f32>,
    /// Actions taken, `[t][lane]`.
    pub actions: Vec<u8>,
    /// Log-probabilities of the actions under the rollout policy.
    pub log_probs: Vec<f32>,
    /// Critic outputs (normalised when value normalisation is on).
    pub values: Vec<f32>,
    /// The scenario's true rewards, `[t][lane]`.
    pub true_rewards: Vec<f32>,
    /// True episode return of each environment.
    pub episode_returns: Vec<f32>,
}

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

    /// Rolls out `n_envs` episodes with the current policy (sampling actions).
    pub fn collect(&mut self) -> Result<&Rollout, LearnError> {
        let inference = inference_device();
        let actor = self.actor.valid();
        let critic = self.critic.valid();
        let (n, od, sd) = (self.n_agents, self.obs_dim, self.state_dim);
        let envs = self.config.n_envs;
        let lanes = envs * n;
        let steps = self.env.episode_steps() as usize;
        let first = self.episodes as usize;
        let mut init: Vec<Rng> = (first..first + envs)
            .map(|k| init_stream(self.seed, k))
            .collect();
        let mut rngs: Vec<Rng> = (first..first + envs)
            .map(|k| policy_stream(self.seed, k))
            .collect();
        self.env.reset_random(&mut init);

        let r = &mut self.rollout;
        r.steps = steps;
        r.lanes = lanes;
        r.initial_features.clear();
        r.initial_features.extend_from_slice(self.env.features());
        for v in [
            &mut r.obs,
            &mut r.states,
            &mut r.features,
            &mut r.log_probs,
            &mut r.values,
            &mut r.true_rewards,
        ] {
            v.clear();
        }
        r.actions.clear();
        let mut actions = vec![0u8; lanes];
        for _ in 0..steps {
            let obs = self.env.observations();
            let states = self.env.states();
            let logits = values(actor.forward(matrix(obs.to_vec(), lanes, od, &inference)))?;
            let v = if shares_state(n) {
                values(critic.forward_shared(
                    matrix(states.to_vec(), envs, sd, &inference),
                    matrix(obs.to_vec(), lanes, od, &inference),
                    n,
                ))?
            } else {
                let rows: Vec<usize> = (0..lanes).collect();
                values(critic.forward(matrix(
                    critic_rows(states, obs, sd, od, n, &rows),
                    lanes,
                    sd + od,
                    &inference,
                )))?
            };
            r.obs.extend_from_slice(obs);
            r.states.extend_from_slice(states);
            r.values.extend_from_slice(&v);
            for lane in 0..lanes {
                let row = &logits[lane * N_ACTIONS..(lane + 1) * N_ACTIONS];
                let (action, log_p) = sample(row, &mut rngs[lane / n]);
                actions[lane] = action;
                r.log_probs.push(log_p);
            }
            r.actions.extend_from_slice(&actions);
            self.env.step(&actions)?;
            r.features.extend_from_slice(self.env.features());
            r.true_rewards.extend_from_slice(self.env.rewards());
        }
        r.final_obs.clear();
        r.final_obs.extend_from_slice(self.env.observations());
        r.episode_returns = (0..envs).map(|e| self.env.episode_return(e)).collect();
        self.episodes += envs as u64;
        Ok(&self.rollout)
    }

    /// One PPO update on the last rollout with `rewards[t][lane]` (the true rewards
    /// for an expert, discriminator rewards for MA-GAIL).
    pub fn update(&mut self, rewards: &[f32]) -> Result<UpdateStats, LearnError> {
        let r = &self.rollout;
        let (steps, lanes) = (r.steps, r.lanes);
        if rewards.len() != steps * lanes {
            return Err(LearnError::Shape(format!(
                "{} rewards for a rollout of {steps} steps x {lanes} agents",
                rewards.len()
            )));
        }
        if let Some(i) = rewards.iter().position(|v| !v.is_finite()) {
            return Err(LearnError::Shape(format!("reward {i} is {}", rewards[i])));
        }
        let cfg = self.config.clone();
        let mut denorm = r.values.clone();
        if cfg.value_norm {
            self.value_norm.denormalise(&mut denorm);
        }
        let (mut adv, mut returns) = gae(
            rewards,
            &denorm,
            lanes,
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
        let batch = steps * lanes;
        let mut shuffle = Rng::stream(self.seed ^ 0x5EED, self.updates);
        let minibatches =
            minibatch_indices(batch, cfg.num_mini_batches, cfg.ppo_epochs, &mut shuffle);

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
                train_actor(
                    actor,
                    actor_optim,
                    rollout,
                    &adv,
                    &minibatches,
                    od,
                    &cfg,
                    &device,
                )
            });
            let critic_out = train_critic(
                critic,
                critic_optim,
                rollout,
                &returns,
                &minibatches,
                dims,
                &cfg,
                &device,
            );
            let actor_out = actor_job.join().unwrap_or_else(|_| {
                Err(LearnError::Backend(
                    "the actor update thread panicked".into(),
                ))
            });
            (actor_out, critic_out)
        });
        let (policy_loss, entropy) = actor_result?;
        let value_loss = critic_result?;
        self.updates += 1;
        Ok(UpdateStats {
            policy_loss,
            value_loss,
            entropy,
            mean_reward: rewards.iter().sum::<f32>() / rewards.len().max(1) as f32,
        })
    }
}

/// `epochs` passes, each a shuffled split of `0..batch` into `parts` mini-batches.
/// With one mini-batch the order is left as is (the loss is a mean).
fn minibatch_indices(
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

fn gather_rows(data: &[f32], dim: usize, rows: &[usize]) -> Vec<f32> {
    let mut out = Vec::with_capacity(rows.len() * dim);
    for &r in rows {
        out.extend_from_slice(&data[r * dim..(r + 1) * dim]);
    }
    out
}

#[allow(clippy::too_many_arguments)]
fn train_actor(
    actor: &mut Mlp,
    optim: &mut ModuleOptimizer,
    r: &Rollout,
    adv: &[f32],
    minibatches: &[Vec<Vec<usize>>],
    od: usize,
    cfg: &MappoConfig,
    device: &Device,
) -> Result<(f32, f32), LearnError> {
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

/// Swarms from this size on feed the critic's global state once per environment
/// ([`Mlp::forward_shared`]); below it, the two extra tensor operations cost
/// more than the multiplications they save (7% of PS-MAPPO's throughput at 3
/// agents, measured with `bench train`), and each agent's row is joined as in
/// MAPPO's code.
pub const SHARED_STATE_MIN_AGENTS: usize = 4;

fn shares_state(agents: usize) -> bool {
    agents >= SHARED_STATE_MIN_AGENTS
}

/// Critic input rows `[state, observation]` for agent-steps `rows`: the state
/// of row `i` is `states[i / n]` (every agent of an environment's step shares it).
fn critic_rows(
    states: &[f32],
    obs: &[f32],
    sd: usize,
    od: usize,
    n: usize,
    rows: &[usize],
) -> Vec<f32> {
    let mut input = Vec::with_capacity(rows.len() * (sd + od));
    for &i in rows {
        let state = i / n;
        input.extend_from_slice(&states[state * sd..(state + 1) * sd]);
        input.extend_from_slice(&obs[i * od..(i + 1) * od]);
    }
    input
}

/// The critic's input: the global state (one per environment and step) then
/// the agent's observation.
#[derive(Debug, Clone, Copy)]
struct CriticDims {
    state: usize,
    obs: usize,
    agents: usize,
}

#[allow(clippy::too_many_arguments)]
fn train_critic(
    critic: &mut Mlp,
    optim: &mut ModuleOptimizer,
    r: &Rollout,
    returns: &[f32],
    minibatches: &[Vec<Vec<usize>>],
    dims: CriticDims,
    cfg: &MappoConfig,
    device: &Device,
) -> Result<f32, LearnError> {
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

/// PPO's clipped surrogate objective, negated for minimisation (Schulman et al.
/// 2017, eq. 7): `-mean(min(r A, clip(r, 1 - c, 1 + c) A))` with
/// `r = exp(logp - old_logp)`.
pub fn clipped_surrogate_loss(
    logp: Tensor<1>,
    old_logp: Tensor<1>,
    advantages: Tensor<1>,
    clip: f32,
) -> Tensor<1> {
    let ratio = (logp - old_logp).exp();
    let surr1 = ratio.clone() * advantages.clone();
    let surr2 = ratio.clamp(1.0 - clip, 1.0 + clip) * advantages;
    surr1.min_pair(surr2).mean().neg()
}

/// MAPPO's value loss: the mean Huber error of `values` against `targets`; with
/// `clip`, the larger of that and the error of `old + clamp(values - old, +-clip)`
/// (value clipping, as in their `use_clipped_value_loss`).
pub fn value_loss(
    values: Tensor<1>,
    old: Tensor<1>,
    targets: Tensor<1>,
    clip: Option<f32>,
    delta: f32,
) -> Tensor<1> {
    match clip {
        Some(c) => {
            let clipped = old.clone() + (values.clone() - old).clamp(-c, c);
            huber(targets.clone() - clipped, delta)
                .max_pair(huber(targets - values, delta))
                .mean()
        }
        None => huber(targets - values, delta).mean(),
    }
}

/// Elementwise Huber loss of errors `e`: `e^2 / 2` within `delta`, linear beyond.
pub fn huber(e: Tensor<1>, delta: f32) -> Tensor<1> {
    let a = e.abs();
    let quad = a.clone().clamp_max(delta);
    let lin = a - quad.clone();
    quad.clone() * quad * 0.5 + lin * delta
}

/// Samples an action from `logits` and returns it with its log-probability.
pub fn sample(logits: &[f32], rng: &mut Rng) -> (u8, f32) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut probs = [0.0f32; N_ACTIONS];
    let mut total = 0.0;
    for (p, &l) in probs.iter_mut().zip(logits) {
        *p = (l - max).exp();
        total += *p;
    }
    let u = rng.unit_f32() * total;
    let mut acc = 0.0;
    let mut chosen = N_ACTIONS - 1;
    for (k, p) in probs.iter().enumerate() {
        acc += p;
        if u < acc {
            chosen = k;
            break;
        }
    }
    (
        chosen as u8,
        (probs[chosen] / total).max(f32::MIN_POSITIVE).ln(),
    )
}

/// The most likely action of `logits` (ties to the lowest index).
pub fn greedy(logits: &[f32]) -> u8 {
    let mut best = 0;
    for (k, &l) in logits.iter().enumerate() {
        if l > logits[best] {
            best = k;
        }
    }
    best as u8
}

/// Scales all gradients of `module` so that their global L2 norm is at most
/// `max_norm` (PyTorch's `clip_grad_norm_`; burn's own clipping is per tensor).
/// Returns the norm before clipping.
pub fn clip_global_norm<M: Module>(module: &M, grads: &mut GradientsParams, max_norm: f32) -> f32 {
    struct Norm<'a> {
        grads: &'a GradientsParams,
        sq: f32,
    }
    impl ModuleVisitor for Norm<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.get::<D>(param.id) {
                let s: f32 = g.powi_scalar(2).sum().into_scalar();
                self.sq += s;
            }
        }
    }
    struct Scale<'a> {
        grads: &'a mut GradientsParams,
        factor: f32,
    }
    impl ModuleVisitor for Scale<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.remove::<D>(param.id) {
                self.grads.register(param.id, g.mul_scalar(self.factor));
            }
        }
    }
    let mut norm = Norm { grads, sq: 0.0 };
    module.visit(&mut norm);
    let total = norm.sq.sqrt();
    if total.is_finite() && total > max_norm {
        let mut scale = Scale {
            grads,
            factor: max_norm / (total + 1e-6),
        };
        module.visit(&mut scale);
    }
    total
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

pub(crate) fn optim_bytes(optim: &ModuleOptimizer) -> Result<Vec<u8>, LearnError> {
    optim
        .clone()
        .into_bytes()
        .map(|b| b.to_vec())
        .map_err(|e| LearnError::Backend(format!("serialising an optimizer: {e:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensors::vector;

    #[test]
    fn huber_is_quadratic_then_linear() {
        let device = inference_device();
        let e = vector(vec![0.5, -2.0, 30.0], &device);
        let l = values(huber(e, 10.0)).unwrap();
        assert_eq!(l, vec![0.125, 2.0, 50.0 + 10.0 * 20.0]);
    }

    #[test]
    fn clipped_surrogate_on_known_inputs() {
        // Ratios 1.5 (A = 2: clipped to 1.2 -> 2.4), 0.5 (A = -1: the pessimistic
        // bound is the clipped 0.8 -> -0.8) and 1.1 (A = 1: inside -> 1.1).
        let device = inference_device();
        let old = vector(vec![0.0; 3], &device);
        let logp = vector(vec![1.5f32.ln(), 0.5f32.ln(), 1.1f32.ln()], &device);
        let adv = vector(vec![2.0, -1.0, 1.0], &device);
        let loss = scalar(clipped_surrogate_loss(logp, old, adv, 0.2)).unwrap();
        assert!((loss - -(2.4 - 0.8 + 1.1) / 3.0).abs() < 1e-5, "{loss}");
    }

    #[test]
    fn value_loss_on_known_inputs() {
        let device = inference_device();
        // value 3 from old 1 with clip 0.2: clipped value 1.2; target 0.
        let v = vector(vec![3.0], &device);
        let old = vector(vec![1.0], &device);
        let target = vector(vec![0.0], &device);
        let unclipped = scalar(value_loss(
            v.clone(),
            old.clone(),
            target.clone(),
            None,
            10.0,
        ))
        .unwrap();
        assert!((unclipped - 4.5).abs() < 1e-6);
        // max(huber(0 - 1.2), huber(0 - 3)) = 4.5
        let clipped = scalar(value_loss(v, old.clone(), target.clone(), Some(0.2), 10.0)).unwrap();
        assert!((clipped - 4.5).abs() < 1e-6);
        // value 0.1 from old 1: clipped to 0.8, error 0.8 beats 0.1.
        let v = vector(vec![0.1], &device);
        let clipped = scalar(value_loss(v, old, target, Some(0.2), 10.0)).unwrap();
        assert!((clipped - 0.32).abs() < 1e-6, "{clipped}");
    }

    #[test]
    fn sampling_follows_the_softmax() {
        let mut rng = Rng::new(9);
        let logits = [0.0, (2.0f32).ln(), f32::NEG_INFINITY, 0.0, 0.0];
        let mut counts = [0usize; 5];
        for _ in 0..50_000 {
            let (a, lp) = sample(&logits, &mut rng);
            counts[a as usize] += 1;
            let want = [0.2f32, 0.4, 0.0, 0.2, 0.2][a as usize];
            assert!((lp.exp() - want).abs() < 1e-5);
        }
        assert_eq!(counts[2], 0);
        assert!(
            (counts[1] as f32 / 50_000.0 - 0.4).abs() < 0.01,
            "{counts:?}"
        );
        assert_eq!(greedy(&logits), 1);
    }

    #[test]
    fn global_norm_clipping_scales_every_gradient() {
        let device = training_device();
        let mut rng = Rng::new(2);
        let net = Mlp::new(&[4, 8, 3], 1.0, &mut rng, &device);
        let x = matrix(vec![100.0; 8], 2, 4, &device);
        let loss = net.forward(x).sum();
        let mut grads = GradientsParams::from_grads(loss.backward(), &net);
        let before = clip_global_norm(&net, &mut grads, 1.0);
        assert!(before > 1.0, "{before}");
        let after = clip_global_norm(&net, &mut grads, f32::INFINITY);
        assert!((after - 1.0).abs() < 1e-3, "{after}");
    }

    #[test]
    fn minibatches_cover_the_batch_each_epoch() {
        let mut rng = Rng::new(4);
        let mb = minibatch_indices(10, 3, 2, &mut rng);
        assert_eq!(mb.len(), 2);
        for epoch in &mb {
            let mut all: Vec<usize> = epoch.iter().flatten().copied().collect();
            all.sort_unstable();
            assert_eq!(all, (0..10).collect::<Vec<_>>());
            assert_eq!(epoch.len(), 3);
        }
    }
}
