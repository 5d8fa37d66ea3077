//! `swarmtwin bag info`: what a bag holds, as `ros2 bag info` shows it.

use std::path::PathBuf;

use clap::Args;
use swarm_lab::bags_cmd;

use super::print_report;

/// `swarmtwin bag info`
#[derive(Debug, Args)]
pub struct BagInfoArgs {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `swarmtwin bag info` and prints what it returns.
pub fn run(a: BagInfoArgs) -> anyhow::Result<()> {
    let info = bags_cmd::info(&a.bag)?;
    print_report(a.json, &info, bags_cmd::info_text)
}
