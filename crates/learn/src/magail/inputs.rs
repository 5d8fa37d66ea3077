//! What the discriminators score: each agent's cohesion features (the paper's
//! eq. 2) or observations after every step, of the demonstrations and of the
//! learner's rollouts, single or as transition pairs `(x_t, x_{t+1})`.

use swarm_sim::tracks::walk_track;
use swarm_sim::{Scenario, Track, VecEnv};

use super::DiscInputs;
use crate::LearnError;
use crate::mappo::Rollout;

/// The cohesion features of every agent after every step of demonstrations,
/// `[row][input]` per agent: `per_agent[k]` holds agent `k`'s rows; with
/// `transitions`, each row is the features before the step, then after it.
pub fn expert_features(
    scenario: &Scenario,
    demos: &[Track],
    transitions: bool,
) -> Result<Vec<Vec<f32>>, LearnError> {
    demo_inputs(scenario, demos, transitions, DiscInputs::Features)
}

/// The discriminator inputs of every agent after every step of demonstrations,
/// per agent, as [`expert_features`] but of any kind.
pub fn demo_inputs(
    scenario: &Scenario,
    demos: &[Track],
    transitions: bool,
    inputs: DiscInputs,
) -> Result<Vec<Vec<f32>>, LearnError> {
    let n = scenario.n_agents();
    let dim = inputs.dim(scenario);
    let mut per_agent = vec![Vec::new(); n];
    let mut env = VecEnv::new(scenario, 1);
    let (mut before, mut now) = (Vec::new(), Vec::new());
    for (d, cells) in demos.iter().enumerate() {
        walk_track(&mut env, cells, |step, env| {
            now.clear();
            for k in 0..n {
                push_agent_inputs(env, scenario, inputs, k, &mut now);
            }
            if step > 0 {
                for (k, rows) in per_agent.iter_mut().enumerate() {
                    if transitions {
                        rows.extend_from_slice(&before[k * dim..(k + 1) * dim]);
                    }
                    rows.extend_from_slice(&now[k * dim..(k + 1) * dim]);
                }
            }
            std::mem::swap(&mut before, &mut now);
        })
        .map_err(|(step, e)| LearnError::Shape(format!("demonstration {d}, step {step}: {e}")))?;
    }
    Ok(per_agent)
}

/// Appends agent `k`'s discriminator input in `env` (of one environment).
fn push_agent_inputs(
    env: &VecEnv,
    scenario: &Scenario,
    inputs: DiscInputs,
    k: usize,
    out: &mut Vec<f32>,
) {
    let (fd, od) = (scenario.feature_dim(), scenario.obs_dim());
    let features = &env.features()[k * fd..(k + 1) * fd];
    let obs = &env.observations()[k * od..(k + 1) * od];
    match inputs {
        DiscInputs::Features => out.extend_from_slice(features),
        DiscInputs::Observations => out.extend_from_slice(obs),
        DiscInputs::FeaturesAndMemory => {
            out.extend_from_slice(features);
            out.extend_from_slice(&obs[scenario.entity_obs_dim()..]);
        }
    }
}

/// The discriminator inputs of a rollout, `[t][lane][input]`: the features (or
/// observations, or features and the memory cues, the last `memory_dim`
/// values of each observation) after each step, preceded by those before it
/// with `transitions`.
pub fn rollout_inputs(
    rollout: &Rollout,
    transitions: bool,
    inputs: DiscInputs,
    memory_dim: usize,
) -> Vec<f32> {
    let (steps, lanes) = (rollout.steps, rollout.lanes);
    let cells = (steps * lanes).max(1);
    let (fd, od) = (rollout.features.len() / cells, rollout.obs.len() / cells);
    // The features after step t, and before it.
    let features = |t: usize, lane: usize| -> &[f32] {
        &rollout.features[(t * lanes + lane) * fd..(t * lanes + lane + 1) * fd]
    };
    let features_before = |t: usize, lane: usize| -> &[f32] {
        match t.checked_sub(1) {
            Some(p) => features(p, lane),
            None => &rollout.initial_features[lane * fd..(lane + 1) * fd],
        }
    };
    // Observations are recorded before each step: the one before step t, or
    // after the last step for t == steps.
    let obs = |t: usize, lane: usize| -> &[f32] {
        if t < steps {
            &rollout.obs[(t * lanes + lane) * od..(t * lanes + lane + 1) * od]
        } else {
            &rollout.final_obs[lane * od..(lane + 1) * od]
        }
    };
    let cues = |t: usize, lane: usize| -> &[f32] { &obs(t, lane)[od.saturating_sub(memory_dim)..] };
    // Agent-step (t, lane)'s values after the step (`at = t + 1`) or before it (`at = t`).
    let push = |out: &mut Vec<f32>, t: usize, lane: usize, after: bool| {
        let at = if after { t + 1 } else { t };
        match inputs {
            DiscInputs::Features if after => out.extend_from_slice(features(t, lane)),
            DiscInputs::Features => out.extend_from_slice(features_before(t, lane)),
            DiscInputs::Observations => out.extend_from_slice(obs(at, lane)),
            DiscInputs::FeaturesAndMemory => {
                out.extend_from_slice(if after {
                    features(t, lane)
                } else {
                    features_before(t, lane)
                });
                out.extend_from_slice(cues(at, lane));
            }
        }
    };
    let mut out = Vec::new();
    for t in 0..steps {
        for lane in 0..lanes {
            if transitions {
                push(&mut out, t, lane, false);
            }
            push(&mut out, t, lane, true);
        }
    }
    out
}
