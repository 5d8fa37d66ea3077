//! swarmtwin's nodes and command line. `main.rs` only parses and maps the outcome
//! to an exit code; each command is a function here.

pub mod bags_cmd;
pub mod bench;
pub mod bench_observer;
pub mod bench_replay;
pub mod cli;
pub mod demo;
pub mod eval;
pub mod experiment;
pub mod figures;
pub mod model_io;
pub mod observe;
pub mod plot;
pub mod reconstruct;
pub mod replay;
pub mod ros;
pub mod shipped;
pub mod sim;
pub mod swarm;
pub mod train;
pub mod twin;

use std::process::ExitCode;

use cli::{BagCommand, Cli, Command, ExperimentCommand};

/// Exit code for errors in the user's input or environment.
pub const EXIT_ERROR: u8 = 1;

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Sim(args) => sim::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Demo(args) => demo::run(&args),
        Command::Swarm(args) => swarm::run(&args),
        Command::Observe(args) => observe::run(&args),
        Command::Bag(BagCommand::Info(args)) => bags_cmd::info(&args),
        Command::Bag(BagCommand::Check(args)) => bags_cmd::check(&args),
        Command::Bag(BagCommand::Recover(args)) => bags_cmd::recover(&args),
        Command::Reconstruct(args) => reconstruct::run(&args),
        Command::Replay(args) => replay::run(&args),
        Command::Twin(args) => twin::run(&args),
        Command::TrainExpert(args) => train::run(&args),
        Command::Demos(args) => bags_cmd::demos(&args),
        Command::Eval(args) => eval::run(&args),
        Command::Experiment(ExperimentCommand::Paper(args)) => experiment::paper(&args),
        Command::Experiment(ExperimentCommand::Sweep(args)) => experiment::sweep(&args),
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

/// A process's peak resident memory (VmHWM) in MiB, from `/proc/{process}/status`
/// (`process` is a pid or `self`); none where there is no such file.
pub(crate) fn peak_rss_mib(process: &str) -> Option<f64> {
    let status = std::fs::read_to_string(format!("/proc/{process}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// The `q` quantile (0 to 1) of ascending `sorted`, nearest rank; NaN when empty.
pub(crate) fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[k.min(sorted.len() - 1)]
}
