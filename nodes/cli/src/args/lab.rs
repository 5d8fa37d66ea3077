//! The flags of the offline lab: `sim`, `train-expert`, `eval`, `reconstruct`,
//! `experiment` and `bench`.

use std::path::PathBuf;

use clap::{Args, Subcommand, ValueEnum};

use super::bags::PoseSourceArgs;
use super::validators::{positive_seconds, unit_interval};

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
    /// Memory cues the learner observes besides the current state, comma
    /// separated: `visited` (which neighbouring cells it stood on this episode),
    /// `time` (the fraction of the episode elapsed), `last_move` (its last
    /// move); over the scenario's `agents.memory`. For swarms whose
    /// controllers keep state; the model's card records them.
    #[arg(long, value_delimiter = ',', value_name = "CUES", value_parser = super::validators::memory_cue)]
    pub memory: Vec<swarm_sim::MemoryCue>,
    /// Print one JSON object on stdout instead of a line.
    #[arg(long)]
    pub json: bool,
    /// Runs as the ROS 2 node swarmtwin_reconstruct, publishing progress on
    /// /reconstruct/status and the model folder, latched, on /reconstruct/model.
    #[arg(long)]
    pub node: bool,
    /// With --node: seconds to stay up once the model is announced, for late
    /// subscribers (default: until ctrl-c or SIGTERM).
    #[arg(long, value_name = "SECONDS", requires = "node", value_parser = super::validators::non_negative_seconds)]
    pub linger: Option<f64>,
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
    /// Every zoo controller as a hidden swarm: MA-GAIL (400 and 200
    /// demonstrations), BC and PS-AIRL, normalised against the controller
    Zoo(ZooArgs),
}

/// `swarmtwin experiment zoo`
#[derive(Debug, Args)]
pub struct ZooArgs {
    /// The settings every experiment takes.
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Zoo controllers, comma-separated (default: every one that flies in each
    /// chosen scenario: aggregation `scripted`, `patrol`, `timer`; homing
    /// `scripted`, `convoy`, `persistent`; obstacle avoidance `scripted`,
    /// `sweeper`, `wanderer`).
    #[arg(long, value_delimiter = ',')]
    pub controllers: Option<Vec<String>>,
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
    /// Small budgets (100 demonstrations, 1,500 learner episodes, `zoo` 1,000,
    /// 50 evaluation episodes, one seed): a check in minutes, not the paper's
    /// setting.
    #[arg(long)]
    pub quick: bool,
    /// Training seeds, 1 to N (default: 3 for paper and zoo, 1 for sweep).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub seeds: Option<u64>,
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
    /// MA-GAIL throughput at 3, 10, 30 and 100 agents (minutes at 100), and
    /// MA-GAIL with the paper's preset against its generator's PS-MAPPO alone.
    Magail,
    /// The replay node's control tick at 3 and 100 agents, goals published over
    /// loopback DDS (opens DDS sockets on a private domain, discovery on loopback).
    Replay,
    /// An hour of recording (`--minutes`): `--robots` x `--rate-hz` to the
    /// observer with bag splitting on; messages lost, the observer's memory
    /// minute by minute, files written, the longest pause. Not part of a plain
    /// `bench` (opens DDS sockets on a private domain, discovery on loopback).
    Soak,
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
    /// Learner episodes of `bench magail`'s MA-GAIL run with the paper's preset
    /// and of its generator's PS-MAPPO alone (the paper's budget by default).
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(32..=100_000))]
    pub magail_paper_episodes: u64,
    /// Robots (PoseStamped topics) that `bench observer` publishes.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub robots: u32,
    /// Poses per second per robot in `bench observer`.
    #[arg(long, default_value_t = 100.0, value_parser = positive_seconds)]
    pub rate_hz: f64,
    /// Seconds `bench observer` publishes for.
    #[arg(long, default_value_t = 60.0, value_parser = positive_seconds)]
    pub observer_seconds: f64,
    /// Minutes `bench soak` records for.
    #[arg(long, default_value_t = 60.0, value_parser = positive_seconds)]
    pub minutes: f64,
    /// `bench soak`: the observer starts a new bag file every this many seconds.
    #[arg(long = "split-every", default_value_t = 60.0, value_parser = positive_seconds)]
    pub split_every_s: f64,
    /// Control ticks timed at each swarm size by `bench replay`.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u32).range(10..=1_000_000))]
    pub ticks: u32,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}
