//! `swarmtwin train-expert`: PS-MAPPO on the true reward until the return
//! plateaus.

use std::path::PathBuf;

use clap::Args;
use swarm_lab::train;

use super::flags::positive_seconds;
use super::print_report;

/// `swarmtwin train-expert`
#[derive(Debug, Args)]
pub struct TrainExpertArgs {
    /// Scenario: aggregation, homing, obstacle_avoidance, the larger aggregation_n10, _n30, _n100, or a scenario .toml file.
    #[arg(long)]
    pub scenario: String,
    /// Stop after this many learner episodes at the latest.
    #[arg(long, default_value_t = 100_000)]
    pub episodes: u64,
    /// Seed of the networks and of every episode.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The model folder to write (card.json, actor.bpk, training curve, checkpoint).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the run in this folder from its last checkpoint.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// PS-MAPPO settings (TOML; any field of the config, the rest default).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Stop once the smoothed return has not improved for this many episodes.
    #[arg(long, default_value_t = 6_000)]
    pub patience: u64,
    /// Never stop for a plateau before this many episodes.
    #[arg(long, default_value_t = 4_000)]
    pub min_episodes: u64,
    /// Seconds between checkpoints.
    #[arg(long, default_value_t = 120.0, value_parser = positive_seconds)]
    pub checkpoint_every_s: f64,
    /// Print one JSON object on stdout instead of a line.
    #[arg(long)]
    pub json: bool,
}

/// Runs `swarmtwin train-expert` and prints what it returns.
pub fn run(a: TrainExpertArgs) -> anyhow::Result<()> {
    let report = train::train_expert(&train::Settings {
        scenario: a.scenario,
        episodes: a.episodes,
        seed: a.seed,
        out: a.out,
        resume: a.resume,
        config: a.config,
        patience: a.patience,
        min_episodes: a.min_episodes,
        checkpoint_every_s: a.checkpoint_every_s,
    })?;
    print_report(a.json, &report, train::text)
}
