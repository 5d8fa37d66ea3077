//! The `swarmtwin` binary: parse, run, map the outcome to an exit code.

use std::process::ExitCode;

fn main() -> ExitCode {
    match swarm_nodes::parse(std::env::args_os()) {
        Ok(cli) => swarm_nodes::exit_code(swarm_nodes::run(cli)),
        Err(code) => code,
    }
}
