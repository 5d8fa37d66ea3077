//! Behaviour cloning (the paper's BC baseline): one MLP per agent trained on
//! the demonstrations' inferred actions, its per-agent loss curve, and the
//! action selection that flies closer to the demonstrations.

use std::time::Instant;

use anyhow::Context;
use swarm_learn::bc;
use swarm_learn::distance::SnapshotSelector;
use swarm_learn::model::TrainingCard;
use swarm_sim::{N_ACTIONS, Scenario, Track};

use super::recipe::{Algo, Recipe};
use super::status::{Phase, Reporter};
use super::trained::{CardInfo, CurvePlot, Trained, finish_card};
use crate::progress::bar;

/// The loss curve of every agent's cloning: the CSV text and its plot (agents
/// past the third share one label).
fn loss_curve<N>(trained: &[(N, Vec<f32>)]) -> (String, CurvePlot) {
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
    let plot = CurvePlot {
        x: "epoch",
        y: "mean cross-entropy",
        series,
    };
    (csv, plot)
}

/// Clones `demos` as `recipe.bc` says, telling `reporter` when it starts and
/// what its policy scored; `data` is the card's (see
/// [`super::trained::card_data`]).
pub(super) fn clone(
    scenario: &Scenario,
    demos: &[Track],
    recipe: &Recipe,
    data: serde_json::Value,
    reporter: &mut Reporter,
) -> anyhow::Result<Trained> {
    let config = &recipe.bc;
    let n = scenario.n_agents();
    let bar = bar(
        (config.epochs * n) as u64,
        format!("reconstruct {} (bc)", scenario.name),
        "agent-epochs",
        reporter.quiet,
    );
    reporter.phase(Phase::Training, 0, 0);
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
    let (csv, plot) = loss_curve(&trained);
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
    reporter.scored(best.distance);
    let wall_time_s = start.elapsed().as_secs_f64();
    let mut sizes = vec![scenario.obs_dim()];
    sizes.extend(std::iter::repeat_n(config.hidden, config.layers.max(1)));
    sizes.push(N_ACTIONS);
    let info = CardInfo {
        algo: Algo::Bc.name(),
        config: serde_json::to_value(config)?,
        data,
    };
    let training = TrainingCard {
        seed: recipe.seed,
        episodes: 0,
        updates: config.epochs as u64,
        wall_time_s,
        final_return: None,
    };
    let mut card = finish_card(scenario, info, sizes, training, best);
    card.network.per_agent = true;
    Ok(Trained {
        card,
        record: best.record.clone(),
        csv,
        plot,
        selected_episode: 0,
        selected_distance: best.distance,
        final_true_return: f64::NAN,
        episodes: 0,
        wall_time_s,
    })
}
