//! The `swarmtwin` binary: parse, run, map the outcome to an exit code.

use std::process::ExitCode;

/// Training allocates and frees megabyte-sized tensors on every operation; the
/// system allocator hands them back to the kernel each time, mimalloc keeps them.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    match swarm_nodes::parse(std::env::args_os()) {
        Ok(cli) => swarm_nodes::exit_code(swarm_nodes::run(cli)),
        Err(code) => code,
    }
}
