//! The `swarmtwin` command line: every command, its flags and their help. Each
//! command's flags map onto the typed settings of the library that runs it
//! (`settings.rs`).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// swarmtwin: watch a robot swarm, learn its collective behaviour from recorded
/// poses (MA-GAIL on cohesion features), and fly what it learned on a simulated
/// twin, side by side with the original.
#[derive(Debug, Parser)]
#[command(name = "swarmtwin", version)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The whole pipeline on loopback: swarm -> observer -> bag -> reconstruct ->
    /// replay on the twin -> report
    Demo(DemoArgs),
    /// The black-box swarm node: a hidden controller flying the motion layer and
    /// publishing /cf{i}/pose, /arena/entities and /arena/episode
    Swarm(SwarmArgs),
    /// The observer node: records pose topics to a rosbag2 MCAP bag
    Observe(ObserveArgs),
    /// What a bag holds, and whether it is sound
    #[command(subcommand)]
    Bag(BagCommand),
    /// Reconstruct a swarm's behaviour from bags with MA-GAIL, BC or PS-AIRL
    Reconstruct(ReconstructArgs),
    /// Fly a model on the twin, side by side with a bag or the live swarm
    Replay(ReplayArgs),
    /// The twin simulator node: /twin/cf{i}/goal_pose in, /twin/cf{i}/pose out
    Twin(TwinArgs),
    /// Run a scripted or random swarm in the control layer and print its true return
    Sim(SimArgs),
    /// Train a PS-MAPPO expert for a scenario until its return plateaus
    TrainExpert(TrainExpertArgs),
    /// Write a demonstration pool as a bag, exactly as the observer records a swarm
    Demos(DemosArgs),
    /// True-reward evaluation of a model, normalised against random and expert
    Eval(EvalArgs),
    /// The paper's evaluation and the sweeps
    #[command(subcommand)]
    Experiment(ExperimentCommand),
    /// Benchmarks; with no argument, all of them as one JSON object
    Bench(BenchArgs),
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
    #[arg(long, default_value = "/twin")]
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
    #[arg(long, default_value = "/swarmtwin_replay")]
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
pub struct ReplayArgs {
    /// The model folder to fly (`reconstruct --out`).
    #[arg(long)]
    pub model: PathBuf,
    /// Fly side by side with the episodes of this bag, from their initial states.
    #[arg(long)]
    pub bag: Option<PathBuf>,
    /// Fly side by side with the live swarm on /cf*/pose, from its current state.
    #[arg(long)]
    pub live: bool,
    /// The scenario (default: the one the model's card names).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Namespace of the twin's topics.
    #[arg(long, default_value = "/twin")]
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
    /// How the goals go out: one PoseStamped per drone on
    /// `{namespace}/cf{i}/goal_pose`, or one PoseArray for the whole swarm on
    /// `{namespace}/goals` (a message a tick instead of one per drone: for large
    /// swarms; the twin takes both).
    #[arg(long, value_enum, default_value_t = GoalsOut::PerDrone)]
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
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `swarmtwin bag ...`
#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Topics, types, counts and duration of a bag
    Info(BagInfoArgs),
    /// Validate a bag and report gaps, jumps, dropped robots and bad values
    Check(BagCheckArgs),
    /// Repair a bag whose recorder died: complete files and a fresh
    /// metadata.yaml from every intact record (the originals are kept)
    Recover(BagRecoverArgs),
}

/// `swarmtwin bag recover`
#[derive(Debug, Args)]
pub struct BagRecoverArgs {
    /// The rosbag2 folder.
    pub bag: PathBuf,
    /// Write the recovered bag here instead, leaving BAG untouched (for a full
    /// disk, say).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout instead of a report.
    #[arg(long)]
    pub json: bool,
}

/// `swarmtwin experiment ...`
#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The paper's Figures 1-4 from scratch: MA-GAIL, BC and PS-AIRL on 400
    /// demonstrations, PNG plots, results.md and results.json
    Paper(ExperimentArgs),
    /// MA-GAIL over 200-500 demonstrations, expert noise 0/0.25/0.5, and
    /// ablations of each of its ideas
    Sweep(ExperimentArgs),
}

/// `swarmtwin swarm`
#[derive(Debug, Args)]
pub struct SwarmArgs {
    /// Scenario: aggregation, homing, obstacle_avoidance, the larger aggregation_n10, _n30, _n100, or a scenario .toml file.
    #[arg(long, default_value = "aggregation")]
    pub scenario: String,
    /// The hidden controller: `expert` (the shipped one), `scripted`, `random` or
    /// a model folder.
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

fn non_negative_seconds(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number of seconds"))?;
    if v.is_finite() && (0.0..=86_400.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is not in [0, 86400] seconds"))
    }
}

fn time_scale(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if v.is_finite() && (0.01..=10_000.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is not in [0.01, 10000]"))
    }
}

fn probability(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is not a probability in [0, 1]"))
    }
}

fn positive_seconds_any(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{v} is not a positive number of seconds"))
    }
}

/// `swarmtwin experiment paper|sweep`
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// Folder for the plots, results.md, results.json and the trained models.
    #[arg(long)]
    pub out: PathBuf,
    /// Scenarios, comma-separated (default: all three).
    #[arg(long, value_delimiter = ',')]
    pub scenarios: Option<Vec<String>>,
    /// Small budgets (100 demonstrations, 1,500 learner episodes, 50 evaluation
    /// episodes, one seed): a check in minutes, not the paper's setting.
    #[arg(long)]
    pub quick: bool,
    /// Training seeds, 1 to N (default: 3 for paper, 1 for sweep).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub seeds: Option<u64>,
}

/// Which controller flies the swarm in `sim`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SimPolicy {
    /// The hand-written reference controller of the scenario.
    Scripted,
    /// Uniformly random actions (epsilon = 1).
    Random,
}

/// `swarmtwin sim`
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Scenario: aggregation, homing, obstacle_avoidance, the larger aggregation_n10, _n30, _n100, or a scenario .toml file.
    #[arg(long)]
    pub scenario: String,
    /// Controller.
    #[arg(long, value_enum, default_value_t = SimPolicy::Scripted)]
    pub policy: SimPolicy,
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

/// Which benchmark `bench` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchWhich {
    /// Control-layer throughput and the motion layer's real-time factor.
    Env,
    /// PS-MAPPO training throughput.
    Train,
    /// Bag writing, reading and ingestion.
    Bag,
    /// The observer over loopback DDS: robots x rate for a while, drops, latency,
    /// memory (opens DDS sockets on a private domain, discovery on loopback).
    Observer,
    /// MA-GAIL throughput at 3, 10, 30 and 100 agents (minutes at 100).
    Magail,
    /// The replay node's control tick at 3 and 100 agents, goals published over
    /// loopback DDS (opens DDS sockets on a private domain, discovery on loopback).
    Replay,
}

/// `swarmtwin bench`
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The benchmark; all of them when left out (about 5 minutes here; `observer`
    /// and `replay` open DDS sockets on a private domain kept on loopback).
    #[arg(value_enum)]
    pub which: Option<BenchWhich>,
    /// Environments stepped side by side in the control-layer benchmark.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub envs: u32,
    /// Seconds of measurement per figure.
    #[arg(long, default_value_t = 1.0, value_parser = positive_seconds)]
    pub seconds: f64,
    /// Episodes in the pool that `bench bag` ingests.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub pool_episodes: u32,
    /// PS-MAPPO updates timed by `bench train` (after one warm-up update).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub updates: u32,
    /// Learner episodes per MA-GAIL run in `bench magail`.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u64).range(32..=100_000))]
    pub magail_episodes: u64,
    /// Robots (PoseStamped topics) that `bench observer` publishes.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub robots: u32,
    /// Poses per second per robot in `bench observer`.
    #[arg(long, default_value_t = 100.0, value_parser = positive_seconds)]
    pub rate_hz: f64,
    /// Seconds `bench observer` publishes for.
    #[arg(long, default_value_t = 60.0, value_parser = positive_seconds)]
    pub observer_seconds: f64,
    /// Control ticks timed at each swarm size by `bench replay`.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u32).range(10..=1_000_000))]
    pub ticks: u32,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn unit_interval(text: &str) -> Result<f32, String> {
    let v: f32 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is outside [0, 1]"))
    }
}

fn positive_seconds(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if v.is_finite() && v > 0.0 && v <= 3600.0 {
        Ok(v)
    } else {
        Err(format!("{v} is not in (0, 3600] seconds"))
    }
}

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

/// Where evaluation episodes start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InitArg {
    /// Random distinct free cells from the seed (unforeseen states).
    Random,
    /// The initial states found in a bag's demonstrations (needs --bag).
    Dataset,
}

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
    #[arg(long, value_enum, default_value_t = InitArg::Random)]
    pub init: InitArg,
    /// Demonstrations: their initial states for `--init dataset`, and with any
    /// init, each swarm's behaviour distance to them.
    #[arg(long)]
    pub bag: Option<PathBuf>,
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

/// `swarmtwin bag info`
#[derive(Debug, Args)]
pub struct BagInfoArgs {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Where robot poses come from in a bag.
#[derive(Debug, Args, Clone)]
pub struct PoseSourceArgs {
    /// PoseStamped topics of the robots; `*` names the robot.
    #[arg(long, default_value = "/cf*/pose")]
    pub topics: String,
    /// Read robots from `/tf` instead: child frames matching this pattern (e.g. `cf*`).
    #[arg(long, conflicts_with = "odom")]
    pub tf: Option<String>,
    /// Read robots from Odometry topics matching this pattern (e.g. `/cf*/odom`).
    #[arg(long)]
    pub odom: Option<String>,
}

/// `swarmtwin bag check`
#[derive(Debug, Args)]
pub struct BagCheckArgs {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// The scenario the bag was recorded in (grid, episode length, entities).
    #[arg(long)]
    pub scenario: String,
    /// Where robot poses come from.
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// Print one JSON object on stdout instead of a report.
    #[arg(long)]
    pub json: bool,
}

/// `swarmtwin demos`
#[derive(Debug, Args)]
pub struct DemosArgs {
    /// Scenario: aggregation, homing, obstacle_avoidance, the larger aggregation_n10, _n30, _n100, or a scenario .toml file.
    #[arg(long)]
    pub scenario: String,
    /// `scripted`, `random`, `expert` (the shipped expert) or a model folder.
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

/// Reconstruction algorithms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Algo {
    /// MA-GAIL with demonstration sharing on cohesion features (the paper's method).
    #[value(name = "ma-gail")]
    MaGail,
    /// Behaviour cloning: one MLP per agent on inferred actions (a baseline).
    Bc,
    /// PS-AIRL: one shared AIRL discriminator on raw observations (a baseline).
    #[value(name = "ps-airl")]
    PsAirl,
}

/// Settings the adversarial learners start from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Preset {
    /// Pairs of feature vectors, a remembering discriminator at lr 1e-3, the
    /// snapshot that flies closest to the demonstrations (docs/decisions.md).
    Swarmtwin,
    /// The paper's: single feature vectors, lr 1e-5, the final policy.
    Paper,
}

/// `swarmtwin reconstruct`
#[derive(Debug, Args)]
pub struct ReconstructArgs {
    /// Bags to learn from (repeat for several).
    #[arg(long = "bag", required_unless_present = "resume")]
    pub bags: Vec<PathBuf>,
    /// Scenario the bags were recorded in: aggregation, homing,
    /// obstacle_avoidance, or a scenario .toml file.
    #[arg(long, required_unless_present = "resume")]
    pub scenario: Option<String>,
    /// Algorithm.
    #[arg(long, value_enum, default_value_t = Algo::MaGail)]
    pub algo: Algo,
    /// Demonstrations to use (the first N complete episodes).
    #[arg(long, default_value_t = 400, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub demos: u64,
    /// Learner episodes (MA-GAIL, PS-AIRL; rounded up to whole rollouts of 32).
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    pub episodes: u64,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The model folder to write.
    #[arg(long, required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the MA-GAIL run in this folder from its last checkpoint (every
    /// other setting comes from the checkpoint; its bags are read again).
    #[arg(long, conflicts_with_all = ["bags", "scenario", "algo", "demos", "episodes", "seed", "out", "config", "preset"])]
    pub resume: Option<PathBuf>,
    /// Seconds between checkpoints (MA-GAIL).
    #[arg(long, default_value_t = 120.0, value_parser = positive_seconds)]
    pub checkpoint_every_s: f64,
    /// Settings MA-GAIL and PS-AIRL start from.
    #[arg(long, value_enum, default_value_t = Preset::Swarmtwin)]
    pub preset: Preset,
    /// Algorithm settings (TOML; any field of the algorithm's config, over the
    /// preset; `--episodes` wins over the file's).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Where robot poses come from in the bags.
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// Print one JSON object on stdout instead of a line.
    #[arg(long)]
    pub json: bool,
}
