//! The `swarmtwin` command line: every command of DESIGN.md section 7.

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
    /// replay on the twin -> report [not built yet: issue 6]
    Demo(Pending),
    /// The black-box swarm node: a hidden controller flying the motion layer and
    /// publishing poses [not built yet: issue 6]
    Swarm(Pending),
    /// The observer node: records pose topics to a rosbag2 MCAP bag [not built yet:
    /// issue 6]
    Observe(Pending),
    /// What a bag holds, and whether it is sound
    #[command(subcommand)]
    Bag(BagCommand),
    /// Train MA-GAIL (or BC, PS-AIRL) from bags [not built yet: issue 5]
    Reconstruct(Pending),
    /// Fly a model on the twin, side by side with a bag or the live swarm [not built
    /// yet: issue 6]
    Replay(Pending),
    /// The twin simulator node [not built yet: issue 6]
    Twin(Pending),
    /// Run a scripted or random swarm in the control layer and print its true return
    Sim(SimArgs),
    /// Train a PS-MAPPO expert for a scenario [not built yet: issue 3]
    TrainExpert(Pending),
    /// Write an expert demonstration pool as a bag [not built yet: issue 4]
    Demos(Pending),
    /// True-reward evaluation of a model [not built yet: issue 3]
    Eval(Pending),
    /// The paper's evaluation and the sweeps
    #[command(subcommand)]
    Experiment(ExperimentCommand),
    /// Benchmarks; with no argument, all of them as one JSON object
    Bench(BenchArgs),
}

/// Arguments of a command that a later issue builds; accepted so that the command
/// can say plainly that it is not built yet.
#[derive(Debug, Args)]
pub struct Pending {
    /// Arguments (ignored until the command is built).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
    pub args: Vec<String>,
}

/// `swarmtwin bag ...`
#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Topics, types, counts and duration of a bag [not built yet: issue 4]
    Info(Pending),
    /// Validate a bag and report gaps, jumps and dropped robots [not built yet:
    /// issue 4]
    Check(Pending),
}

/// `swarmtwin experiment ...`
#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The paper's Figures 1-4 as tables and PNG plots [not built yet: issue 5]
    Paper(Pending),
    /// Demonstration counts, noise levels and ablations [not built yet: issue 5]
    Sweep(Pending),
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
    /// Scenario: aggregation, homing, obstacle_avoidance, or a scenario .toml file.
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
    /// PS-MAPPO training throughput [not built yet: issue 3].
    Train,
    /// Bag writing and reading [not built yet: issue 4].
    Bag,
}

/// `swarmtwin bench`
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The benchmark; all of them when left out.
    #[arg(value_enum)]
    pub which: Option<BenchWhich>,
    /// Environments stepped side by side in the control-layer benchmark.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub envs: u32,
    /// Seconds of measurement per figure.
    #[arg(long, default_value_t = 1.0, value_parser = positive_seconds)]
    pub seconds: f64,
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
