//! `swarmtwin experiment paper|sweep|zoo`: the paper's evaluation, the sweeps and
//! the zoo, each writing its figures, `results.md` and `results.json`.

use std::path::PathBuf;

use clap::{Args, Subcommand};
use swarm_lab::experiment;

/// `swarmtwin experiment ...`
#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The paper's Figures 1-4 from scratch: MA-GAIL, BC and PS-AIRL on 400
    /// demonstrations, PNG plots, results.md and results.json
    Paper(ExperimentArgs),
    /// MA-GAIL over 200-500 demonstrations, expert noise 0/0.25/0.5, and
    /// ablations of each of its ideas
    Sweep(ExperimentArgs),
    /// Every zoo controller as a hidden swarm: MA-GAIL (400 and 200
    /// demonstrations), BC and PS-AIRL, normalised against the controller
    Zoo(ZooArgs),
}

/// `swarmtwin experiment zoo`
#[derive(Debug, Args)]
pub struct ZooArgs {
    /// The settings every experiment takes.
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Zoo controllers, comma-separated (default: every one that flies in each
    /// chosen scenario: aggregation `scripted`, `patrol`, `timer`; homing
    /// `scripted`, `convoy`, `persistent`; obstacle avoidance `scripted`,
    /// `sweeper`, `wanderer`).
    #[arg(long, value_delimiter = ',')]
    pub controllers: Option<Vec<String>>,
}

/// `swarmtwin experiment paper|sweep`
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// Folder for the plots, results.md, results.json and the trained models.
    #[arg(long)]
    pub out: PathBuf,
    /// Scenarios, comma-separated (default: all three).
    #[arg(long, value_delimiter = ',')]
    pub scenarios: Option<Vec<String>>,
    /// Small budgets (100 demonstrations, 1,500 learner episodes, `zoo` 1,000,
    /// 50 evaluation episodes, one seed): a check in minutes, not the paper's
    /// setting.
    #[arg(long)]
    pub quick: bool,
    /// Training seeds, 1 to N (default: 3 for paper and zoo, 1 for sweep).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub seeds: Option<u64>,
    /// Learners trained at a time (default: the machine's cores over the two
    /// threads a learner keeps busy, at least 1; `paper` 1, so that its
    /// training times are of a learner alone). Results do not depend on it:
    /// each learner is fixed by its seed.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=256))]
    pub jobs: Option<u64>,
}

impl ExperimentArgs {
    fn settings(self, controllers: Option<Vec<String>>) -> experiment::Settings {
        experiment::Settings {
            out: self.out,
            scenarios: self.scenarios,
            quick: self.quick,
            seeds: self.seeds,
            controllers,
            jobs: self.jobs.map(|j| j as usize),
        }
    }
}

/// Runs `swarmtwin experiment paper|sweep|zoo` and prints what it returns.
pub fn run(command: ExperimentCommand) -> anyhow::Result<()> {
    let published = match command {
        ExperimentCommand::Paper(a) => experiment::paper(&a.settings(None))?,
        ExperimentCommand::Sweep(a) => experiment::sweep(&a.settings(None))?,
        ExperimentCommand::Zoo(a) => experiment::zoo(&a.experiment.settings(a.controllers))?,
    };
    println!("{}", published.line());
    Ok(())
}
