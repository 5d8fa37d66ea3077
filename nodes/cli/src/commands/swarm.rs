//! `swarmtwin swarm`: the black-box swarm node.

use clap::Args;
use swarm_models::Controller;

use super::flags::{
    non_negative_seconds, positive_seconds_any, probability, quiet_logs, time_scale,
};

/// `swarmtwin swarm`
#[derive(Debug, Args)]
pub struct SwarmArgs {
    /// Scenario: aggregation, homing, obstacle_avoidance, the larger aggregation_n10, _n30, _n100, or a scenario .toml file.
    #[arg(long, default_value = "aggregation")]
    pub scenario: String,
    /// The hidden controller: `expert` (the shipped one), `scripted`, `random`, a
    /// zoo member (aggregation: `patrol`, `timer`; homing: `convoy`,
    /// `persistent`; obstacle_avoidance: `sweeper`, `wanderer`) or a model folder
    /// (`./NAME` for a folder that shares a member's name).
    #[arg(long, default_value = "expert")]
    pub controller: String,
    /// Episodes to fly (about 300 s of simulated time each).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub episodes: u64,
    /// Simulated seconds per wall second (the 6 s control steps run this much
    /// faster; header stamps carry simulated time).
    #[arg(long, default_value_t = 1.0, value_parser = time_scale)]
    pub time_scale: f64,
    /// Probability of replacing each action by a random one.
    #[arg(long, default_value_t = 0.0, value_parser = probability)]
    pub epsilon: f64,
    /// Seed of the initial states and of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Stop after this many wall seconds.
    #[arg(long = "duration", value_parser = positive_seconds_any)]
    pub duration_s: Option<f64>,
    /// Wall seconds to wait before the first episode (for recorders to discover
    /// the topics; the latched arena topics are published at once).
    #[arg(long = "delay", default_value_t = 0.0, value_parser = non_negative_seconds)]
    pub delay_s: f64,
    /// No progress lines on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `swarmtwin swarm` and prints what it returns.
pub fn run(a: SwarmArgs) -> anyhow::Result<()> {
    quiet_logs(a.quiet);
    swarm_blackbox::run(&swarm_blackbox::Settings {
        scenario: a.scenario,
        controller: Controller::parse(&a.controller),
        episodes: a.episodes,
        time_scale: a.time_scale,
        epsilon: a.epsilon,
        seed: a.seed,
        duration_s: a.duration_s,
        delay_s: a.delay_s,
    })
}
