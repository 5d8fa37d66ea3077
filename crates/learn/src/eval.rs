//! True-reward evaluation: a neural policy flying the control layer, and the
//! normalised score `(model - random) / (expert - random)`.

use swarm_sim::{Episode, Init, MemoryCue, N_ACTIONS, Policy, Rng, Scenario, VecEnv, run_episodes};

use crate::LearnError;
use crate::backend::inference_device;
use crate::mappo::{greedy, sample};
use crate::model::PolicyModel;
use crate::nets::Mlp;
use crate::tensors::{matrix, values};

/// Action logits of `actor` for `rows` observations of `dim`, `[row][action]`.
pub fn actor_logits(
    actor: &Mlp,
    observations: &[f32],
    rows: usize,
    dim: usize,
) -> Result<Vec<f32>, LearnError> {
    if observations.len() != rows * dim {
        return Err(LearnError::Shape(format!(
            "{} observation values for {rows} rows of {dim}",
            observations.len()
        )));
    }
    let x = matrix(observations.to_vec(), rows, dim, &inference_device());
    values(actor.forward(x))
}

/// Action logits of one shared actor or of one actor per agent (`actors[k]` for
/// the rows of agent `k`, rows being `[env][agent]`).
pub fn policy_logits(
    actors: &[Mlp],
    observations: &[f32],
    rows: usize,
    dim: usize,
) -> Result<Vec<f32>, LearnError> {
    match actors {
        [] => Err(LearnError::Shape(
            "a policy without an actor network".into(),
        )),
        [one] => actor_logits(one, observations, rows, dim),
        many => {
            let n = many.len();
            if !rows.is_multiple_of(n) || observations.len() != rows * dim {
                return Err(LearnError::Shape(format!(
                    "{} observation values for {rows} rows of {dim} and {n} agents",
                    observations.len()
                )));
            }
            let mut out = vec![0.0f32; rows * N_ACTIONS];
            for (agent, actor) in many.iter().enumerate() {
                let x: Vec<f32> = observations
                    .chunks_exact(dim)
                    .skip(agent)
                    .step_by(n)
                    .flatten()
                    .copied()
                    .collect();
                let logits = actor_logits(actor, &x, rows / n, dim)?;
                for (k, row) in logits.chunks_exact(N_ACTIONS).enumerate() {
                    let lane = k * n + agent;
                    out[lane * N_ACTIONS..(lane + 1) * N_ACTIONS].copy_from_slice(row);
                }
            }
            Ok(out)
        }
    }
}

/// An actor network (a [`PolicyModel`]'s, or a trainer's) as a control-layer
/// [`Policy`].
pub struct NeuralPolicy<'a> {
    actors: &'a [Mlp],
    obs_dim: usize,
    /// The memory cues the actor was trained to see, when they may differ from
    /// the environment's (a model flown in any copy of its world); none: the
    /// environment's observations as they are (a trainer's actor).
    memory: Option<Vec<MemoryCue>>,
    /// Observations with `memory`'s cues.
    seen: Vec<f32>,
    /// Sample actions instead of taking the most likely one.
    pub stochastic: bool,
    /// The first backend error met (a policy cannot return one mid-episode).
    pub error: Option<LearnError>,
}

impl<'a> NeuralPolicy<'a> {
    /// The greedy policy of `model`.
    pub fn greedy(model: &'a PolicyModel) -> Self {
        Self::of_model(model, false)
    }

    /// The policy as the model's card says it flies (`greedy` or `sample`).
    pub fn as_carded(model: &'a PolicyModel) -> Self {
        Self::of_model(model, samples(model))
    }

    /// `model`'s policy, sampling actions when `stochastic`.
    pub fn of_model(model: &'a PolicyModel, stochastic: bool) -> Self {
        Self {
            memory: Some(model.card.observation.memory.clone()),
            ..Self::of_actors(model.actors(), model.card.observation.dim, stochastic)
        }
    }

    /// An actor's policy on observations of `obs_dim`.
    pub fn of_actor(actor: &'a Mlp, obs_dim: usize, stochastic: bool) -> Self {
        Self::of_actors(std::slice::from_ref(actor), obs_dim, stochastic)
    }

    /// One shared actor, or one per agent.
    pub fn of_actors(actors: &'a [Mlp], obs_dim: usize, stochastic: bool) -> Self {
        Self {
            actors,
            obs_dim,
            memory: None,
            seen: Vec::new(),
            stochastic,
            error: None,
        }
    }
}

/// Whether `model`'s card says it flies with sampled actions.
fn samples(model: &PolicyModel) -> bool {
    model.card.action_selection == SAMPLE
}

/// Card value: take the most likely action.
pub const GREEDY: &str = "greedy";
/// Card value: sample actions from the policy.
pub const SAMPLE: &str = "sample";

impl Policy for NeuralPolicy<'_> {
    fn act(&mut self, env: &VecEnv, rngs: &mut [Rng], actions: &mut [u8]) {
        let rows = env.n_envs() * env.n_agents();
        let observations = match &self.memory {
            Some(cues) if cues.as_slice() != env.memory() => {
                env.observations_with(cues, &mut self.seen);
                &self.seen
            }
            _ => env.observations(),
        };
        match policy_logits(self.actors, observations, rows, self.obs_dim) {
            Ok(logits) => {
                for (lane, slot) in actions.iter_mut().enumerate() {
                    let row = &logits[lane * N_ACTIONS..(lane + 1) * N_ACTIONS];
                    *slot = if self.stochastic {
                        sample(row, &mut rngs[lane / env.n_agents()]).0
                    } else {
                        greedy(row)
                    };
                }
            }
            Err(e) => {
                actions.fill(0);
                self.error.get_or_insert(e);
            }
        }
    }
}

/// Episodes of `model` in `scenario` with sampled (`stochastic`) or greedy
/// actions; the card is checked against the scenario first.
pub fn evaluate_with(
    model: &PolicyModel,
    scenario: &Scenario,
    episodes: usize,
    seed: u64,
    init: &Init,
    stochastic: bool,
) -> Result<Vec<Episode>, LearnError> {
    model.check(scenario)?;
    let mut policy = NeuralPolicy::of_model(model, stochastic);
    let out = run_episodes(scenario, &mut policy, episodes, seed, init, false)?;
    match policy.error {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// Episodes of `model` in `scenario`, choosing actions as its card says.
pub fn evaluate_model(
    model: &PolicyModel,
    scenario: &Scenario,
    episodes: usize,
    seed: u64,
    init: &Init,
) -> Result<Vec<Episode>, LearnError> {
    evaluate_with(model, scenario, episodes, seed, init, samples(model))
}

/// Episodes of `model` with greedy actions, whatever its card says.
pub fn evaluate_greedy(
    model: &PolicyModel,
    scenario: &Scenario,
    episodes: usize,
    seed: u64,
    init: &Init,
) -> Result<Vec<Episode>, LearnError> {
    evaluate_with(model, scenario, episodes, seed, init, false)
}

/// Picks how `model` should choose actions: greedy or sampled, whichever earns
/// the higher mean true return over `episodes` validation episodes from `seed`
/// (use a seed no report uses). Returns the choice and both means.
pub fn choose_action_selection(
    model: &PolicyModel,
    scenario: &Scenario,
    episodes: usize,
    seed: u64,
) -> Result<(&'static str, f64, f64), LearnError> {
    let mean = |stochastic: bool| -> Result<f64, LearnError> {
        let eps = evaluate_with(model, scenario, episodes, seed, &Init::Random, stochastic)?;
        Ok(eps.iter().map(|e| f64::from(e.episode_return)).sum::<f64>() / eps.len().max(1) as f64)
    };
    let (greedy, sampled) = (mean(false)?, mean(true)?);
    Ok((
        if sampled > greedy { SAMPLE } else { GREEDY },
        greedy,
        sampled,
    ))
}

/// `(model - random) / (expert - random)`: 0 for the random swarm, 1 for the
/// expert; `None` when expert and random score the same.
pub fn normalized(model: f64, random: f64, expert: f64) -> Option<f64> {
    let span = expert - random;
    (span.abs() > 1e-9).then(|| (model - random) / span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalized_is_zero_for_random_and_one_for_expert() {
        assert_eq!(normalized(-20.0, -20.0, 100.0), Some(0.0));
        assert_eq!(normalized(100.0, -20.0, 100.0), Some(1.0));
        assert_eq!(normalized(40.0, -20.0, 100.0), Some(0.5));
        assert_eq!(normalized(1.0, 3.0, 3.0), None);
    }
}
