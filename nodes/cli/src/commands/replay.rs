//! `swarmtwin replay`: a model flown on the twin, side by side with a bag or the
//! live swarm.

use std::path::PathBuf;

use clap::Args;
use swarm_msgs::topics::TWIN_NAMESPACE;
use swarm_replay::GoalMode;

use super::flags::{PoseSourceArgs, quiet_logs, time_scale};
use super::print_report;

/// `swarmtwin replay`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("against").required(true).args(["bag", "live"])))]
#[command(group(clap::ArgGroup::new("model_from").required(true).args(["model", "model_topic"])))]
pub struct ReplayArgs {
    /// The model folder to fly (`reconstruct --out`).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Fly the model folder announced on this topic (`std_msgs/msg/String`,
    /// latched), e.g. /reconstruct/model from `reconstruct --node`: waits for
    /// the announcement, then flies.
    #[arg(long = "model-topic")]
    pub model_topic: Option<String>,
    /// Fly side by side with the episodes of this bag, from their initial states.
    #[arg(long)]
    pub bag: Option<PathBuf>,
    /// Fly side by side with the live swarm on /cf*/pose, from its current state.
    #[arg(long)]
    pub live: bool,
    /// Where the bag's robot poses come from (with `--bag`).
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// The scenario (default: the one the model's card names).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Namespace of the twin's topics.
    #[arg(long, default_value = TWIN_NAMESPACE)]
    pub namespace: String,
    /// Episodes to fly.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub episodes: u64,
    /// Simulated seconds per wall second: must be the twin's `--time-scale` (and
    /// the live swarm's).
    #[arg(long, default_value_t = 1.0, value_parser = time_scale)]
    pub time_scale: f64,
    /// Report folder (report.json, summary.md and PNG plots).
    #[arg(long, default_value = "replay-report")]
    pub out: PathBuf,
    /// Seed of the policy's random choices.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How the goals go out: one PoseArray for the whole swarm on
    /// `{namespace}/goals`, or one PoseStamped per drone on
    /// `{namespace}/cf{i}/goal_pose`; the twin takes both.
    ///
    /// `swarm` is the default: one message a tick. `per-drone` (the topics
    /// `ros2 topic echo /twin/cf1/goal_pose` shows) is a reliable DDS exchange
    /// per drone a tick: at 100 drones on two cores, delivering them takes about
    /// 3.5 ms of CPU a tick and the tick's p99 is several milliseconds, against
    /// under 1 ms with the array (`swarmtwin bench replay`).
    #[arg(long, value_enum, default_value_t = GoalMode::Swarm)]
    pub goals: GoalMode,
    /// No progress lines on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `swarmtwin replay` and prints what it returns.
pub fn run(a: ReplayArgs) -> anyhow::Result<()> {
    quiet_logs(a.quiet);
    let report = swarm_replay::run(&swarm_replay::Settings {
        model: a.model.unwrap_or_default(),
        model_topic: a.model_topic,
        bag: a.bag,
        live: a.live,
        source: a.source.into(),
        scenario: a.scenario,
        namespace: a.namespace,
        episodes: a.episodes,
        time_scale: a.time_scale,
        out: a.out,
        seed: a.seed,
        goals: a.goals,
    })?;
    print_report(a.json, &report, swarm_replay::summary_text)
}
