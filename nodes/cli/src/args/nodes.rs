//! The flags of the DDS nodes: `swarm`, `observe`, `twin`, `replay`, and
//! `demo`, which runs them all on loopback.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use swarm_msgs::topics::{REPLAY_NODE_FQN, TWIN_NAMESPACE};

use super::bags::PoseSourceArgs;
use super::validators::{non_negative_seconds, positive_seconds_any, probability, time_scale};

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

/// `swarmtwin observe`.
#[derive(Debug, Args)]
pub struct ObserveArgs {
    /// The bag folder to write. A folder that holds a bag already (a restart after
    /// a crash) is recovered and continued in new files, never overwritten.
    #[arg(long)]
    pub out: PathBuf,
    /// Topics to record: ROS names where `*` stands for any part of a name
    /// between slashes; repeat the flag or separate with commas.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "/cf*/pose,/cf*/odom,/tf,/arena/*"
    )]
    pub topics: Vec<String>,
    /// Stop after this many seconds (else at SIGINT or SIGTERM).
    #[arg(long = "duration", value_parser = positive_seconds_any)]
    pub duration_s: Option<f64>,
    /// Stop once no message has arrived for this many seconds after the first
    /// one: the swarm has flown its episodes and gone quiet.
    #[arg(long = "until-idle", value_parser = positive_seconds_any)]
    pub until_idle_s: Option<f64>,
    /// Start a new .mcap file once the current one reaches this many MB.
    #[arg(long = "max-bag-size", value_parser = positive_seconds_any)]
    pub max_bag_size_mb: Option<f64>,
    /// Start a new .mcap file once the current one spans this many seconds.
    #[arg(long = "max-bag-duration", value_parser = positive_seconds_any)]
    pub max_bag_duration_s: Option<f64>,
    /// Seconds between live status lines on stderr.
    #[arg(long = "status-every", default_value_t = 2.0, value_parser = positive_seconds_any)]
    pub status_every_s: f64,
    /// No live lines (errors and warnings still go to stderr).
    #[arg(long)]
    pub quiet: bool,
    /// Print the final summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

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
    #[arg(long, value_enum, default_value_t = GoalsOut::Swarm)]
    pub goals: GoalsOut,
    /// No progress lines on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// How `replay` publishes its goals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GoalsOut {
    /// `{namespace}/cf{i}/goal_pose`, PoseStamped, one per drone.
    PerDrone,
    /// `{namespace}/goals`, one PoseArray, `poses[i]` for `cf{i+1}`.
    Swarm,
}

/// `swarmtwin demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Scenario: aggregation, homing, obstacle_avoidance, or `all`.
    #[arg(long, default_value = "aggregation")]
    pub scenario: String,
    /// Where the bag, the model, the report and the logs go (default
    /// swarmtwin-demo, or swarmtwin-demo-2, ... when that exists).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Episodes the black-box swarm flies for the observer.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(2..=100_000))]
    pub episodes: u64,
    /// MA-GAIL's episode budget.
    #[arg(long, default_value_t = 3000, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub train_episodes: u64,
    /// Episodes replayed on the twin.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub replay_episodes: u64,
    /// Simulated seconds per wall second for the swarm, the twin and the replay.
    #[arg(long, default_value_t = 200.0, value_parser = time_scale)]
    pub time_scale: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The hidden swarm's controller: `expert` (the shipped policy), `scripted`,
    /// a zoo member that keeps state (`swarmtwin swarm --help` lists them), or
    /// a model folder.
    #[arg(long, default_value = "expert")]
    pub controller: String,
    /// Memory cues the reconstruction's learner observes (`reconstruct
    /// --memory`), comma separated.
    #[arg(long, value_delimiter = ',', value_name = "CUES", value_parser = super::validators::memory_cue)]
    pub memory: Vec<swarm_sim::MemoryCue>,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}
