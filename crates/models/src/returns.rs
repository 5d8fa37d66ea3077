//! Episodes of a controller with action noise, and the statistics of their
//! true returns as every command reports them.

use anyhow::Context;
use serde::Serialize;
use swarm_sim::{EnvError, Episode, EpsilonPolicy, Init, Policy, Scenario, Summary, run_episodes};

/// Mean, spread and quartiles of episode returns, as every command reports them.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ReturnStats {
    /// Mean true episode return (per-agent sums averaged over agents).
    pub mean_return: f64,
    /// Standard deviation of the episode returns.
    pub std_return: f64,
    /// Smallest return.
    pub min_return: f64,
    /// 25th percentile.
    pub q1_return: f64,
    /// Median.
    pub median_return: f64,
    /// 75th percentile.
    pub q3_return: f64,
    /// Largest return.
    pub max_return: f64,
}

impl ReturnStats {
    /// The statistics of `returns`; an error for none.
    pub fn of(returns: &[f64]) -> anyhow::Result<Self> {
        let s = Summary::of(returns).context("no episodes were run")?;
        Ok(Self {
            mean_return: s.mean,
            std_return: s.std,
            min_return: s.min,
            q1_return: s.q1,
            median_return: s.median,
            q3_return: s.q3,
            max_return: s.max,
        })
    }

    /// One line for humans.
    pub fn line(&self) -> String {
        format!(
            "true episode return: mean {:.3}  std {:.3}  min {:.3}  q1 {:.3}  median {:.3}  q3 {:.3}  max {:.3}",
            self.mean_return,
            self.std_return,
            self.min_return,
            self.q1_return,
            self.median_return,
            self.q3_return,
            self.max_return
        )
    }
}

/// `count` random-start episodes of `inner` with action noise `epsilon`.
pub fn noisy_episodes<'a>(
    scenario: &Scenario,
    inner: Box<dyn Policy + 'a>,
    epsilon: f32,
    count: usize,
    seed: u64,
    record: bool,
) -> Result<Vec<Episode>, EnvError> {
    let mut policy = EpsilonPolicy { inner, epsilon };
    run_episodes(scenario, &mut policy, count, seed, &Init::Random, record)
}

/// Every episode's true return, in episode order.
pub fn episode_returns(episodes: &[Episode]) -> Vec<f64> {
    episodes
        .iter()
        .map(|e| f64::from(e.episode_return))
        .collect()
}
