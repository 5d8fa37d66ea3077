//! The `swarmtwin` command line: every command, its flags and their help. Each
//! command's flags map onto the typed settings of the library that runs it
//! (`settings.rs`). The flags are grouped by area: the DDS nodes (`nodes`), bags
//! (`bags`), the offline lab (`lab`), and the value parsers they share
//! (`validators`).

use clap::{Parser, Subcommand};

mod bags;
mod lab;
mod nodes;
mod validators;

pub use bags::{
    BagCheckArgs, BagCommand, BagExportArgs, BagInfoArgs, BagRecoverArgs, DemosArgs,
    PoseSourceArgs, ScenarioCommand, ScenarioFromBagArgs,
};
pub use lab::{
    Algo, BenchArgs, BenchWhich, EvalArgs, ExperimentArgs, ExperimentCommand, InitArg, Preset,
    ReconstructArgs, SimArgs, TrainExpertArgs, ZooArgs,
};
pub use nodes::{DemoArgs, GoalsOut, ObserveArgs, ReplayArgs, SwarmArgs, TwinArgs};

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
    /// Scenario files: write one for a recorded swarm
    #[command(subcommand)]
    Scenario(ScenarioCommand),
    /// Reconstruct a swarm's behaviour from bags with MA-GAIL, BC or PS-AIRL
    Reconstruct(ReconstructArgs),
    /// Fly a model on the twin, side by side with a bag or the live swarm
    Replay(ReplayArgs),
    /// The twin simulator node: /twin/cf{i}/goal_pose in, /twin/cf{i}/pose out
    Twin(TwinArgs),
    /// Run a swarm (scripted, random, a zoo member, an expert or a model) in the
    /// control layer and print its true return beside the random swarm's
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

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    use super::Cli;

    /// The help of every command that takes a controller names every member of
    /// the zoo.
    #[test]
    fn controller_help_lists_the_zoo() {
        let mut cli = Cli::command();
        for command in ["sim", "demos", "swarm"] {
            let sub = cli.find_subcommand_mut(command).unwrap();
            let help = sub.render_long_help().to_string();
            for member in swarm_sim::zoo::MEMBERS {
                assert!(
                    help.contains(&format!("`{}`", member.name)),
                    "{command} --help lacks {}:\n{help}",
                    member.name
                );
            }
        }
    }
}
