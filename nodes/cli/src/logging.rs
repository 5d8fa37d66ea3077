//! Where the log facade's records go: stderr, one line each, as
//! `NAME: message` for information and `NAME: warning: message` (or `error:`,
//! `debug:`, `trace:`) otherwise, `NAME` being the node or library that wrote
//! it (`twin`, `observe`, `replay`, `reconstruct`, `swarm`, or a crate's name).
//!
//! [`LOG_ENV`] chooses what is shown, in env_logger's syntax (`warn`,
//! `swarm_twin=debug`, `info,rustdds=warn`); by default our crates' information
//! and warnings, other crates' errors, and nothing of the DDS stack's own log.
//! A node's progress lines go to the target `CRATE::progress`, which
//! [`hide_progress`] (a command's `--quiet`) turns off whatever the filter says.

use std::io::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};

/// The environment variable with the log filter.
pub const LOG_ENV: &str = "SWARMTWIN_LOG";

/// What is shown when [`LOG_ENV`] is unset.
pub const DEFAULT_FILTER: &str = "error,rustdds=off,ros2_client=off,swarm=info,swarmtwin=info";

/// Whether progress lines are hidden.
static QUIET: AtomicBool = AtomicBool::new(false);

/// Hides the nodes' progress lines from here on (warnings and errors stay).
pub fn hide_progress() {
    QUIET.store(true, Ordering::Relaxed);
}

/// Whether a record of `target` is a progress line.
fn is_progress(target: &str) -> bool {
    target.ends_with("::progress")
}

/// env_logger's logger, without progress lines once they are hidden.
struct Console(env_logger::Logger);

impl log::Log for Console {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        !(QUIET.load(Ordering::Relaxed) && is_progress(metadata.target()))
            && self.0.enabled(metadata)
    }

    fn log(&self, record: &log::Record<'_>) {
        if self.enabled(record.metadata()) {
            self.0.log(record);
        }
    }

    fn flush(&self) {
        self.0.flush();
    }
}

/// Installs the logger; a second call keeps the first.
pub fn init() {
    let filter = std::env::var(LOG_ENV).unwrap_or_else(|_| DEFAULT_FILTER.to_string());
    let console = env_logger::Builder::new()
        .parse_filters(&filter)
        .target(env_logger::Target::Stderr)
        .format(|out, record| {
            writeln!(
                out,
                "{}: {}{}",
                writer_name(record.target()),
                level_word(record.level()),
                record.args()
            )
        })
        .build();
    let level = console.filter();
    if log::set_boxed_logger(Box::new(Console(console))).is_ok() {
        log::set_max_level(level);
    }
}

/// The name a record's `target` (a module path) is shown with.
pub fn writer_name(target: &str) -> &str {
    let krate = target.split("::").next().unwrap_or(target);
    match krate {
        "swarm_lab" if target.starts_with("swarm_lab::experiment") => "experiment",
        "swarm_lab" => "lab",
        "swarm_twin" => "twin",
        "swarm_observer" => "observe",
        "swarm_replay" => "replay",
        "swarm_reconstruct" | "swarm_reconstruction" => "reconstruct",
        "swarm_blackbox" => "swarm",
        other => other,
    }
}

fn level_word(level: log::Level) -> &'static str {
    match level {
        log::Level::Info => "",
        log::Level::Error => "error: ",
        log::Level::Warn => "warning: ",
        log::Level::Debug => "debug: ",
        log::Level::Trace => "trace: ",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_are_named_for_their_node() {
        assert_eq!(writer_name("swarm_twin::core"), "twin");
        assert_eq!(writer_name("swarm_reconstruction"), "reconstruct");
        assert_eq!(writer_name("rustdds::discovery"), "rustdds");
        assert_eq!(writer_name("swarm_lab::experiment::runner"), "experiment");
        assert!(is_progress("swarm_observer::progress"));
        assert!(!is_progress("swarm_observer::node"));
        assert_eq!(level_word(log::Level::Warn), "warning: ");
        assert_eq!(level_word(log::Level::Info), "");
    }
}
