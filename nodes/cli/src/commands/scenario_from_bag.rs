//! `swarmtwin scenario from-bag`: a scenario file for a recorded swarm.

use std::path::PathBuf;

use clap::Args;
use swarm_lab::scenario_cmd;

use super::flags::{PoseSourceArgs, grid_size, origin};

/// `swarmtwin scenario from-bag`
#[derive(Debug, Args)]
pub struct ScenarioFromBagArgs {
    /// A rosbag2 folder or a single .mcap file.
    pub bag: PathBuf,
    /// Where robot poses come from.
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// The scenario file to write (must not exist); stdout without it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The scenario's name (default: the bag's file or folder name).
    #[arg(long)]
    pub name: Option<String>,
    /// Cells along x and y, `WxH`, when the arena is larger than what the
    /// robots were seen in (default: the cells they and the fixed entities were
    /// seen in).
    #[arg(long, value_parser = grid_size)]
    pub grid: Option<(u16, u16)>,
    /// The arena's corner of least x and y in the world frame, `X,Y` metres
    /// (`-1.5,-1.5` for Crazyswarm2's centred 3 m arena), when the arena
    /// reaches beyond what the robots were seen in (default: the corner of the
    /// cells seen, or the world's origin where the cells line up with it).
    #[arg(long, value_parser = origin, allow_hyphen_values = true)]
    pub origin: Option<[f64; 2]>,
    /// Read a swarm that does not hover between moves (a flock, a formation
    /// flight) onto cells: each robot's nearest cell every control period
    /// (`[episode] timing = "sampled"`).
    #[arg(long)]
    pub discretise: bool,
    /// With --discretise: the cells' side, metres (default: the robots'
    /// median distance to their nearest neighbour, to 5 cm).
    #[arg(long, requires = "discretise")]
    pub cell: Option<f64>,
    /// With --discretise: seconds between samples (default: at most one cell
    /// per step in nine steps of ten, from the robots' speed along the axes).
    #[arg(long, requires = "discretise")]
    pub period: Option<f64>,
}

/// Runs `swarmtwin scenario from-bag` and prints what it returns.
pub fn run(a: ScenarioFromBagArgs) -> anyhow::Result<()> {
    let written = scenario_cmd::from_bag(&scenario_cmd::FromBagSettings {
        bag: a.bag,
        source: a.source.into(),
        out: a.out.clone(),
        name: a.name,
        grid: a.grid,
        origin: a.origin,
        discretise: a.discretise.then_some(scenario_cmd::Discretise {
            cell_m: a.cell,
            period_s: a.period,
        }),
    })?;
    match &a.out {
        None => print!("{}", written.text),
        Some(out) => println!("{}", scenario_cmd::written_line(out, &written.scenario)),
    }
    Ok(())
}
