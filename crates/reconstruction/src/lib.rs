//! `swarmtwin reconstruct`: bags in, a reconstructed policy out (MA-GAIL, or the
//! paper's baselines BC and PS-AIRL).
//!
//! The reconstruction node (`swarm_reconstruct`) and the command line run it
//! alike. This crate root holds the settings and report and the fresh run;
//! `recipe` says what trains, `trained` dispatches it and writes the model
//! folder, `imitate` is the adversarial learners' loop with its `curve`,
//! `clone` is BC, `job` holds checkpoints and `--resume`, and `status` the
//! [`Progress`] a watching caller (the ROS node) receives; `checkpoint` writes
//! and reads MA-GAIL's checkpoint folder, and [`progress`] draws the bars.

pub mod auto;
mod checkpoint;
mod clone;
mod curve;
mod imitate;
mod job;
pub mod progress;
mod recipe;
mod status;
mod trained;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::Sender;

use anyhow::{Context, bail};
use serde::Serialize;
use swarm_ingest::PoseSource;
use swarm_sim::{MemoryCue, Scenario};

use swarm_ingest::{Recordings, load_recordings};
use swarm_models::model_io::CARD;

pub use job::{Checkpointing, ResumeJob};
pub use recipe::{Algo, DEFAULT_EPISODES, Preset, Recipe};
pub use status::{Phase, Progress};
pub use trained::{CurvePlot, Trained, demos_digest, save_trained, train};

use job::resume;
use status::Reporter;
use trained::train_checkpointed;

/// What `reconstruct --json` prints.
#[derive(Debug, Serialize)]
pub struct ReconstructReport {
    /// Scenario.
    pub scenario: String,
    /// Algorithm.
    pub algo: &'static str,
    /// Demonstrations used.
    pub demos: usize,
    /// Learner episodes (0 for BC, which never flies while it learns).
    pub episodes: u64,
    /// Wall time, seconds.
    pub wall_time_s: f64,
    /// True return of the last rollouts (the scenario's reward, never trained
    /// on); NaN for BC.
    pub final_true_return: f64,
    /// Learner episodes of the snapshot kept (the one whose swarm flew closest
    /// to the demonstrations).
    pub selected_episode: u64,
    /// Its behaviour distance to the demonstrations.
    pub selected_distance: f64,
    /// How it chooses actions (`greedy` or `sample`).
    pub action_selection: String,
    /// The model folder.
    pub out: String,
    /// With `--algo auto`: every candidate and the one kept.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub selection: Option<Box<auto::Selection>>,
}

/// Installs a handler for SIGINT and SIGTERM and returns the flag it sets; a
/// checkpointing run calls it when it starts, then saves and stops once the
/// flag is up.
pub type InterruptHandler = fn() -> Arc<AtomicBool>;

/// What `swarmtwin reconstruct` learns from, and how.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Bags to learn from.
    pub bags: Vec<PathBuf>,
    /// The scenario the bags were recorded in (not for a resumed run).
    pub scenario: Option<String>,
    /// Algorithm.
    pub algo: Algo,
    /// Demonstrations to use (the first N complete episodes).
    pub demos: u64,
    /// Learner episodes (MA-GAIL, PS-AIRL).
    pub episodes: u64,
    /// Seed.
    pub seed: u64,
    /// The model folder to write (not for a resumed run).
    pub out: Option<PathBuf>,
    /// Continue the MA-GAIL run in this folder from its last checkpoint.
    pub resume: Option<PathBuf>,
    /// Seconds between checkpoints (MA-GAIL).
    pub checkpoint_every_s: f64,
    /// Settings MA-GAIL and PS-AIRL start from.
    pub preset: Preset,
    /// Algorithm settings (TOML) over the preset.
    pub config: Option<PathBuf>,
    /// Where robot poses come from in the bags.
    pub source: PoseSource,
    /// Memory cues the learner observes, over the scenario's `agents.memory`
    /// (empty: the scenario's own).
    pub memory: Vec<MemoryCue>,
    /// Called when a checkpointing run starts (none: ctrl-c stops at once).
    pub interrupt: Option<InterruptHandler>,
    /// Where to send a [`Progress`] when each phase starts, after every
    /// training iteration and when the model is written (none: the progress
    /// bar alone).
    pub progress: Option<Sender<Progress>>,
}

/// Runs a reconstruction.
pub fn reconstruct(args: &Settings) -> anyhow::Result<ReconstructReport> {
    if let Some(run) = &args.resume {
        return resume(run, args);
    }
    let (Some(name), Some(out)) = (&args.scenario, &args.out) else {
        bail!("reconstruct needs --scenario and --out (or --resume DIR)");
    };
    if args.algo == Algo::Auto && !args.memory.is_empty() {
        bail!(
            "--algo auto tries the learners with and without memory cues itself; leave out --memory"
        );
    }
    let scenario = with_memory(Scenario::resolve(name)?, &args.memory);
    let mut reporter = Reporter::new(
        false,
        args.progress.clone(),
        &scenario.name,
        args.algo.name(),
    );
    if out.join(CARD).exists() {
        bail!(
            "{} already holds a model; choose another --out (nothing was overwritten)",
            out.display()
        );
    }
    if out.join(swarm_models::model_io::CHECKPOINT).exists() {
        bail!(
            "{} holds an unfinished run; continue it with `reconstruct --resume {}` or choose another --out",
            out.display(),
            out.display()
        );
    }
    let recipe = Recipe::from_args(
        args.algo,
        args.preset,
        args.config.as_deref(),
        args.episodes,
        args.seed,
    )?;
    reporter.phase(Phase::Loading, 0, budget(&recipe));
    let mut bags = Vec::new();
    for bag in &args.bags {
        let full = std::fs::canonicalize(bag)
            .with_context(|| format!("{}: no such bag", bag.display()))?;
        if bags.contains(&full) {
            bail!("--bag {} is given twice", bag.display());
        }
        bags.push(full);
    }
    let recordings = ingest_demos(&bags, &scenario, &args.source, args.demos as usize)?;
    let demos = &recordings.tracks;
    let bags: Vec<String> = bags.iter().map(|b| b.display().to_string()).collect();
    let (topics, tf, odom, poses) = ResumeJob::source_fields(&args.source);
    let job = ResumeJob {
        scenario: name.clone(),
        bags: bags.iter().map(PathBuf::from).collect(),
        demos: args.demos,
        topics,
        tf,
        odom,
        poses,
        demonstrations_digest: demos_digest(demos)?,
        wall_s: 0.0,
        memory: args.memory.clone(),
    };
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    if args.algo == Algo::Auto {
        let chosen = auto::choose(&scenario, demos, &recipe, &source_card(&recordings))?;
        save_trained(out, &chosen.scenario, &chosen.trained)?;
        reporter.done(&chosen.trained, out);
        let mut r = report(
            &chosen.scenario,
            chosen.algo,
            chosen.selection.trained_on,
            &chosen.trained,
            out,
        );
        r.selection = Some(Box::new(chosen.selection));
        return Ok(r);
    }
    let trained = train_checkpointed(
        &scenario,
        demos,
        &recipe,
        source_card(&recordings),
        &mut reporter,
        Some(Checkpointing {
            run: out,
            every_s: args.checkpoint_every_s,
            job,
            interrupt: args.interrupt,
            curve: None,
        }),
    )?;
    save_trained(out, &scenario, &trained)?;
    reporter.done(&trained, out);
    Ok(report(&scenario, args.algo, demos.len(), &trained, out))
}

/// `scenario` with the learner observing `memory`, when any is given (each
/// cue once; the command line's parser refuses a repeat).
pub(crate) fn with_memory(mut scenario: Scenario, memory: &[MemoryCue]) -> Scenario {
    if !memory.is_empty() {
        scenario.agents.memory = memory.to_vec();
    }
    scenario
}

/// The learner-episode budget of `recipe` (0 for BC, which never flies).
fn budget(recipe: &Recipe) -> u64 {
    match recipe.algo {
        Algo::Bc => 0,
        Algo::MaGail | Algo::PsAirl => recipe.imitation.episodes,
        // Two of its candidates are MA-GAIL runs.
        Algo::Auto => 2 * recipe.imitation.episodes,
    }
}

/// The first `count` demonstrations of `bags`, and the timing each bag was read
/// with (the card records it).
fn ingest_demos(
    bags: &[PathBuf],
    scenario: &Scenario,
    source: &PoseSource,
    count: usize,
) -> anyhow::Result<Recordings> {
    let mut recordings = load_recordings(bags, scenario, source)?;
    if recordings.tracks.len() < count {
        log::info!(
            "learning from all {} complete demonstrations of the bags (--demos takes up to {count})",
            recordings.tracks.len(),
        );
    }
    recordings.tracks.truncate(count.max(1));
    Ok(recordings)
}

/// The card's account of the data: the bags, and per bag the control period,
/// phase and episode length its poses were resampled with (and what was
/// inferred from them).
pub(crate) fn source_card(recordings: &Recordings) -> serde_json::Value {
    serde_json::json!({
        "bags": recordings.timing.iter().map(|(bag, _)| bag).collect::<Vec<_>>(),
        "timing": recordings.timing.iter().map(|(_, t)| t).collect::<Vec<_>>(),
    })
}

fn report(
    scenario: &Scenario,
    algo: Algo,
    demos: usize,
    trained: &Trained,
    out: &Path,
) -> ReconstructReport {
    ReconstructReport {
        scenario: scenario.name.clone(),
        algo: algo.name(),
        demos,
        episodes: trained.episodes,
        wall_time_s: trained.wall_time_s,
        final_true_return: trained.final_true_return,
        selected_episode: trained.selected_episode,
        selected_distance: trained.selected_distance,
        action_selection: trained.card.action_selection.clone(),
        out: out.display().to_string(),
        selection: None,
    }
}

/// The line `swarmtwin reconstruct` prints for its report (after the table
/// of candidates, with `--algo auto`).
pub fn text(r: &ReconstructReport) -> String {
    let line = outcome_line(r);
    match &r.selection {
        Some(s) => format!("{}{line}", auto::selection_text(s)),
        None => line,
    }
}

fn outcome_line(r: &ReconstructReport) -> String {
    if r.episodes == 0 {
        format!(
            "reconstructed {} with {} from {} demonstrations in {:.1} s ({}, behaviour distance {:.4}); model in {}",
            r.scenario,
            r.algo,
            r.demos,
            r.wall_time_s,
            r.action_selection,
            r.selected_distance,
            r.out
        )
    } else {
        format!(
            "reconstructed {} with {} from {} demonstrations: {} learner episodes in {:.1} s (true return of the last rollouts {:.3}); kept the snapshot of episode {} ({}, behaviour distance {:.4}; `swarmtwin eval` measures its return); model in {}",
            r.scenario,
            r.algo,
            r.demos,
            r.episodes,
            r.wall_time_s,
            r.final_true_return,
            r.selected_episode,
            r.action_selection,
            r.selected_distance,
            r.out
        )
    }
}
