//! Running whole episodes of a policy, batched over environments, with per-episode
//! random streams so that episode `k` of a seed is the same whatever the batch size
//! and whatever policy flies it (every policy starts from the same initial states).

use crate::env::{Cell, EnvError, VecEnv};
use crate::policy::Policy;
use crate::rng::Rng;
use crate::scenario::Scenario;

/// Where episodes start.
#[derive(Debug, Clone, PartialEq)]
pub enum Init {
    /// Random distinct free cells drawn from the episode's stream.
    Random,
    /// Given start cells, `[start][agent]`, used in turn (episode `k` takes start
    /// `k % len`): the initial states found in demonstrations.
    Dataset(Vec<Vec<Cell>>),
}

/// One finished episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// Each agent's summed reward, averaged over agents.
    pub episode_return: f32,
    /// Each agent's summed reward.
    pub agent_returns: Vec<f32>,
    /// Cells after each step, `[step][agent]`, the start first (when recorded).
    pub cells: Option<Vec<Vec<Cell>>>,
}

/// Episodes run side by side in one [`VecEnv`].
pub const DEFAULT_BATCH: usize = 64;

/// The random stream for the initial state of episode `k`.
pub fn init_stream(seed: u64, k: usize) -> Rng {
    Rng::stream(seed, 2 * k as u64)
}

/// The random stream a policy draws from in episode `k`.
pub fn policy_stream(seed: u64, k: usize) -> Rng {
    Rng::stream(seed, 2 * k as u64 + 1)
}

/// Runs `episodes` episodes of `policy` in `scenario` from `seed`.
pub fn run_episodes(
    scenario: &Scenario,
    policy: &mut dyn Policy,
    episodes: usize,
    seed: u64,
    init: &Init,
    record: bool,
) -> Result<Vec<Episode>, EnvError> {
    let mut out = Vec::with_capacity(episodes);
    let n = scenario.n_agents();
    let mut first = 0;
    while first < episodes {
        let batch = (episodes - first).min(DEFAULT_BATCH);
        let mut env = VecEnv::new(scenario, batch);
        match init {
            Init::Random => {
                let mut rngs: Vec<Rng> = (first..first + batch)
                    .map(|k| init_stream(seed, k))
                    .collect();
                env.reset_random(&mut rngs);
            }
            Init::Dataset(starts) => {
                if starts.is_empty() {
                    return Err(EnvError::BadStart {
                        env: 0,
                        problem: "no initial states were given".into(),
                    });
                }
                let chosen: Vec<Vec<Cell>> = (first..first + batch)
                    .map(|k| starts[k % starts.len()].clone())
                    .collect();
                env.reset_with(&chosen)?;
            }
        }
        let mut rngs: Vec<Rng> = (first..first + batch)
            .map(|k| policy_stream(seed, k))
            .collect();
        let mut actions = vec![0u8; batch * n];
        let mut tracks: Vec<Vec<Vec<Cell>>> = if record {
            (0..batch)
                .map(|e| vec![(0..n).map(|a| env.cell(e, a)).collect()])
                .collect()
        } else {
            Vec::new()
        };
        while !env.done() {
            policy.act(&env, &mut rngs, &mut actions);
            env.step(&actions)?;
            for (e, track) in tracks.iter_mut().enumerate() {
                track.push((0..n).map(|a| env.cell(e, a)).collect());
            }
        }
        let mut tracks = tracks.into_iter();
        for e in 0..batch {
            out.push(Episode {
                episode_return: env.episode_return(e),
                agent_returns: env.agent_returns()[e * n..(e + 1) * n].to_vec(),
                cells: tracks.next(),
            });
        }
        first += batch;
    }
    Ok(out)
}
