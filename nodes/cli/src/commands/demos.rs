//! `swarmtwin demos`: a demonstration pool written as a bag, exactly as the
//! observer records a swarm.

use std::path::PathBuf;

use clap::Args;
use swarm_lab::bags_cmd;
use swarm_models::Controller;

use super::flags::unit_interval;
use super::print_report;

/// `swarmtwin demos`
#[derive(Debug, Args)]
pub struct DemosArgs {
    /// Scenario: aggregation, homing, obstacle_avoidance, the larger aggregation_n10, _n30, _n100, or a scenario .toml file.
    #[arg(long)]
    pub scenario: String,
    /// `scripted`, `random`, `expert` (the shipped expert), a zoo member
    /// (aggregation: `patrol`, `timer`; homing: `convoy`, `persistent`;
    /// obstacle_avoidance: `sweeper`, `wanderer`) or a model folder (`./NAME` for
    /// a folder that shares a member's name).
    #[arg(long, default_value = "expert")]
    pub policy: String,
    /// Episodes to record.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub count: u32,
    /// Probability of replacing each action by a random one.
    #[arg(long, default_value_t = 0.0, value_parser = unit_interval)]
    pub epsilon: f32,
    /// Seed of the initial states and of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The bag folder to create (must not exist).
    #[arg(long)]
    pub out: PathBuf,
    /// Split into a new .mcap file every this many MiB (1 to 1048576).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1_048_576))]
    pub max_bag_size: Option<u64>,
    /// Print one JSON object on stdout instead of a line.
    #[arg(long)]
    pub json: bool,
}

/// Runs `swarmtwin demos` and prints what it returns.
pub fn run(a: DemosArgs) -> anyhow::Result<()> {
    let report = bags_cmd::demos(&bags_cmd::DemosSettings {
        scenario: a.scenario,
        policy: Controller::parse(&a.policy),
        count: a.count,
        epsilon: a.epsilon,
        seed: a.seed,
        out: a.out,
        max_bag_size: a.max_bag_size,
    })?;
    print_report(a.json, &report, |r| bags_cmd::demos_text(r, a.epsilon))
}
