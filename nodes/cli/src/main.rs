//! The `swarmtwin` binary: parse, run, map the outcome to an exit code.

use std::process::ExitCode;

/// Training allocates and frees megabyte-sized tensors on every operation; the
/// system allocator hands them back to the kernel each time, mimalloc keeps them.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    quiet_on_closed_pipe();
    match swarmtwin::parse(std::env::args_os()) {
        Ok(cli) => swarmtwin::exit_code(swarmtwin::run(cli)),
        Err(code) => code,
    }
}

/// `swarmtwin bag check BAG | head` closes stdout early; Rust ignores SIGPIPE, so
/// the next `println!` panics. Exit quietly instead, as a Unix tool does (141 is
/// what a shell reports for a process killed by SIGPIPE). Any other panic keeps
/// the default report.
fn quiet_on_closed_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}
