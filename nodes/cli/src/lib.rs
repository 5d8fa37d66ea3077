//! The `swarmtwin` command line. `main.rs` parses and maps the outcome to an exit
//! code; [`run`] hands each command's settings to the library that runs it: the
//! nodes under `nodes/`, the offline lab in `crates/lab`, `demo` and `bench` here.

pub mod args;
pub mod bench;
pub mod demo;
mod interrupt;
pub mod logging;
mod settings;

use std::process::ExitCode;

use args::{BagCommand, Cli, Command, ExperimentCommand, ScenarioCommand};

/// Exit code for errors in the user's input or environment.
pub const EXIT_ERROR: u8 = 1;

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    use swarm_lab::{bag_check, bag_export, bags_cmd, eval, experiment};
    use swarm_lab::{scenario_cmd, sim, train};
    use swarm_reconstruction as reconstruct;
    match cli.command {
        Command::Sim(args) => sim::run(&args.into()),
        Command::Bench(args) => bench::run(&args),
        Command::Demo(args) => demo::run(&args),
        Command::Swarm(args) => swarm_blackbox::run(&args.into()),
        Command::Observe(args) => swarm_observer::run(&args.into()),
        Command::Bag(BagCommand::Info(args)) => bags_cmd::info(&args.into()),
        Command::Bag(BagCommand::Check(args)) => bag_check::check(&args.into()),
        Command::Bag(BagCommand::Recover(args)) => bags_cmd::recover(&args.into()),
        Command::Bag(BagCommand::Export(args)) => bag_export::export(&args.into()),
        Command::Scenario(ScenarioCommand::FromBag(args)) => scenario_cmd::from_bag(&args.into()),
        Command::Reconstruct(args) if args.node => swarm_reconstruct::run(&args.into()),
        Command::Reconstruct(args) => reconstruct::run(&args.into()),
        Command::Replay(args) => swarm_replay::run(&args.into()),
        Command::Twin(args) => swarm_twin::run(&args.into()),
        Command::TrainExpert(args) => train::run(&args.into()),
        Command::Demos(args) => bags_cmd::demos(&args.into()),
        Command::Eval(args) => eval::run(&args.into()),
        Command::Experiment(ExperimentCommand::Paper(args)) => experiment::paper(&args.into()),
        Command::Experiment(ExperimentCommand::Sweep(args)) => experiment::sweep(&args.into()),
        Command::Experiment(ExperimentCommand::Zoo(args)) => experiment::zoo(&args.into()),
    }
}

/// Maps an outcome to the process exit code, printing any error on one line.
pub fn exit_code(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(EXIT_ERROR)
        }
    }
}

/// Parses `args` (the program name first); usage errors print one line and exit
/// 1, `--help` and `--version` print and exit 0.
pub fn parse(args: impl IntoIterator<Item = std::ffi::OsString>) -> Result<Cli, ExitCode> {
    use clap::Parser;
    use clap::error::ErrorKind;
    match Cli::try_parse_from(args) {
        Ok(cli) => Ok(cli),
        Err(err) => match err.kind() {
            ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                // Printing help can only fail on a closed stdout; nothing to add then.
                let _ = err.print();
                Err(
                    if err.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                        ExitCode::from(EXIT_ERROR)
                    } else {
                        ExitCode::SUCCESS
                    },
                )
            }
            _ => {
                // clap's first paragraph says what is wrong; the rest is usage.
                let rendered = err.render().to_string();
                let first: Vec<&str> = rendered
                    .lines()
                    .skip_while(|l| l.trim().is_empty())
                    .take_while(|l| !l.trim().is_empty())
                    .map(str::trim)
                    .collect();
                eprintln!("{} (see `swarmtwin --help`)", first.join(" "));
                Err(ExitCode::from(EXIT_ERROR))
            }
        },
    }
}
