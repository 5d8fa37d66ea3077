//! `swarmtwin reconstruct`: bags in, a reconstructed policy out (MA-GAIL, or the
//! paper's baselines BC and PS-AIRL).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use swarm_learn::bc::{self, BcConfig};
use swarm_learn::distance::{Snapshot, SnapshotSelector};
use swarm_learn::eval::{GREEDY, SAMPLE};
use swarm_learn::magail::{Imitator, Magail, MagailConfig};
use swarm_learn::model::{ModelCard, TrainingCard, content_hash};
use swarm_learn::psairl::{PsAirl, PsAirlConfig};
use swarm_sim::{Cell, N_ACTIONS, Scenario};

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use swarm_bags::PoseSource;
use swarm_msgs::topics::POSE_PATTERN;

use crate::bags_cmd::load_demonstrations;
use crate::model_io::{CARD, save_model};
use crate::plot::Series;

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
}

/// Reconstruction algorithms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algo {
    /// MA-GAIL with demonstration sharing on cohesion features (the paper's method).
    MaGail,
    /// Behaviour cloning: one MLP per agent on inferred actions (a baseline).
    Bc,
    /// PS-AIRL: one shared AIRL discriminator on raw observations (a baseline).
    PsAirl,
}

impl Algo {
    /// The name on the command line and in model cards.
    pub fn name(self) -> &'static str {
        match self {
            Self::MaGail => "ma-gail",
            Self::Bc => "bc",
            Self::PsAirl => "ps-airl",
        }
    }
}

/// Settings the adversarial learners start from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// Pairs of feature vectors, a remembering discriminator at lr 1e-3, the
    /// snapshot that flies closest to the demonstrations (docs/decisions.md).
    Swarmtwin,
    /// The paper's: single feature vectors, lr 1e-5, the final policy.
    Paper,
}

impl Preset {
    /// The MA-GAIL (and PS-AIRL) settings of the preset.
    pub fn config(self) -> MagailConfig {
        match self {
            Self::Swarmtwin => MagailConfig::default(),
            Self::Paper => MagailConfig::paper(),
        }
    }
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
    /// Called when a checkpointing run starts (none: ctrl-c stops at once).
    pub interrupt: Option<InterruptHandler>,
    /// Print one JSON object instead of a line.
    pub json: bool,
}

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
    /// SHA-256 of the demonstrations' cells: the bags must still hold them.
    pub demonstrations_digest: String,
    /// Wall seconds trained when the checkpoint was saved.
    #[serde(default)]
    pub wall_s: f64,
}

impl ResumeJob {
    /// Where the robot poses came from.
    pub fn source(&self) -> PoseSource {
        match (&self.tf, &self.odom) {
            (Some(tf), _) => PoseSource::Tf(tf.clone()),
            (None, Some(odom)) => PoseSource::Odometry(odom.clone()),
            (None, None) => PoseSource::PoseTopics(self.topics.clone()),
        }
    }

    /// The job's fields for robots from `source`.
    fn source_fields(source: &PoseSource) -> (String, Option<String>, Option<String>) {
        match source {
            PoseSource::PoseTopics(p) => (p.clone(), None, None),
            PoseSource::Tf(p) => (POSE_PATTERN.into(), Some(p.clone()), None),
            PoseSource::Odometry(p) => (POSE_PATTERN.into(), None, Some(p.clone())),
        }
    }
}

/// `reconstruct --episodes` when not given (the paper's budget).
pub const DEFAULT_EPISODES: u64 = 10_000;

/// Everything that says how to train, apart from the data.
#[derive(Debug, Clone)]
pub struct Recipe {
    /// Algorithm.
    pub algo: Algo,
    /// MA-GAIL / PS-AIRL settings (the episode budget included).
    pub imitation: MagailConfig,
    /// BC settings.
    pub bc: BcConfig,
    /// Seed.
    pub seed: u64,
}

impl Recipe {
    /// The recipe `--algo`, `--preset`, `--config` and `--episodes` describe.
    pub fn from_args(
        algo: Algo,
        preset: Preset,
        config: Option<&Path>,
        episodes: u64,
        seed: u64,
    ) -> anyhow::Result<Self> {
        let base = preset.config();
        let (mut imitation, bc) = match algo {
            Algo::Bc => (
                base,
                crate::model_io::load_toml_over(BcConfig::default(), config)?,
            ),
            _ => (
                crate::model_io::load_toml_over(base, config)?,
                BcConfig::default(),
            ),
        };
        imitation.episodes = episodes;
        if algo == Algo::Bc && (episodes != DEFAULT_EPISODES || preset != Preset::Swarmtwin) {
            // BC never flies while it learns: say so rather than ignore the flags.
            eprintln!(
                "reconstruct: note: --algo bc learns from the demonstrations alone; --episodes and --preset apply to ma-gail and ps-airl and are ignored (BC's own settings come from --config)"
            );
        }
        let checked = match algo {
            Algo::Bc => bc.validate(),
            _ => imitation.validate(),
        };
        if let Err(e) = checked {
            match config {
                Some(path) => bail!("{}: {e}", path.display()),
                None => bail!("{e}"),
            }
        }
        Ok(Self {
            algo,
            imitation,
            bc,
            seed,
        })
    }
}

/// A training curve's plot: axis labels and labelled series.
#[derive(Debug, Clone)]
pub struct CurvePlot {
    /// x axis.
    pub x: &'static str,
    /// y axis.
    pub y: &'static str,
    /// `(label, points)`.
    pub series: Vec<(&'static str, Vec<(f64, f64)>)>,
}

/// A trained policy and how it got there.
pub struct Trained {
    /// The card, ready to save.
    pub card: ModelCard,
    /// The actor record.
    pub record: Vec<u8>,
    /// The training curve (CSV text).
    pub csv: String,
    /// Its plot.
    pub plot: CurvePlot,
    /// The snapshot kept.
    pub selected_episode: u64,
    /// Its distance to the demonstrations.
    pub selected_distance: f64,
    /// Mean true return of the last rollouts (NaN for BC).
    pub final_true_return: f64,
    /// Learner episodes.
    pub episodes: u64,
    /// Wall time, seconds.
    pub wall_time_s: f64,
}

fn bar(len: u64, prefix: String, unit: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{prefix}} [{{elapsed_precise}}] {{bar:30}} {{pos}}/{{len}} {unit}, {{per_sec}}, {{msg}}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_prefix(prefix);
    bar
}

/// The digest of a set of demonstrations, as the card records it.
pub fn demos_digest(demos: &[Vec<Vec<Cell>>]) -> anyhow::Result<String> {
    Ok(content_hash(serde_json::to_string(demos)?.as_bytes()))
}

/// Trains `recipe` on `demos` (cells `[demo][step][agent]`) in `scenario`;
/// `data` describes where the demonstrations came from, for the card.
pub fn train(
    scenario: &Scenario,
    demos: &[Vec<Vec<Cell>>],
    recipe: &Recipe,
    data: serde_json::Value,
    quiet: bool,
) -> anyhow::Result<Trained> {
    train_checkpointed(scenario, demos, recipe, data, quiet, None)
}

fn card_data(
    demos: &[Vec<Vec<Cell>>],
    data: serde_json::Value,
) -> anyhow::Result<serde_json::Value> {
    Ok(serde_json::json!({
        "source": data,
        "demonstrations": demos.len(),
        "demonstrations_digest": demos_digest(demos)?,
    }))
}

fn train_checkpointed(
    scenario: &Scenario,
    demos: &[Vec<Vec<Cell>>],
    recipe: &Recipe,
    data: serde_json::Value,
    quiet: bool,
    checkpointing: Option<Checkpointing>,
) -> anyhow::Result<Trained> {
    let data = card_data(demos, data)?;
    match recipe.algo {
        Algo::MaGail => {
            let trainer = Magail::new(scenario, demos, recipe.imitation.clone(), recipe.seed)?;
            let config = serde_json::to_value(&recipe.imitation)?;
            imitate(
                scenario,
                trainer,
                "ma-gail",
                config,
                data,
                recipe,
                quiet,
                None,
                checkpointing,
            )
        }
        Algo::PsAirl => {
            let config = PsAirlConfig {
                base: recipe.imitation.clone(),
            };
            let trainer = PsAirl::new(scenario, demos, config.clone(), recipe.seed)?;
            let config = serde_json::to_value(&config)?;
            imitate(
                scenario, trainer, "ps-airl", config, data, recipe, quiet, None, None,
            )
        }
        Algo::Bc => clone(scenario, demos, recipe, data, quiet),
    }
}

fn finish_card(
    scenario: &Scenario,
    algo: &str,
    sizes: Vec<usize>,
    config: serde_json::Value,
    data: serde_json::Value,
    training: TrainingCard,
    best: &Snapshot,
) -> ModelCard {
    let mut card = ModelCard::new(
        algo,
        scenario,
        sizes,
        serde_json::json!({ "algorithm": config, "data": data }),
        training,
        &best.record,
    );
    // Greedy or sampled, whichever flew closer to the demonstrations.
    card.action_selection = if best.stochastic { SAMPLE } else { GREEDY }.into();
    card
}

/// Where and how often a run checkpoints, and what it was asked to do.
pub struct Checkpointing<'a> {
    /// The run folder.
    pub run: &'a Path,
    /// Seconds between checkpoints.
    pub every_s: f64,
    /// The job, saved beside the checkpoint for `--resume`.
    pub job: ResumeJob,
    /// Installs the handler whose flag stops the run with a checkpoint.
    pub interrupt: Option<InterruptHandler>,
}

const CURVE_HEADER: &str = "episodes,wall_s,true_return,disc_reward,disc_accuracy,policy_loss,value_loss,entropy,distance_greedy,distance_sampled\n";

/// The plotted series of a curve restored from its CSV.
type CurveSeries = [Vec<(f64, f64)>; 4];

fn parse_curve(csv: &str) -> (CurveSeries, Vec<f64>, f64) {
    let mut series: CurveSeries = Default::default();
    let (mut last, mut wall) = (Vec::new(), 0.0);
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
        let Some(ep) = num(0) else { continue };
        wall = num(1).unwrap_or(wall);
        if let Some(t) = num(2) {
            series[0].push((ep, t));
            last.push(t);
        }
        if let Some(d) = num(3) {
            series[1].push((ep, d));
        }
        if let Some(a) = num(4) {
            series[2].push((ep, a));
        }
        if let (Some(g), Some(d)) = (num(8), num(9)) {
            series[3].push((ep, g.min(d)));
        }
    }
    (series, last, wall)
}

#[allow(clippy::too_many_arguments)]
fn imitate(
    scenario: &Scenario,
    mut trainer: impl Imitator,
    algo: &'static str,
    config: serde_json::Value,
    data: serde_json::Value,
    recipe: &Recipe,
    quiet: bool,
    resumed_curve: Option<String>,
    checkpointing: Option<Checkpointing>,
) -> anyhow::Result<Trained> {
    let budget = recipe.imitation.episodes;
    let bar = bar(
        budget,
        format!("reconstruct {} ({algo})", scenario.name),
        "episodes",
        quiet,
    );
    let mut csv = resumed_curve.unwrap_or_else(|| CURVE_HEADER.to_string());
    let ([mut truth, mut disc, mut acc, mut dist], mut last, wall_before) = parse_curve(&csv);
    let start = Instant::now();
    let mut last_checkpoint = Instant::now();
    // Ctrl-C (or SIGTERM) in a run that checkpoints: finish the iteration, save.
    let interrupted = checkpointing
        .as_ref()
        .and_then(|c| c.interrupt)
        .map(|install| install());
    bar.set_position(trainer.generator().episodes());
    while !trainer.done() {
        let stop = interrupted
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst));
        if let (true, Some(c)) = (stop, &checkpointing) {
            bar.finish_and_clear();
            if let Some(ckpt) = trainer.checkpoint()? {
                let mut job = c.job.clone();
                job.wall_s = wall_before + start.elapsed().as_secs_f64();
                crate::model_io::save_magail_checkpoint(c.run, &ckpt, &csv, &job)?;
                anyhow::bail!(
                    "interrupted after {} of {budget} learner episodes; the checkpoint is saved: continue with `swarmtwin reconstruct --resume {}`",
                    trainer.generator().episodes(),
                    c.run.display()
                );
            }
            anyhow::bail!("interrupted; this learner keeps no checkpoint, so start it again");
        }
        let s = trainer.iterate()?;
        let wall = wall_before + start.elapsed().as_secs_f64();
        let (dg, ds) = s
            .selection
            .map_or((String::new(), String::new()), |(g, d)| {
                dist.push((s.episodes as f64, g.min(d)));
                (format!("{g:.5}"), format!("{d:.5}"))
            });
        let accuracy = if s.disc_accuracy.is_finite() {
            acc.push((s.episodes as f64, s.disc_accuracy));
            format!("{:.4}", s.disc_accuracy)
        } else {
            String::new()
        };
        csv.push_str(&format!(
            "{},{wall:.3},{:.5},{:.5},{accuracy},{:.6},{:.6},{:.6},{dg},{ds}\n",
            s.episodes,
            s.true_return,
            s.disc_reward,
            s.update.policy_loss,
            s.update.value_loss,
            s.update.entropy
        ));
        truth.push((s.episodes as f64, s.true_return));
        disc.push((s.episodes as f64, s.disc_reward));
        last.push(s.true_return);
        bar.set_position(s.episodes);
        bar.set_message(format!("true return {:.2}", s.true_return));
        if let Some(c) = &checkpointing
            && (last_checkpoint.elapsed().as_secs_f64() >= c.every_s || trainer.done())
            && let Some(ckpt) = trainer.checkpoint()?
        {
            let mut job = c.job.clone();
            job.wall_s = wall;
            crate::model_io::save_magail_checkpoint(c.run, &ckpt, &csv, &job)?;
            last_checkpoint = Instant::now();
        }
    }
    bar.finish_and_clear();
    let wall_time_s = wall_before + start.elapsed().as_secs_f64();
    let tail: Vec<f64> = last.iter().rev().take(10).copied().collect();
    let final_true_return = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
    let best = trainer
        .best()
        .context("training finished without scoring its final policy")?;
    let generator = trainer.generator();
    let hidden = generator.config().hidden;
    let card = finish_card(
        scenario,
        algo,
        vec![scenario.obs_dim(), hidden, hidden, N_ACTIONS],
        config,
        data,
        TrainingCard {
            seed: recipe.seed,
            episodes: generator.episodes(),
            updates: generator.updates(),
            wall_time_s,
            final_return: Some(final_true_return),
        },
        best,
    );
    Ok(Trained {
        card,
        record: best.record.clone(),
        csv,
        plot: CurvePlot {
            x: "learner episodes",
            y: "return per episode / reward per agent-step",
            series: vec![
                ("true return (never trained on)", truth),
                ("discriminator reward per agent-step", disc),
                ("discriminator accuracy", acc),
                ("behaviour distance to the demonstrations", dist),
            ],
        },
        selected_episode: best.episodes,
        selected_distance: best.distance,
        final_true_return,
        episodes: generator.episodes(),
        wall_time_s,
    })
}

fn clone(
    scenario: &Scenario,
    demos: &[Vec<Vec<Cell>>],
    recipe: &Recipe,
    data: serde_json::Value,
    quiet: bool,
) -> anyhow::Result<Trained> {
    let config = &recipe.bc;
    let n = scenario.n_agents();
    let bar = bar(
        (config.epochs * n) as u64,
        format!("reconstruct {} (bc)", scenario.name),
        "agent-epochs",
        quiet,
    );
    let start = Instant::now();
    let trained = bc::train(
        scenario,
        demos,
        config,
        recipe.seed,
        &mut |agent, _, loss| {
            bar.inc(1);
            bar.set_message(format!("agent {agent}: loss {loss:.4}"));
        },
    )?;
    bar.finish_and_clear();
    let mut csv = String::from("agent,epoch,loss\n");
    let mut series = Vec::new();
    for (agent, (_, curve)) in trained.iter().enumerate() {
        for (epoch, loss) in curve.iter().enumerate() {
            csv.push_str(&format!("{agent},{},{loss:.6}\n", epoch + 1));
        }
        let label: &'static str = match agent {
            0 => "agent 0: cross-entropy",
            1 => "agent 1: cross-entropy",
            2 => "agent 2: cross-entropy",
            _ => "other agents: cross-entropy",
        };
        series.push((
            label,
            curve
                .iter()
                .enumerate()
                .map(|(e, &l)| ((e + 1) as f64, f64::from(l)))
                .collect(),
        ));
    }
    let nets: Vec<_> = trained.into_iter().map(|(net, _)| net).collect();
    let mut selector = SnapshotSelector::new(
        scenario,
        demos,
        recipe.imitation.select_episodes,
        recipe.seed,
    )?;
    selector.offer(&nets, 0)?;
    let best = selector
        .best()
        .context("BC finished without scoring its policy")?;
    let wall_time_s = start.elapsed().as_secs_f64();
    let mut sizes = vec![scenario.obs_dim()];
    sizes.extend(std::iter::repeat_n(config.hidden, config.layers.max(1)));
    sizes.push(N_ACTIONS);
    let mut card = finish_card(
        scenario,
        "bc",
        sizes,
        serde_json::to_value(config)?,
        data,
        TrainingCard {
            seed: recipe.seed,
            episodes: 0,
            updates: config.epochs as u64,
            wall_time_s,
            final_return: None,
        },
        best,
    );
    card.network.per_agent = true;
    Ok(Trained {
        card,
        record: best.record.clone(),
        csv,
        plot: CurvePlot {
            x: "epoch",
            y: "mean cross-entropy",
            series,
        },
        selected_episode: 0,
        selected_distance: best.distance,
        final_true_return: f64::NAN,
        episodes: 0,
        wall_time_s,
    })
}

/// Writes a trained model with its curve (CSV and PNG) to `out`.
pub fn save_trained(out: &Path, scenario: &Scenario, trained: &Trained) -> anyhow::Result<()> {
    save_model(out, &trained.card, &trained.record)?;
    let csv = out.join("training_curve.csv");
    std::fs::write(&csv, &trained.csv).with_context(|| format!("writing {}", csv.display()))?;
    let CurvePlot { x, y, series } = &trained.plot;
    let as_series = |keep: &dyn Fn(&str) -> bool| -> Vec<Series> {
        series
            .iter()
            .filter(|(label, points)| !points.is_empty() && keep(label))
            .map(|(label, points)| Series {
                label,
                points: points.clone(),
            })
            .collect()
    };
    // Fractions (accuracy, distance) get a panel of their own, below the returns.
    let fraction = |l: &str| l.contains("accuracy") || l.contains("distance");
    let upper = as_series(&|l| !fraction(l));
    let lower = as_series(&|l| fraction(l));
    let mut panels: Vec<(&str, &[Series])> = vec![(*y, &upper)];
    if !lower.is_empty() {
        panels.push(("accuracy / distance", &lower));
    }
    crate::plot::line_charts(
        &out.join("training_curve.png"),
        &format!("{}, {}", trained.card.algorithm, scenario.name),
        x,
        &panels,
    )
}

/// Runs a reconstruction.
pub fn reconstruct(args: &Settings) -> anyhow::Result<ReconstructReport> {
    if let Some(run) = &args.resume {
        return resume(run, args);
    }
    let (Some(name), Some(out)) = (&args.scenario, &args.out) else {
        bail!("reconstruct needs --scenario and --out (or --resume DIR)");
    };
    let scenario = Scenario::resolve(name)?;
    if out.join(CARD).exists() {
        bail!(
            "{} already holds a model; choose another --out (nothing was overwritten)",
            out.display()
        );
    }
    if out.join(crate::model_io::CHECKPOINT).exists() {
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
    let mut bags = Vec::new();
    for bag in &args.bags {
        let full = std::fs::canonicalize(bag)
            .with_context(|| format!("{}: no such bag", bag.display()))?;
        if bags.contains(&full) {
            bail!("--bag {} is given twice", bag.display());
        }
        bags.push(full);
    }
    let demos = ingest_demos(&bags, &scenario, &args.source, args.demos as usize)?;
    let bags: Vec<String> = bags.iter().map(|b| b.display().to_string()).collect();
    let (topics, tf, odom) = ResumeJob::source_fields(&args.source);
    let job = ResumeJob {
        scenario: name.clone(),
        bags: bags.iter().map(PathBuf::from).collect(),
        demos: args.demos,
        topics,
        tf,
        odom,
        demonstrations_digest: demos_digest(&demos)?,
        wall_s: 0.0,
    };
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let trained = train_checkpointed(
        &scenario,
        &demos,
        &recipe,
        serde_json::json!({ "bags": bags }),
        false,
        Some(Checkpointing {
            run: out,
            every_s: args.checkpoint_every_s,
            job,
            interrupt: args.interrupt,
        }),
    )?;
    save_trained(out, &scenario, &trained)?;
    Ok(report(&scenario, args.algo, demos.len(), &trained, out))
}

fn ingest_demos(
    bags: &[PathBuf],
    scenario: &Scenario,
    source: &PoseSource,
    count: usize,
) -> anyhow::Result<Vec<Vec<Vec<Cell>>>> {
    let mut demos = load_demonstrations(bags, scenario, source)?;
    if demos.len() < count {
        eprintln!(
            "reconstruct: the bags hold {} complete demonstrations, fewer than the {count} asked for (--demos); using all of them",
            demos.len(),
        );
    }
    demos.truncate(count.max(1));
    Ok(demos)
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
    }
}

/// `reconstruct --resume RUN`: the job, the checkpoint and the curve come from
/// the run folder; the bags are read again and must hold the same
/// demonstrations.
fn resume(run: &Path, args: &Settings) -> anyhow::Result<ReconstructReport> {
    if run.join(CARD).exists() {
        bail!(
            "{} already holds a finished model; nothing to resume",
            run.display()
        );
    }
    let (checkpoint, curve, job) = crate::model_io::load_magail_checkpoint(run)?;
    let scenario = Scenario::resolve(&job.scenario)?;
    let bags = job.bags.clone();
    let demos = ingest_demos(&bags, &scenario, &job.source(), job.demos as usize)
        .with_context(|| format!("resuming {} needs the bags it started from", run.display()))?;
    if demos_digest(&demos)? != job.demonstrations_digest {
        bail!(
            "the bags {} no longer hold the demonstrations this run started from; resume needs the same bags",
            bags.iter()
                .map(|b| b.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let trainer = Magail::resume(&scenario, &demos, &checkpoint)?;
    let recipe = Recipe {
        algo: Algo::MaGail,
        imitation: checkpoint.state.config.clone(),
        bc: BcConfig::default(),
        seed: checkpoint.state.seed,
    };
    let names: Vec<String> = bags.iter().map(|b| b.display().to_string()).collect();
    let data = card_data(&demos, serde_json::json!({ "bags": names }))?;
    let config = serde_json::to_value(&recipe.imitation)?;
    let trained = imitate(
        &scenario,
        trainer,
        "ma-gail",
        config,
        data,
        &recipe,
        false,
        Some(curve),
        Some(Checkpointing {
            run,
            every_s: args.checkpoint_every_s,
            job,
            interrupt: args.interrupt,
        }),
    )?;
    save_trained(run, &scenario, &trained)?;
    Ok(report(&scenario, Algo::MaGail, demos.len(), &trained, run))
}

/// `swarmtwin reconstruct`.
pub fn run(args: &Settings) -> anyhow::Result<()> {
    let r = reconstruct(args)?;
    if args.json {
        println!("{}", serde_json::to_string(&r)?);
    } else if r.episodes == 0 {
        println!(
            "reconstructed {} with {} from {} demonstrations in {:.1} s ({}, behaviour distance {:.4}); model in {}",
            r.scenario,
            r.algo,
            r.demos,
            r.wall_time_s,
            r.action_selection,
            r.selected_distance,
            r.out
        );
    } else {
        println!(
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
        );
    }
    Ok(())
}
