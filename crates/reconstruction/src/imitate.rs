//! The training loop of the adversarial learners (MA-GAIL, PS-AIRL): iterate
//! until the episode budget is spent, log the curve, checkpoint on a timer and
//! when interrupted, and card the snapshot that flew closest to the
//! demonstrations.

use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::{Context, bail};
use swarm_learn::magail::Imitator;
use swarm_learn::model::TrainingCard;
use swarm_sim::{N_ACTIONS, Scenario};

use super::curve::Curve;
use super::job::Checkpointing;
use super::recipe::Recipe;
use super::status::{Phase, Reporter};
use super::trained::{CardInfo, CurvePlot, Trained, finish_card};
use crate::progress::bar;

/// Trains `trainer` to `recipe`'s episode budget, reporting each iteration to
/// `reporter`, and cards the result as `card` says; with `checkpointing`,
/// continues its curve, saves checkpoints and stops with one when interrupted.
pub(super) fn imitate(
    scenario: &Scenario,
    mut trainer: impl Imitator,
    card: CardInfo,
    recipe: &Recipe,
    reporter: &mut Reporter,
    mut checkpointing: Option<Checkpointing>,
) -> anyhow::Result<Trained> {
    let budget = recipe.imitation.episodes;
    let bar = bar(
        budget,
        format!("reconstruct {} ({})", scenario.name, card.algo),
        "episodes",
        reporter.quiet,
    );
    let mut curve = Curve::new(checkpointing.as_mut().and_then(|c| c.curve.take()));
    let start = Instant::now();
    let mut last_checkpoint = Instant::now();
    // Ctrl-C (or SIGTERM) in a run that checkpoints: finish the iteration, save.
    let interrupted = checkpointing
        .as_ref()
        .and_then(|c| c.interrupt)
        .map(|install| install());
    bar.set_position(trainer.generator().episodes());
    reporter.phase(Phase::Training, trainer.generator().episodes(), budget);
    while !trainer.done() {
        let stop = interrupted
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst));
        if let (true, Some(c)) = (stop, &checkpointing) {
            bar.finish_and_clear();
            if save_checkpoint(&trainer, c, &curve.csv, || {
                curve.wall_before + start.elapsed().as_secs_f64()
            })? {
                bail!(
                    "interrupted after {} of {budget} learner episodes; the checkpoint is saved: continue with `swarmtwin reconstruct --resume {}`",
                    trainer.generator().episodes(),
                    c.run.display()
                );
            }
            bail!("interrupted; this learner keeps no checkpoint, so start it again");
        }
        let s = trainer.iterate()?;
        let wall = curve.wall_before + start.elapsed().as_secs_f64();
        curve.push(&s, wall);
        reporter.iteration(curve.rows(), &s);
        bar.set_position(s.episodes);
        bar.set_message(format!("true return {:.2}", s.true_return));
        if let Some(c) = &checkpointing
            && (last_checkpoint.elapsed().as_secs_f64() >= c.every_s || trainer.done())
            && save_checkpoint(&trainer, c, &curve.csv, || wall)?
        {
            last_checkpoint = Instant::now();
        }
    }
    bar.finish_and_clear();
    let wall_time_s = curve.wall_before + start.elapsed().as_secs_f64();
    finish(scenario, &trainer, card, recipe.seed, curve, wall_time_s)
}

/// Saves `trainer`'s checkpoint into `c.run` with the curve `csv` and the job
/// at `wall_s()` seconds trained; false when the trainer keeps none.
fn save_checkpoint(
    trainer: &impl Imitator,
    c: &Checkpointing,
    csv: &str,
    wall_s: impl FnOnce() -> f64,
) -> anyhow::Result<bool> {
    let Some(ckpt) = trainer.checkpoint()? else {
        return Ok(false);
    };
    let mut job = c.job.clone();
    job.wall_s = wall_s();
    crate::checkpoint::save_magail_checkpoint(c.run, &ckpt, csv, &job)?;
    Ok(true)
}

/// The trained policy: the kept snapshot, carded with the run's training.
fn finish(
    scenario: &Scenario,
    trainer: &impl Imitator,
    card: CardInfo,
    seed: u64,
    curve: Curve,
    wall_time_s: f64,
) -> anyhow::Result<Trained> {
    let final_true_return = curve.final_true_return();
    let best = trainer
        .best()
        .context("training finished without scoring its final policy")?;
    let generator = trainer.generator();
    let hidden = generator.config().hidden;
    let card = finish_card(
        scenario,
        card,
        vec![scenario.obs_dim(), hidden, hidden, N_ACTIONS],
        TrainingCard {
            seed,
            episodes: generator.episodes(),
            updates: generator.updates(),
            wall_time_s,
            final_return: Some(final_true_return),
        },
        best,
    );
    let (csv, plot): (String, CurvePlot) = curve.into_parts();
    Ok(Trained {
        card,
        record: best.record.clone(),
        csv,
        plot,
        selected_episode: best.episodes,
        selected_distance: best.distance,
        final_true_return,
        episodes: generator.episodes(),
        wall_time_s,
    })
}
