//! Where the log facade's records go: stderr, one line each, as
//! `NAME: message` for information and `NAME: warning: message` (or `error:`,
//! `debug:`, `trace:`) otherwise, `NAME` being the node or library that wrote
//! it (`twin`, `observe`, `replay`, `reconstruct`, `swarm`, or a crate's name).
//!
//! [`LOG_ENV`] chooses what is shown, in env_logger's syntax (`warn`,
//! `swarm_twin=debug`, `info,rustdds=warn`); by default our crates' information
//! and warnings, other crates' errors, and nothing of the DDS stack's own log.

use std::io::Write as _;

/// The environment variable with the log filter.
pub const LOG_ENV: &str = "SWARMTWIN_LOG";

/// What is shown when [`LOG_ENV`] is unset.
pub const DEFAULT_FILTER: &str = "error,rustdds=off,ros2_client=off,swarm=info,swarmtwin=info";

/// Installs the logger; a second call keeps the first.
pub fn init() {
    let filter = std::env::var(LOG_ENV).unwrap_or_else(|_| DEFAULT_FILTER.to_string());
    let _ = env_logger::Builder::new()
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
        .try_init();
}

/// The name a record's `target` (a module path) is shown with.
pub fn writer_name(target: &str) -> &str {
    let krate = target.split("::").next().unwrap_or(target);
    match krate {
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
        assert_eq!(level_word(log::Level::Warn), "warning: ");
        assert_eq!(level_word(log::Level::Info), "");
    }
}
