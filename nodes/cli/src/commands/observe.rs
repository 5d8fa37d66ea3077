//! `swarmtwin observe`: the observer node, recording pose topics to a bag.

use std::path::PathBuf;

use clap::Args;

use super::flags::{positive_seconds_any, quiet_logs};
use super::print_report;

/// `swarmtwin observe`.
#[derive(Debug, Args)]
pub struct ObserveArgs {
    /// The bag folder to write. A folder that holds a bag already (a restart after
    /// a crash) is recovered and continued in new files, never overwritten.
    #[arg(long)]
    pub out: PathBuf,
    /// Topics to record: ROS names where `*` stands for any part of a name
    /// between slashes; repeat the flag or separate with commas.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "/cf*/pose,/cf*/odom,/poses,/tf,/arena/*"
    )]
    pub topics: Vec<String>,
    /// Stop after this many seconds (else at SIGINT or SIGTERM).
    #[arg(long = "duration", value_parser = positive_seconds_any)]
    pub duration_s: Option<f64>,
    /// Stop once no message has arrived for this many seconds after the first
    /// one: the swarm has flown its episodes and gone quiet.
    #[arg(long = "until-idle", value_parser = positive_seconds_any)]
    pub until_idle_s: Option<f64>,
    /// Start a new .mcap file once the current one reaches this many MB.
    #[arg(long = "max-bag-size", value_parser = positive_seconds_any)]
    pub max_bag_size_mb: Option<f64>,
    /// Start a new .mcap file once the current one spans this many seconds.
    #[arg(long = "max-bag-duration", value_parser = positive_seconds_any)]
    pub max_bag_duration_s: Option<f64>,
    /// Seconds between live status lines on stderr.
    #[arg(long = "status-every", default_value_t = 2.0, value_parser = positive_seconds_any)]
    pub status_every_s: f64,
    /// No live lines (errors and warnings still go to stderr).
    #[arg(long)]
    pub quiet: bool,
    /// Print the final summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `swarmtwin observe` and prints what it returns.
pub fn run(a: ObserveArgs) -> anyhow::Result<()> {
    quiet_logs(a.quiet);
    let json = a.json;
    let settings = swarm_observer::Settings {
        out: a.out,
        topics: a.topics,
        duration_s: a.duration_s,
        until_idle_s: a.until_idle_s,
        max_bag_size_mb: a.max_bag_size_mb,
        max_bag_duration_s: a.max_bag_duration_s,
        status_every_s: a.status_every_s,
    };
    swarm_observer::run(&settings, |report| {
        print_report(json, report, swarm_observer::summary_text)
    })
}
