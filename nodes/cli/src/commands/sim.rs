//! `swarmtwin sim`: a swarm in the control layer and its true return beside the
//! random swarm's on the same starts.

use clap::Args;
use swarm_lab::sim;
use swarm_models::Controller;

use super::flags::unit_interval;
use super::print_report;

/// `swarmtwin sim`
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Scenario: aggregation, homing, obstacle_avoidance, the larger aggregation_n10, _n30, _n100, or a scenario .toml file.
    #[arg(long)]
    pub scenario: String,
    /// Controller: `scripted`, `random`, `expert` (the shipped one), a zoo member
    /// (aggregation: `patrol`, `timer`; homing: `convoy`, `persistent`;
    /// obstacle_avoidance: `sweeper`, `wanderer`) or a model folder (a name wins
    /// over a folder of the same name: write `./NAME` for the folder).
    #[arg(long, default_value = "scripted")]
    pub policy: String,
    /// Episodes to run.
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub episodes: u32,
    /// Seed of the initial states and of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Probability of replacing each action by a random one (noisy experts).
    #[arg(long, default_value_t = 0.0, value_parser = unit_interval)]
    pub epsilon: f32,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `swarmtwin sim` and prints what it returns.
pub fn run(a: SimArgs) -> anyhow::Result<()> {
    let report = sim::simulate(&sim::Settings {
        scenario: a.scenario,
        policy: Controller::parse(&a.policy),
        episodes: a.episodes,
        seed: a.seed,
        epsilon: a.epsilon,
    })?;
    print_report(a.json, &report, sim::text)
}
