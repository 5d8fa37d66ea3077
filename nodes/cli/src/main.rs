//! The `swarmtwin` binary: parse, run, map the outcome to an exit code.

use std::process::ExitCode;

/// Training allocates and frees megabyte-sized tensors on every operation; the
/// system allocator hands them back to the kernel each time, mimalloc keeps them.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    #[cfg(unix)]
    recorder_allocator();
    quiet_on_closed_pipe();
    swarmtwin::logging::init();
    match swarmtwin::parse(std::env::args_os()) {
        Ok(cli) => swarmtwin::exit_code(swarmtwin::run(cli)),
        Err(code) => code,
    }
}

/// `observe` records for hours at a steady rate, where memory kept after a
/// burst is memory a recorder never gives back: with mimalloc's defaults the
/// observer of 100 robots x 100 Hz stepped from 82 to 108 MiB after 11 minutes
/// and stayed there; purging freed pages at once and committing arenas only as
/// they are used kept it at 66 MiB (`docs/benchmarks.md`, `bench soak`).
/// mimalloc reads those options from the environment as the process starts, so
/// `observe` starts itself again with them set, unless the user set them.
/// Training, which wants the opposite, keeps the defaults.
#[cfg(unix)]
fn recorder_allocator() {
    use std::os::unix::process::CommandExt as _;
    let mut args = std::env::args_os();
    let argv0 = args.next();
    if args.next().as_deref() != Some(std::ffi::OsStr::new("observe"))
        || std::env::var_os(PURGE_DELAY).is_some()
    {
        return;
    }
    let Ok(exe) = std::env::current_exe() else {
        return;
    };
    let mut again = std::process::Command::new(exe);
    if let Some(argv0) = argv0 {
        again.arg0(argv0);
    }
    let err = again
        .args(std::env::args_os().skip(1))
        .env(PURGE_DELAY, "0")
        .env("MIMALLOC_ARENA_EAGER_COMMIT", "0")
        .exec();
    // `exec` returns only when it failed: record with the defaults.
    eprintln!(
        "observe: note: could not restart with the recorder's allocator settings ({err}); recording with mimalloc's defaults"
    );
}

/// The mimalloc option `observe` sets (milliseconds before freed pages go back).
#[cfg(unix)]
const PURGE_DELAY: &str = "MIMALLOC_PURGE_DELAY";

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
