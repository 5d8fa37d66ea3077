//! The `swarmtwin` command line. `main.rs` parses and maps the outcome to an exit
//! code; each command is a file of [`commands`], which calls the library that
//! does the work (the nodes under `nodes/`, the lab and the runtime libraries
//! under `crates/`) and prints what it returns.

pub mod commands;
mod interrupt;
pub mod logging;

use std::process::ExitCode;

pub use commands::{Cli, run};

/// Exit code for errors in the user's input or environment.
pub const EXIT_ERROR: u8 = 1;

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
