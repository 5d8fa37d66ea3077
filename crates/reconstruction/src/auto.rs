//! `reconstruct --algo auto`: a user facing an unknown swarm cannot know which
//! learner fits it, and none wins on every swarm. A fifth of the
//! demonstrations (every fifth one) is held out; BC and MA-GAIL each train on
//! the rest, memoryless and observing the memory cues (`visited`, `time`,
//! `last_move`); each candidate flies from the held-out starts, and the one
//! whose swarm has the best behaviour score against the held-out fifth (random
//! swarm 0, 1 at its own spread) is kept. That needs no reward. The table of
//! candidates goes into the model card (`config.selection`) and the report.

use serde::Serialize;
use swarm_learn::behaviour::BehaviourReference;
use swarm_learn::eval::NeuralPolicy;
use swarm_learn::model::PolicyModel;
use swarm_sim::{Init, MemoryCue, RandomPolicy, Scenario, Track, run_episodes};

use crate::recipe::{Algo, Recipe};
use crate::trained::{Trained, train};
use crate::with_memory;

/// Demonstrations `--algo auto` needs: five held out, two of them at least
/// in each half of its yardstick.
pub const MIN_DEMOS: usize = 10;

/// One candidate of the choice and how it scored on the held-out fifth.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// `bc`, `ma-gail`, `bc+memory` or `ma-gail+memory`.
    pub name: String,
    /// Its algorithm.
    pub algo: &'static str,
    /// The memory cues it observes.
    pub memory: Vec<&'static str>,
    /// Its behaviour distance to the held-out demonstrations.
    pub distance: f64,
    /// Its behaviour score (`null` where the random swarm is no farther
    /// than the held-out demonstrations' own spread).
    pub score: Option<f64>,
    /// Training wall time, seconds.
    pub wall_time_s: f64,
}

/// What the choice found: every candidate, the one kept, and on how much.
#[derive(Debug, Clone, Serialize)]
pub struct Selection {
    /// Demonstrations trained on.
    pub trained_on: usize,
    /// Demonstrations held out.
    pub held_out: usize,
    /// The held-out demonstrations' own spread (where a score is 1).
    pub own_spread: f64,
    /// The random swarm's distance from the held-out starts (where it is 0).
    pub random_distance: f64,
    /// Every candidate, in the order trained.
    pub candidates: Vec<Candidate>,
    /// The name of the candidate kept.
    pub chosen: String,
}

/// The kept candidate: its model, the scenario it observes (with its memory
/// cues) and the selection.
pub struct Chosen {
    /// The trained model.
    pub trained: Trained,
    /// The scenario with the candidate's memory cues.
    pub scenario: Scenario,
    /// The algorithm kept.
    pub algo: Algo,
    /// The table.
    pub selection: Selection,
}

/// The candidates: each learner without and with the memory cues.
fn candidates() -> Vec<(String, Algo, Vec<MemoryCue>)> {
    let cues = MemoryCue::ALL.to_vec();
    [Algo::Bc, Algo::MaGail]
        .into_iter()
        .flat_map(|algo| {
            [
                (algo.name().to_string(), algo, Vec::new()),
                (format!("{}+memory", algo.name()), algo, cues.clone()),
            ]
        })
        .collect()
}

/// Trains every candidate on all but the held-out fifth of `demos` and keeps
/// the one whose swarm flies nearest the held-out fifth.
pub fn choose(
    scenario: &Scenario,
    demos: &[Track],
    recipe: &Recipe,
    data: &serde_json::Value,
) -> anyhow::Result<Chosen> {
    if demos.len() < MIN_DEMOS {
        anyhow::bail!(
            "--algo auto holds out a fifth of the demonstrations to choose a learner by, and needs at least {MIN_DEMOS}; the bags hold {} (choose --algo ma-gail or bc)",
            demos.len()
        );
    }
    let held: Vec<Track> = demos.iter().skip(4).step_by(5).cloned().collect();
    let kept: Vec<Track> = demos
        .iter()
        .enumerate()
        .filter(|(i, _)| i % 5 != 4)
        .map(|(_, t)| t.clone())
        .collect();
    let yard = BehaviourReference::new(scenario, &held)?;
    let starts = Init::Dataset(held.iter().filter_map(|t| t.first().cloned()).collect());
    let episodes = 2 * held.len();
    let fly =
        |scenario: &Scenario, policy: &mut dyn swarm_sim::Policy| -> anyhow::Result<Vec<Track>> {
            Ok(
                run_episodes(scenario, policy, episodes, recipe.seed, &starts, true)?
                    .into_iter()
                    .filter_map(|e| e.cells)
                    .collect(),
            )
        };
    let random_distance = yard.distance(scenario, &fly(scenario, &mut RandomPolicy)?)?;
    let mut table = Vec::new();
    let mut best: Option<(usize, Trained, Scenario, Algo)> = None;
    for (name, algo, memory) in candidates() {
        let observed = with_memory(scenario.clone(), &memory);
        let recipe = Recipe {
            algo,
            ..recipe.clone()
        };
        log::info!("auto: training {name} on {} demonstrations", kept.len());
        let trained = train(&observed, &kept, &recipe, data.clone(), true)?;
        let model = PolicyModel::from_parts(trained.card.clone(), &trained.record)?;
        let mut policy = NeuralPolicy::as_carded(&model);
        let tracks = fly(&observed, &mut policy)?;
        if let Some(e) = policy.error {
            return Err(e.into());
        }
        let distance = yard.distance(scenario, &tracks)?;
        let score = yard.score(distance, random_distance);
        log::info!(
            "auto: {name} scored {} (distance {distance:.4}) on the {} held-out demonstrations",
            score.map_or("n/a".into(), |s| format!("{s:.3}")),
            held.len()
        );
        table.push(Candidate {
            name,
            algo: algo.name(),
            memory: memory.iter().map(|c| c.name()).collect(),
            distance,
            score,
            wall_time_s: trained.wall_time_s,
        });
        let k = table.len() - 1;
        if best
            .as_ref()
            .is_none_or(|(b, ..)| table[k].distance < table[*b].distance)
        {
            best = Some((k, trained, observed, algo));
        }
    }
    let (k, mut trained, observed, algo) =
        best.ok_or_else(|| anyhow::anyhow!("--algo auto had no candidate to train"))?;
    let selection = Selection {
        trained_on: kept.len(),
        held_out: held.len(),
        own_spread: yard.own_spread(),
        random_distance,
        chosen: table[k].name.clone(),
        candidates: table,
    };
    if let Some(config) = trained.card.config.as_object_mut() {
        config.insert("selection".into(), serde_json::to_value(&selection)?);
    }
    Ok(Chosen {
        trained,
        scenario: observed,
        algo,
        selection,
    })
}

/// The table `reconstruct --algo auto` prints.
pub fn selection_text(s: &Selection) -> String {
    use std::fmt::Write as _;
    let mut out = format!(
        "chose {} by behaviour score on {} held-out demonstrations (trained on {}; random swarm 0, 1 at their own spread {:.4}):\n",
        s.chosen, s.held_out, s.trained_on, s.own_spread
    );
    for c in &s.candidates {
        let _ = writeln!(
            out,
            "  {:<16} score {:>7}  distance {:.4}  {:.1} s{}",
            c.name,
            c.score.map_or("n/a".into(), |v| format!("{v:.3}")),
            c.distance,
            c.wall_time_s,
            if c.name == s.chosen { "  <- kept" } else { "" }
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recipe::Preset;
    use swarm_sim::scripted_for;

    #[test]
    fn the_candidate_kept_is_the_one_nearest_the_held_out_fifth() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let demos: Vec<Track> = run_episodes(
            &scenario,
            &mut scripted_for(&scenario),
            20,
            5,
            &Init::Random,
            true,
        )
        .unwrap()
        .into_iter()
        .filter_map(|e| e.cells)
        .collect();
        let recipe = Recipe::from_args(Algo::Auto, Preset::Swarmtwin, None, 64, 1).unwrap();
        let chosen = choose(&scenario, &demos, &recipe, &serde_json::json!({})).unwrap();
        let s = &chosen.selection;
        assert_eq!((s.trained_on, s.held_out), (16, 4));
        let names: Vec<&str> = s.candidates.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["bc", "bc+memory", "ma-gail", "ma-gail+memory"]);
        let nearest = s
            .candidates
            .iter()
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
            .unwrap();
        assert_eq!(s.chosen, nearest.name);
        assert_eq!(chosen.algo.name(), nearest.algo);
        assert_eq!(chosen.scenario.agents.memory.len(), nearest.memory.len());
        let card = &chosen.trained.card.config["selection"]["chosen"];
        assert_eq!(card, &serde_json::json!(s.chosen));
        assert!(selection_text(s).contains("<- kept"));
        let few = choose(&scenario, &demos[..9], &recipe, &serde_json::json!({}));
        assert!(few.err().unwrap().to_string().contains("at least 10"));
    }
}
