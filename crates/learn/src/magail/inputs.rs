//! What the discriminators score: each agent's cohesion features (the paper's
//! eq. 2) or observations after every step, of the demonstrations and of the
//! learner's rollouts, single or as transition pairs `(x_t, x_{t+1})`.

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
/// per agent, as [`expert_features`] but of either kind.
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
