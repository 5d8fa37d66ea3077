//! The flags of the bag commands: `bag info`, `bag check`, `bag recover`, `bag
//! export`, `scenario from-bag`, and `demos`, which writes a demonstration pool as
//! a bag; where robot poses come from in a bag.

use std::path::PathBuf;

use clap::{Args, Subcommand};
use swarm_msgs::topics::POSE_PATTERN;

use super::validators::{grid_size, unit_interval};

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
    /// Write a bag's ingested demonstrations as CSV or JSON (episode, step,
    /// agent, cell, inferred action, quality flags), for pandas or numpy
    Export(BagExportArgs),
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

/// `swarmtwin bag export`
#[derive(Debug, Args)]
pub struct BagExportArgs {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// The scenario the bag was recorded in (grid, episode length, entities).
    #[arg(long)]
    pub scenario: String,
    /// Where robot poses come from.
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// The file to write: its extension, .csv or .json, chooses the format (must
    /// not exist).
    #[arg(long)]
    pub out: PathBuf,
}

/// `swarmtwin scenario ...`
#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// Write a scenario file for a recorded swarm: robots, grid and arena, fixed
    /// entities, control period, phase and episode length, read from its poses;
    /// the reward is left for you to choose
    FromBag(ScenarioFromBagArgs),
}

/// `swarmtwin scenario from-bag`
#[derive(Debug, Args)]
pub struct ScenarioFromBagArgs {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// Where robot poses come from.
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// The scenario file to write (must not exist); stdout without it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The scenario's name (default: the bag's file or folder name).
    #[arg(long)]
    pub name: Option<String>,
    /// Cells along x and y, `WxH`, when the arena is larger than what the
    /// robots were seen in (default: the cells they and the fixed entities were
    /// seen in).
    #[arg(long, value_parser = grid_size)]
    pub grid: Option<(u16, u16)>,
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

/// Where robot poses come from in a bag.
#[derive(Debug, Args, Clone)]
pub struct PoseSourceArgs {
    /// PoseStamped topics of the robots; `*` names the robot.
    #[arg(long, default_value = POSE_PATTERN)]
    pub topics: String,
    /// Read robots from `/tf` instead: child frames matching this pattern (e.g. `cf*`).
    #[arg(long, conflicts_with = "odom")]
    pub tf: Option<String>,
    /// Read robots from Odometry topics matching this pattern (e.g. `/cf*/odom`).
    #[arg(long)]
    pub odom: Option<String>,
}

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
