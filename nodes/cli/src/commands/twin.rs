//! `swarmtwin twin`: the twin simulator node.

use clap::Args;
use swarm_msgs::topics::{REPLAY_NODE_FQN, TWIN_NAMESPACE};

use super::flags::{positive_seconds_any, quiet_logs, time_scale};

/// `swarmtwin twin`.
#[derive(Debug, Args)]
pub struct TwinArgs {
    /// Scenario: aggregation, homing, obstacle_avoidance, the larger aggregation_n10, _n30, _n100, or a scenario .toml file.
    #[arg(long, default_value = "aggregation")]
    pub scenario: String,
    /// Namespace of the twin's topics.
    #[arg(long, default_value = TWIN_NAMESPACE)]
    pub namespace: String,
    /// Simulated seconds per wall second.
    #[arg(long, default_value_t = 1.0, value_parser = time_scale)]
    pub time_scale: f64,
    /// Wall seconds without a goal after which a drone holds where it is.
    #[arg(long = "watchdog", default_value_t = 0.5, value_parser = positive_seconds_any)]
    pub watchdog_s: f64,
    /// The only node whose goals the twin obeys (its fully qualified name, as
    /// `ros2 node list` shows it), or `any`. Goals from other nodes are logged,
    /// counted and dropped.
    #[arg(long, default_value = REPLAY_NODE_FQN)]
    pub commander: String,
    /// Seed of the cells the drones start from.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Stop after this many wall seconds (else at SIGINT or SIGTERM).
    #[arg(long = "duration", value_parser = positive_seconds_any)]
    pub duration_s: Option<f64>,
    /// No progress lines on stderr (rejections are still logged).
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `swarmtwin twin` and prints what it returns.
pub fn run(a: TwinArgs) -> anyhow::Result<()> {
    quiet_logs(a.quiet);
    swarm_twin::run(&swarm_twin::Settings {
        scenario: a.scenario,
        namespace: a.namespace,
        time_scale: a.time_scale,
        watchdog_s: a.watchdog_s,
        commander: a.commander,
        seed: a.seed,
        duration_s: a.duration_s,
    })
}
