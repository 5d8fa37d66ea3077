//! `swarmtwin bag export`: a bag's demonstrations as CSV or JSON.

use std::path::PathBuf;

use clap::Args;
use swarm_lab::bag_export;

use super::flags::PoseSourceArgs;

/// `swarmtwin bag export`
#[derive(Debug, Args)]
pub struct BagExportArgs {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// The scenario the bag was recorded in (grid, episode length, entities).
    #[arg(long)]
    pub scenario: String,
    /// Where robot poses come from.
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// The file to write: its extension, .csv or .json, chooses the format (must
    /// not exist).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `swarmtwin bag export` and prints what it returns.
pub fn run(a: BagExportArgs) -> anyhow::Result<()> {
    let exported = bag_export::export(&bag_export::ExportSettings {
        bag: a.bag,
        scenario: a.scenario,
        source: a.source.into(),
        out: a.out.clone(),
    })?;
    println!("{}", bag_export::exported_line(&exported, &a.out));
    Ok(())
}
