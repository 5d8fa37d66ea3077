//! Checkpointed runs: the job saved beside a checkpoint ([`ResumeJob`]), where
//! and how often a run checkpoints ([`Checkpointing`]), and `reconstruct
//! --resume`, which continues one.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use swarm_ingest::PoseSource;
use swarm_learn::bc::BcConfig;
use swarm_learn::magail::Magail;
use swarm_msgs::topics::POSE_PATTERN;
use swarm_sim::{MemoryCue, Scenario};

use super::imitate::imitate;
use super::recipe::{Algo, Recipe};
use super::status::{Phase, Reporter};
use super::trained::{CardInfo, card_data, demos_digest, save_trained};
use super::{
    InterruptHandler, ReconstructReport, Settings, ingest_demos, report, source_card, with_memory,
};
use swarm_models::model_io::CARD;

/// What a checkpointing run was asked to do, saved as `job.json` beside the
/// checkpoint so that `--resume` can ingest the same demonstrations again.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ResumeJob {
    /// The scenario, as it was named.
    pub scenario: String,
    /// The bags, as absolute paths.
    pub bags: Vec<PathBuf>,
    /// Demonstrations asked for.
    pub demos: u64,
    /// PoseStamped topics of the robots (`*` names the robot).
    pub topics: String,
    /// `/tf` child frames of the robots, when they came from `/tf`.
    pub tf: Option<String>,
    /// Odometry topics of the robots, when they came from those.
    pub odom: Option<String>,
    /// The NamedPoseArray topic of the robots, when they came from one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poses: Option<String>,
    /// SHA-256 of the demonstrations' cells: the bags must still hold them.
    pub demonstrations_digest: String,
    /// Wall seconds trained when the checkpoint was saved.
    #[serde(default)]
    pub wall_s: f64,
    /// The memory cues the learner observes (`--memory`), over the scenario's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub memory: Vec<MemoryCue>,
}

impl ResumeJob {
    /// Where the robot poses came from.
    pub fn source(&self) -> PoseSource {
        PoseSource::from_flags(
            self.topics.clone(),
            self.tf.clone(),
            self.odom.clone(),
            self.poses.clone(),
        )
    }

    /// The job's fields for robots from `source`: `topics`, `tf`, `odom`,
    /// `poses`.
    pub(super) fn source_fields(source: &PoseSource) -> SourceFields {
        let pattern = || POSE_PATTERN.to_string();
        match source {
            PoseSource::PoseTopics(p) => (p.clone(), None, None, None),
            PoseSource::Tf(p) => (pattern(), Some(p.clone()), None, None),
            PoseSource::Odometry(p) => (pattern(), None, Some(p.clone()), None),
            PoseSource::NamedPoses(t) => (pattern(), None, None, Some(t.clone())),
        }
    }
}

/// A [`ResumeJob`]'s `topics`, `tf`, `odom` and `poses`.
pub(super) type SourceFields = (String, Option<String>, Option<String>, Option<String>);

/// Where and how often a run checkpoints, what it was asked to do, and the
/// curve of the checkpoint it continues.
pub struct Checkpointing<'a> {
    /// The run folder.
    pub run: &'a Path,
    /// Seconds between checkpoints.
    pub every_s: f64,
    /// The job, saved beside the checkpoint for `--resume`.
    pub job: ResumeJob,
    /// Installs the handler whose flag stops the run with a checkpoint.
    pub interrupt: Option<InterruptHandler>,
    /// The training curve (CSV text) of the checkpoint a resumed run continues;
    /// none for a fresh run.
    pub curve: Option<String>,
}

/// `reconstruct --resume RUN`: the job, the checkpoint and the curve come from
/// the run folder; the bags are read again and must hold the same
/// demonstrations.
pub(super) fn resume(run: &Path, args: &Settings) -> anyhow::Result<ReconstructReport> {
    if run.join(CARD).exists() {
        bail!(
            "{} already holds a finished model; nothing to resume",
            run.display()
        );
    }
    let (checkpoint, curve, job) = crate::checkpoint::load_magail_checkpoint(run)?;
    let scenario = with_memory(Scenario::resolve(&job.scenario)?, &job.memory);
    let mut reporter = Reporter::new(
        false,
        args.progress.clone(),
        &scenario.name,
        Algo::MaGail.name(),
    );
    let budget = checkpoint.state.config.episodes;
    reporter.phase(Phase::Loading, 0, budget);
    let bags = job.bags.clone();
    let recordings = ingest_demos(&bags, &scenario, &job.source(), job.demos as usize)
        .with_context(|| format!("resuming {} needs the bags it started from", run.display()))?;
    let demos = &recordings.tracks;
    if demos_digest(demos)? != job.demonstrations_digest {
        bail!(
            "the bags {} no longer hold the demonstrations this run started from; resume needs the same bags",
            bags.iter()
                .map(|b| b.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let trainer = Magail::resume(&scenario, demos, &checkpoint)?;
    let recipe = Recipe {
        algo: Algo::MaGail,
        imitation: checkpoint.state.config.clone(),
        bc: BcConfig::default(),
        seed: checkpoint.state.seed,
    };
    let card = CardInfo {
        algo: Algo::MaGail.name(),
        data: card_data(demos, source_card(&recordings))?,
        config: serde_json::to_value(&recipe.imitation)?,
    };
    let trained = imitate(
        &scenario,
        trainer,
        card,
        &recipe,
        &mut reporter,
        Some(Checkpointing {
            run,
            every_s: args.checkpoint_every_s,
            job,
            interrupt: args.interrupt,
            curve: Some(curve),
        }),
    )?;
    save_trained(run, &scenario, &trained)?;
    reporter.done(&trained, run);
    Ok(report(&scenario, Algo::MaGail, demos.len(), &trained, run))
}
