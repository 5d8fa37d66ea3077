//! A trained policy and how it got there: [`train`] dispatches a [`Recipe`] to
//! its learner, the card records where the demonstrations came from, and
//! [`save_trained`] writes the model folder with its curve.

use std::path::Path;

use anyhow::Context;
use swarm_learn::distance::Snapshot;
use swarm_learn::eval::{GREEDY, SAMPLE};
use swarm_learn::magail::Magail;
use swarm_learn::model::{ModelCard, TrainingCard, content_hash};
use swarm_learn::psairl::{PsAirl, PsAirlConfig};
use swarm_sim::{Scenario, Track};

use super::clone::clone;
use super::imitate::imitate;
use super::job::Checkpointing;
use super::recipe::{Algo, Recipe};
use super::status::{Phase, Reporter};
use swarm_figures::plot::Series;
use swarm_models::model_io::save_model;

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

/// What a model card says about a run besides its training: the algorithm,
/// its settings and the data it learned from.
pub(super) struct CardInfo {
    /// The algorithm's name on the card.
    pub(super) algo: &'static str,
    /// Its settings, as JSON.
    pub(super) config: serde_json::Value,
    /// The data (see [`card_data`]).
    pub(super) data: serde_json::Value,
}

/// The digest of a set of demonstrations, as the card records it.
pub fn demos_digest(demos: &[Track]) -> anyhow::Result<String> {
    Ok(content_hash(serde_json::to_string(demos)?.as_bytes()))
}

/// Trains `recipe` on `demos` (cells `[demo][step][agent]`) in `scenario`;
/// `data` describes where the demonstrations came from, for the card.
pub fn train(
    scenario: &Scenario,
    demos: &[Track],
    recipe: &Recipe,
    data: serde_json::Value,
    quiet: bool,
) -> anyhow::Result<Trained> {
    let mut reporter = Reporter::new(quiet, None, &scenario.name, recipe.algo.name());
    train_checkpointed(scenario, demos, recipe, data, &mut reporter, None)
}

/// The card's `data`: where the demonstrations came from, how many, and their
/// digest.
pub(super) fn card_data(
    demos: &[Track],
    data: serde_json::Value,
) -> anyhow::Result<serde_json::Value> {
    Ok(serde_json::json!({
        "source": data,
        "demonstrations": demos.len(),
        "demonstrations_digest": demos_digest(demos)?,
    }))
}

/// [`train`], reporting to `reporter` and checkpointing an MA-GAIL run as
/// `checkpointing` says.
pub(super) fn train_checkpointed(
    scenario: &Scenario,
    demos: &[Track],
    recipe: &Recipe,
    data: serde_json::Value,
    reporter: &mut Reporter,
    checkpointing: Option<Checkpointing>,
) -> anyhow::Result<Trained> {
    let data = card_data(demos, data)?;
    if recipe.algo != Algo::Bc && recipe.imitation.warm_start_epochs > 0 {
        reporter.phase(Phase::WarmStart, 0, recipe.imitation.episodes);
    }
    match recipe.algo {
        Algo::MaGail => {
            let trainer = Magail::new(scenario, demos, recipe.imitation.clone(), recipe.seed)?;
            let card = CardInfo {
                algo: Algo::MaGail.name(),
                config: serde_json::to_value(&recipe.imitation)?,
                data,
            };
            imitate(scenario, trainer, card, recipe, reporter, checkpointing)
        }
        Algo::PsAirl => {
            let config = PsAirlConfig {
                base: recipe.imitation.clone(),
            };
            let trainer = PsAirl::new(scenario, demos, config.clone(), recipe.seed)?;
            let card = CardInfo {
                algo: Algo::PsAirl.name(),
                config: serde_json::to_value(&config)?,
                data,
            };
            imitate(scenario, trainer, card, recipe, reporter, None)
        }
        Algo::Bc => clone(scenario, demos, recipe, data, reporter),
        Algo::Auto => anyhow::bail!(
            "--algo auto chooses among learners and trains none itself; this is a bug, please report it"
        ),
    }
}

/// The card of a run described by `info`, with networks of layer `sizes`, its
/// `training` and the snapshot kept.
pub(super) fn finish_card(
    scenario: &Scenario,
    info: CardInfo,
    sizes: Vec<usize>,
    training: TrainingCard,
    best: &Snapshot,
) -> ModelCard {
    let mut card = ModelCard::new(
        info.algo,
        scenario,
        sizes,
        serde_json::json!({ "algorithm": info.config, "data": info.data }),
        training,
        &best.record,
    );
    // Greedy or sampled, whichever flew closer to the demonstrations.
    card.action_selection = if best.stochastic { SAMPLE } else { GREEDY }.into();
    card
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
    swarm_figures::plot::line_charts(
        &out.join("training_curve.png"),
        &format!("{}, {}", trained.card.algorithm, scenario.name),
        x,
        &panels,
    )
}
