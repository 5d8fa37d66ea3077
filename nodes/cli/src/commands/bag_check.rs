//! `swarmtwin bag check`: every record read, the poses ingested, and what was
//! found; exit 1 when no complete demonstration can be made, or when the
//! timing or the episodes are in doubt, saying why and what to pin.

use std::path::PathBuf;

use clap::Args;
use swarm_ingest::load::{doubts_text, why_none};
use swarm_lab::bag_check;
use swarm_sim::Scenario;

use super::flags::PoseSourceArgs;
use super::print_report;

/// `swarmtwin bag check`
#[derive(Debug, Args)]
pub struct BagCheckArgs {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// The scenario the bag was recorded in (grid, episode length, entities).
    #[arg(long)]
    pub scenario: String,
    /// Where robot poses come from.
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// Print one JSON object on stdout instead of a report.
    #[arg(long)]
    pub json: bool,
}

/// Runs `swarmtwin bag check` and prints what it returns.
pub fn run(a: BagCheckArgs) -> anyhow::Result<()> {
    let scenario = Scenario::resolve(&a.scenario)?;
    let report = bag_check::check_bag(&a.bag, &scenario, &a.source.into())?;
    print_report(a.json, &report, bag_check::report_text)?;
    if !report.quality.doubts.is_empty() {
        anyhow::bail!("{}: {}", report.bag, doubts_text(&report.quality.doubts));
    }
    if report.demonstrations == 0 {
        anyhow::bail!("{}: {}", report.bag, why_none(&report.quality));
    }
    Ok(())
}
