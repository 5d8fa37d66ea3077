//! `swarmtwin replay`: flies a learned policy on the twin, side by side with the
//! swarm it learned from. At each control step it reads the twin's poses, builds
//! the policy's observation from the cells they stand in, and publishes the next
//! goal of every drone: one PoseArray on `{namespace}/goals` (`poses[i]` for
//! `cf{i+1}`), or with `--goals per-drone` a PoseStamped on each
//! `{namespace}/cf{i}/goal_pose`; again every 100 ms, so that the twin's watchdog
//! knows replay is alive. Each episode starts from the recorded episode's
//! initial cells (`--bag`) or the live swarm's current cells (`--live`): replay
//! flies the twin there first.
//!
//! It publishes `/compare/metrics` (both swarms' true return so far, the distance
//! between their feature distributions, their coverage overlap) and `/viz/markers`
//! (arena, entities, both swarms and their trails), and writes a report: JSON and
//! PNG plots (traces side by side, coverage heat maps, the metrics over time).

/// The log target of progress lines, which `--quiet` hides (warnings stay).
pub const PROGRESS: &str = concat!(module_path!(), "::progress");

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;
use serde::{Deserialize, Serialize};
use swarm_learn::model::PolicyModel;
use swarm_models::model_io::load_model;
use swarm_msgs::topics::namespace;
use swarm_ros as ros;
use swarm_sim::Scenario;

mod announced;
pub mod bench;
mod figures;
mod fly;
mod link;
mod messages;
mod metrics;
mod plan;
mod report;

pub use link::GoalPublisher;
pub use metrics::{RunningComparison, StepMetrics, feature_distance};
pub use plan::{Planner, distinct_cells, next_goals, safe_goals};
pub use report::{Against, Behaviour, EpisodeReport, InMetres, ReplayReport, summary_text};

use fly::{fly, targets};
use report::summarise;

/// How replay publishes its goals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum GoalMode {
    /// `{namespace}/cf{i}/goal_pose`, PoseStamped, one per drone.
    PerDrone,
    /// `{namespace}/goals`, one PoseArray, `poses[i]` for `cf{i+1}`.
    Swarm,
}

impl GoalMode {
    /// The name on the command line (and in reports).
    pub fn name(self) -> &'static str {
        match self {
            Self::PerDrone => "per-drone",
            Self::Swarm => "swarm",
        }
    }
}

impl std::fmt::Display for GoalMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What `swarmtwin replay` flies.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The model folder to fly (unless `model_topic` announces it).
    pub model: std::path::PathBuf,
    /// A topic on which the model folder is announced (`std_msgs/msg/String`,
    /// latched): wait for it and fly that folder.
    pub model_topic: Option<String>,
    /// Fly side by side with the episodes of this bag.
    pub bag: Option<std::path::PathBuf>,
    /// Fly side by side with the live swarm instead.
    pub live: bool,
    /// Where the bag's robot poses come from.
    pub source: swarm_ingest::PoseSource,
    /// The scenario (default: the one the model's card names).
    pub scenario: Option<String>,
    /// Namespace of the twin's topics.
    pub namespace: String,
    /// Episodes to fly.
    pub episodes: u64,
    /// Simulated seconds per wall second (the twin's).
    pub time_scale: f64,
    /// Report folder.
    pub out: std::path::PathBuf,
    /// Seed of the policy's random choices.
    pub seed: u64,
    /// How the goals go out.
    pub goals: GoalMode,
}

/// `swarmtwin replay`: waits for the model announced on `model_topic` where
/// one is named, then flies it.
pub fn run(args: &Settings) -> anyhow::Result<ReplayReport> {
    match &args.model_topic {
        Some(topic) => {
            let model = announced::wait_for_model(topic)?;
            replay(&Settings {
                model,
                model_topic: None,
                ..args.clone()
            })
        }
        None => replay(args),
    }
}

/// Loads the model and the scenario it must fly, refusing a mismatch before
/// anything is sent.
fn model_and_scenario(args: &Settings) -> anyhow::Result<(PolicyModel, Scenario)> {
    let model = load_model(&args.model)?;
    let name = args
        .scenario
        .clone()
        .unwrap_or_else(|| model.card.scenario.clone());
    let scenario = Scenario::resolve(&name).with_context(|| {
        format!(
            "the model in {} was trained for `{}`; pass that scenario's file with --scenario",
            args.model.display(),
            model.card.scenario
        )
    })?;
    model.check(&scenario).with_context(|| {
        format!(
            "refusing to fly {} on the {} twin: nothing was sent",
            args.model.display(),
            scenario.name
        )
    })?;
    Ok((model, scenario))
}

/// Flies the replay and writes the report folder: `report.json`, the figures,
/// `summary.md`.
fn replay(args: &Settings) -> anyhow::Result<ReplayReport> {
    let default_source =
        swarm_ingest::PoseSource::PoseTopics(swarm_msgs::topics::POSE_PATTERN.into());
    if args.live && args.source != default_source {
        anyhow::bail!(
            "--live follows the swarm on {}; --topics, --tf and --odom name the robots of a --bag",
            swarm_msgs::topics::POSE_PATTERN
        );
    }
    let (model, scenario) = model_and_scenario(args)?;
    let ns = namespace(&args.namespace)?;
    let targets = targets(args, &scenario)?;
    if std::fs::read_dir(&args.out).is_ok_and(|mut d| d.next().is_some()) {
        anyhow::bail!(
            "report folder {} already holds files; choose another --out (nothing is overwritten)",
            args.out.display()
        );
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating the report folder {}", args.out.display()))?;
    let runtime = ros::runtime()?;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    runtime.spawn(async move {
        ros::shutdown_signal().await;
        flag.store(true, Ordering::Relaxed);
    });
    let flown = runtime.block_on(fly(args, &scenario, &model, &ns, targets, stop.clone()))?;
    let report = summarise(args, &scenario, &flown, stop.load(Ordering::Relaxed))?;
    std::fs::write(
        args.out.join("report.json"),
        serde_json::to_string_pretty(&report)?,
    )
    .with_context(|| format!("writing {}", args.out.join("report.json").display()))?;
    figures::figures(&args.out, &scenario, &report, &flown)?;
    let summary = args.out.join("summary.md");
    std::fs::write(&summary, format!("```\n{}```\n", summary_text(&report)))
        .with_context(|| format!("writing {}", summary.display()))?;
    Ok(report)
}
