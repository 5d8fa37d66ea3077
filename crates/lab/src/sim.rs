//! `swarmtwin sim`: a swarm in the control layer (scripted, random, a zoo member,
//! an expert or a model folder), and its true episode return beside the random
//! swarm's on the same starts.

use anyhow::Context;
use serde::Serialize;
use swarm_models::{ReturnStats, episode_returns, noisy_episodes};
use swarm_sim::{RandomPolicy, Scenario};

use swarm_models::Controller;

/// What `swarmtwin sim` runs.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Scenario name or file.
    pub scenario: String,
    /// Who flies the swarm.
    pub policy: Controller,
    /// Episodes to run.
    pub episodes: u32,
    /// Seed of the initial states and of every random choice.
    pub seed: u64,
    /// Probability of replacing each action by a random one.
    pub epsilon: f32,
}

/// What `sim --json` prints.
#[derive(Debug, Serialize)]
pub struct SimReport {
    /// Scenario name.
    pub scenario: String,
    /// The controller's name (`scripted`, `random`, a zoo member, `expert` or
    /// a model folder).
    pub policy: String,
    /// Episodes run.
    pub episodes: usize,
    /// Seed.
    pub seed: u64,
    /// Action noise.
    pub epsilon: f32,
    /// Where episodes started.
    pub init: &'static str,
    /// Mean, spread and quartiles of the episode returns.
    #[serde(flatten)]
    pub stats: ReturnStats,
    /// Every episode's return, in episode order.
    pub returns: Vec<f64>,
    /// The random swarm's mean return on the same starts and seed.
    pub random_mean_return: f64,
    /// The random swarm's standard deviation of the episode returns.
    pub random_std_return: f64,
    /// `mean_return - random_mean_return`.
    pub above_random: f64,
}

/// Runs the episodes and summarises them.
pub fn simulate(args: &Settings) -> anyhow::Result<SimReport> {
    let scenario = Scenario::resolve(&args.scenario)?;
    let model = args.policy.model(&scenario)?;
    let inner = args.policy.policy(&scenario, model.as_ref())?;
    let episodes = noisy_episodes(
        &scenario,
        inner,
        args.epsilon,
        args.episodes as usize,
        args.seed,
        false,
    )
    .context("running episodes")?;
    let returns = episode_returns(&episodes);
    let random = noisy_episodes(
        &scenario,
        Box::new(RandomPolicy),
        0.0,
        args.episodes as usize,
        args.seed,
        false,
    )
    .context("running the random swarm's episodes")?;
    let random = ReturnStats::of(&episode_returns(&random))?;
    let stats = ReturnStats::of(&returns)?;
    Ok(SimReport {
        scenario: scenario.name.clone(),
        policy: args.policy.name(),
        episodes: returns.len(),
        seed: args.seed,
        epsilon: args.epsilon,
        init: "random",
        stats,
        returns,
        random_mean_return: random.mean_return,
        random_std_return: random.std_return,
        above_random: stats.mean_return - random.mean_return,
    })
}

/// The report as `swarmtwin sim` prints it.
pub fn text(r: &SimReport) -> String {
    format!(
        "{} swarm in {}: {} episodes from random starts, seed {}, epsilon {}\n{}\nrandom swarm on the same starts: mean {:.3}  std {:.3}; {} above random by {:.3}\n",
        r.policy,
        r.scenario,
        r.episodes,
        r.seed,
        r.epsilon,
        r.stats.line(),
        r.random_mean_return,
        r.random_std_return,
        r.policy,
        r.above_random
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(scenario: &str, policy: &str) -> Settings {
        Settings {
            scenario: scenario.into(),
            policy: Controller::parse(policy),
            episodes: 20,
            seed: 4,
            epsilon: 0.0,
        }
    }

    #[test]
    fn sim_reports_the_random_swarm_on_the_same_starts() {
        let random = simulate(&settings("obstacle_avoidance", "random")).unwrap();
        assert_eq!(random.above_random, 0.0);
        assert_eq!(random.random_mean_return, random.stats.mean_return);
        for name in swarm_sim::zoo::names_for(&Scenario::resolve("obstacle_avoidance").unwrap()) {
            let r = simulate(&settings("obstacle_avoidance", name)).unwrap();
            assert_eq!(r.policy, name);
            assert_eq!(r.random_mean_return, random.stats.mean_return, "{name}");
            assert!(r.above_random > 0.0, "{name}: {}", r.above_random);
        }
    }

    #[test]
    fn sim_refuses_a_member_of_another_goal() {
        let err = simulate(&settings("homing", "patrol")).unwrap_err();
        assert!(err.to_string().contains("convoy"), "{err}");
    }
}
