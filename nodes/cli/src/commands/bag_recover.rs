//! `swarmtwin bag recover`: a bag whose recorder died, made whole.

use std::path::PathBuf;

use clap::Args;
use swarm_lab::bags_cmd;

use super::print_report;

/// `swarmtwin bag recover`
#[derive(Debug, Args)]
pub struct BagRecoverArgs {
    /// The rosbag2 folder.
    pub bag: PathBuf,
    /// Write the recovered bag here instead, leaving BAG untouched (for a full
    /// disk, say).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout instead of a report.
    #[arg(long)]
    pub json: bool,
}

/// Runs `swarmtwin bag recover` and prints what it returns.
pub fn run(a: BagRecoverArgs) -> anyhow::Result<()> {
    let report = bags_cmd::recover(&bags_cmd::RecoverSettings {
        bag: a.bag,
        out: a.out,
    })?;
    print_report(a.json, &report, bags_cmd::recover_text)
}
