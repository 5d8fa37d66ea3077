//! The `swarmtwin` command line, a file per command: its flags (whose doc
//! comments are the help text), the call into the library that does the work,
//! and the printing of what it returns. [`flags`] holds what several commands
//! share.

use clap::{Parser, Subcommand};
use serde::Serialize;

pub mod bag_check;
pub mod bag_export;
pub mod bag_info;
pub mod bag_recover;
pub mod bench;
pub mod demo;
pub mod demos;
pub mod eval;
pub mod experiment;
pub mod flags;
pub mod observe;
pub mod reconstruct;
pub mod replay;
pub mod scenario_from_bag;
pub mod sim;
pub mod swarm;
pub mod train_expert;
pub mod twin;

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
    Demo(demo::DemoArgs),
    /// The black-box swarm node: a hidden controller flying the motion layer and
    /// publishing /cf{i}/pose, /arena/entities and /arena/episode
    Swarm(swarm::SwarmArgs),
    /// The observer node: records pose topics to a rosbag2 MCAP bag
    Observe(observe::ObserveArgs),
    /// What a bag holds, and whether it is sound
    #[command(subcommand)]
    Bag(BagCommand),
    /// Scenario files: write one for a recorded swarm
    #[command(subcommand)]
    Scenario(ScenarioCommand),
    /// Reconstruct a swarm's behaviour from bags with MA-GAIL, BC or PS-AIRL
    Reconstruct(reconstruct::ReconstructArgs),
    /// Fly a model on the twin, side by side with a bag or the live swarm
    Replay(replay::ReplayArgs),
    /// The twin simulator node: /twin/cf{i}/goal_pose in, /twin/cf{i}/pose out
    Twin(twin::TwinArgs),
    /// Run a swarm (scripted, random, a zoo member, an expert or a model) in the
    /// control layer and print its true return beside the random swarm's
    Sim(sim::SimArgs),
    /// Train a PS-MAPPO expert for a scenario until its return plateaus
    TrainExpert(train_expert::TrainExpertArgs),
    /// Write a demonstration pool as a bag, exactly as the observer records a swarm
    Demos(demos::DemosArgs),
    /// True-reward evaluation of a model, normalised against random and expert
    Eval(eval::EvalArgs),
    /// The paper's evaluation and the sweeps
    #[command(subcommand)]
    Experiment(experiment::ExperimentCommand),
    /// Benchmarks; with no argument, all of them as one JSON object
    Bench(bench::BenchArgs),
}

/// `swarmtwin bag ...`
#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Topics, types, counts and duration of a bag
    Info(bag_info::BagInfoArgs),
    /// Validate a bag and report gaps, jumps, dropped robots and bad values;
    /// exit 1 where no demonstration is complete, or where the timing or the
    /// episodes are in doubt (each doubt says what to pin)
    Check(bag_check::BagCheckArgs),
    /// Repair a bag whose recorder died: complete files and a fresh
    /// metadata.yaml from every intact record (the originals are kept)
    Recover(bag_recover::BagRecoverArgs),
    /// Write a bag's ingested demonstrations as CSV or JSON (episode, step,
    /// agent, cell, inferred action, quality flags), for pandas or numpy
    Export(bag_export::BagExportArgs),
}

/// `swarmtwin scenario ...`
#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// Write a scenario file for a recorded swarm: robots, grid and arena, fixed
    /// entities, control period, phase and episode length, read from its poses;
    /// the reward is left for you to choose
    FromBag(scenario_from_bag::ScenarioFromBagArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Sim(a) => sim::run(a),
        Command::Bench(a) => bench::run(&a),
        Command::Demo(a) => demo::run(&a),
        Command::Swarm(a) => swarm::run(a),
        Command::Observe(a) => observe::run(a),
        Command::Bag(BagCommand::Info(a)) => bag_info::run(a),
        Command::Bag(BagCommand::Check(a)) => bag_check::run(a),
        Command::Bag(BagCommand::Recover(a)) => bag_recover::run(a),
        Command::Bag(BagCommand::Export(a)) => bag_export::run(a),
        Command::Scenario(ScenarioCommand::FromBag(a)) => scenario_from_bag::run(a),
        Command::Reconstruct(a) => reconstruct::run(a),
        Command::Replay(a) => replay::run(a),
        Command::Twin(a) => twin::run(a),
        Command::TrainExpert(a) => train_expert::run(a),
        Command::Demos(a) => demos::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Experiment(c) => experiment::run(c),
    }
}

/// Prints `value` as one line of JSON on stdout.
pub(crate) fn print_json(value: &impl Serialize) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string(value)?);
    Ok(())
}

/// Prints a command's report on stdout: one line of JSON with `--json`, else
/// as `text` lays it out for a reader.
pub(crate) fn print_report<T: Serialize>(
    json: bool,
    report: &T,
    text: impl FnOnce(&T) -> String,
) -> anyhow::Result<()> {
    if json {
        print_json(report)
    } else {
        print!("{}", text(report));
        Ok(())
    }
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
