//! Rollouts: the buffer of one batch of episodes, collected with the current
//! policy in one [`VecEnv`](swarm_sim::VecEnv), one batched forward of the actor
//! and the critic per step, and the actions sampled (or taken greedily) from the
//! actor's logits.

use burn::module::Module;
use swarm_sim::episode::{init_stream, policy_stream};
use swarm_sim::{N_ACTIONS, Rng};

use super::Mappo;
use crate::LearnError;
use crate::backend::inference_device;
use crate::tensors::{matrix, values};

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

impl Mappo {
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
}

/// Swarms from this size on feed the critic's global state once per environment
/// ([`Mlp::forward_shared`](crate::nets::Mlp::forward_shared)); below it, the two extra tensor operations cost
/// more than the multiplications they save (7% of PS-MAPPO's throughput at 3
/// agents, measured with `bench train`), and each agent's row is joined as in
/// MAPPO's code.
pub const SHARED_STATE_MIN_AGENTS: usize = 4;

/// Whether a swarm of `agents` feeds the critic's global state once per
/// environment ([`SHARED_STATE_MIN_AGENTS`]).
pub(super) fn shares_state(agents: usize) -> bool {
    agents >= SHARED_STATE_MIN_AGENTS
}

/// Critic input rows `[state, observation]` for agent-steps `rows`: the state
/// of row `i` is `states[i / n]` (every agent of an environment's step shares it).
pub(super) fn critic_rows(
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
