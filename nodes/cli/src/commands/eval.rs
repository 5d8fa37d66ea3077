//! `swarmtwin eval`: a model's true return beside the random swarm, the
//! recorded swarm and an expert, on the same starts.

use std::path::PathBuf;

use clap::Args;
use swarm_lab::eval::{self, InitFrom};

use super::flags::PoseSourceArgs;
use super::print_report;

/// `swarmtwin eval`
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The model folder (card.json + actor.bpk).
    #[arg(long)]
    pub model: PathBuf,
    /// Scenario: aggregation, homing, obstacle_avoidance, the larger aggregation_n10, _n30, _n100, or a scenario .toml file.
    #[arg(long)]
    pub scenario: String,
    /// Episodes.
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub episodes: u32,
    /// Where episodes start.
    #[arg(long, value_enum, default_value_t = InitFrom::Random)]
    pub init: InitFrom,
    /// Demonstrations: their initial states for `--init dataset`, and with any
    /// init, each swarm's behaviour distance to them.
    #[arg(long)]
    pub bag: Option<PathBuf>,
    /// Where the bag's robot poses come from.
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// Seed of the initial states.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The expert to normalise against (default: the shipped expert of the scenario).
    #[arg(long)]
    pub expert: Option<PathBuf>,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `swarmtwin eval` and prints what it returns.
pub fn run(a: EvalArgs) -> anyhow::Result<()> {
    let report = eval::evaluate(&eval::Settings {
        model: a.model,
        scenario: a.scenario,
        episodes: a.episodes,
        init: a.init,
        bag: a.bag,
        source: a.source.into(),
        seed: a.seed,
        expert: a.expert,
    })?;
    print_report(a.json, &report, eval::text)
}
