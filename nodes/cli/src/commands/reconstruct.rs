//! `swarmtwin reconstruct`: bags in, a reconstructed policy out; with `--node`,
//! as the ROS 2 node that publishes its progress and the model folder.

use std::path::PathBuf;

use clap::Args;
use swarm_reconstruction::{self as reconstruct, Algo, Preset};

use super::flags::{PoseSourceArgs, positive_seconds};
use super::print_report;

/// `swarmtwin reconstruct`
#[derive(Debug, Args)]
pub struct ReconstructArgs {
    /// Bags to learn from (repeat for several).
    #[arg(long = "bag", required_unless_present = "resume")]
    pub bags: Vec<PathBuf>,
    /// Scenario the bags were recorded in: aggregation, homing,
    /// obstacle_avoidance, or a scenario .toml file.
    #[arg(long, required_unless_present = "resume")]
    pub scenario: Option<String>,
    /// Algorithm.
    #[arg(long, value_enum, default_value_t = Algo::MaGail)]
    pub algo: Algo,
    /// Demonstrations to use (the first N complete episodes).
    #[arg(long, default_value_t = 400, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub demos: u64,
    /// Learner episodes (MA-GAIL, PS-AIRL; rounded up to whole rollouts of 32).
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    pub episodes: u64,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The model folder to write.
    #[arg(long, required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the MA-GAIL run in this folder from its last checkpoint (every
    /// other setting comes from the checkpoint; its bags are read again).
    #[arg(long, conflicts_with_all = ["bags", "scenario", "algo", "demos", "episodes", "seed", "out", "config", "preset"])]
    pub resume: Option<PathBuf>,
    /// Seconds between checkpoints (MA-GAIL).
    #[arg(long, default_value_t = 120.0, value_parser = positive_seconds)]
    pub checkpoint_every_s: f64,
    /// Settings MA-GAIL and PS-AIRL start from.
    #[arg(long, value_enum, default_value_t = Preset::Swarmtwin)]
    pub preset: Preset,
    /// Algorithm settings (TOML; any field of the algorithm's config, over the
    /// preset; `--episodes` wins over the file's).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Where robot poses come from in the bags.
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// Memory cues the learner observes besides the current state, comma
    /// separated: `visited` (which neighbouring cells it stood on this episode),
    /// `time` (the fraction of the episode elapsed), `last_move` (its last
    /// move); over the scenario's `agents.memory`. For swarms whose
    /// controllers keep state; the model's card records them.
    #[arg(long, value_delimiter = ',', value_name = "CUES", value_parser = crate::commands::flags::memory_cue)]
    pub memory: Vec<swarm_sim::MemoryCue>,
    /// Print one JSON object on stdout instead of a line.
    #[arg(long)]
    pub json: bool,
    /// Runs as the ROS 2 node swarmtwin_reconstruct, publishing progress on
    /// /reconstruct/status and the model folder, latched, on /reconstruct/model.
    #[arg(long)]
    pub node: bool,
    /// With --node: seconds to stay up once the model is announced, for late
    /// subscribers (default: until ctrl-c or SIGTERM).
    #[arg(long, value_name = "SECONDS", requires = "node", value_parser = crate::commands::flags::non_negative_seconds)]
    pub linger: Option<f64>,
}

impl ReconstructArgs {
    fn settings(self) -> reconstruct::Settings {
        reconstruct::Settings {
            bags: self.bags,
            scenario: self.scenario,
            algo: self.algo,
            demos: self.demos,
            episodes: self.episodes,
            seed: self.seed,
            out: self.out,
            resume: self.resume,
            checkpoint_every_s: self.checkpoint_every_s,
            preset: self.preset,
            config: self.config,
            source: self.source.into(),
            memory: dedup(self.memory),
            interrupt: Some(crate::interrupt::checkpoint_on_interrupt),
            progress: None,
        }
    }
}

/// `cues` with each listed once, in the order first given.
fn dedup(cues: Vec<swarm_sim::MemoryCue>) -> Vec<swarm_sim::MemoryCue> {
    let mut out = Vec::with_capacity(cues.len());
    for c in cues {
        if !out.contains(&c) {
            out.push(c);
        }
    }
    out
}

/// Runs `swarmtwin reconstruct` and prints what it returns.
pub fn run(a: ReconstructArgs) -> anyhow::Result<()> {
    let json = a.json;
    let show = |report: &reconstruct::ReconstructReport| {
        print_report(json, report, |r| format!("{}\n", reconstruct::text(r)))
    };
    if a.node {
        let settings = swarm_reconstruct::Settings {
            linger_s: a.linger,
            reconstruction: a.settings(),
        };
        return swarm_reconstruct::run(&settings, show);
    }
    show(&reconstruct::reconstruct(&a.settings())?)
}
