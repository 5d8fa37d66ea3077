//! What an experiment reports: the result types `results.json` serialises, the
//! statistics they are made of, and `results.md` (its header and one table per
//! scenario).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use serde::Serialize;
use swarm_learn::eval::normalized;
use swarm_sim::stats::mean;

use super::{Budget, DEMO_SEED, EVAL_SEED, command_line};

/// Returns from one init, over every seed.
#[derive(Debug, Clone, Serialize)]
pub struct InitResult {
    /// `(mean - random) / (expert - random)`, mean over seeds.
    pub normalized_mean: Option<f64>,
    /// Mean true episode return over every seed's episodes.
    pub mean_return: f64,
    /// Their standard deviation.
    pub std_return: f64,
    /// Per seed: the normalised mean.
    pub normalized_per_seed: Vec<Option<f64>>,
    /// Behaviour distance to the demonstrations (mean over seeds).
    pub feature_distance: f64,
    /// The behaviour score, mean over seeds: the random swarm 0, 1 at the
    /// demonstrations' own spread (half of them against the other half).
    pub behaviour_mean: Option<f64>,
    /// Per seed: the behaviour score.
    pub behaviour_per_seed: Vec<Option<f64>>,
    /// Every episode's return, seeds one after another.
    pub returns: Vec<f64>,
    /// The observed swarm's mean true return, the observed swarm being the
    /// noise-free demonstrations the dataset starts come from: from dataset
    /// starts, each episode's is the demonstration's it starts from; from random
    /// starts, over the demonstrations' own starts.
    pub observed_mean_return: Option<f64>,
    /// `(mean - random) / (observed - random)`, mean over seeds.
    pub normalized_observed_mean: Option<f64>,
    /// Per seed: the mean normalised against the observed swarm.
    pub normalized_observed_per_seed: Vec<Option<f64>>,
}

/// The observed swarm of a scenario: the noise-free demonstrations the dataset
/// starts come from, scored in the control layer.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ObservedPool {
    /// Demonstrations.
    pub demonstrations: usize,
    /// Their mean true return on the dataset starts of the evaluation episodes
    /// (episode `k` from demonstration `k % demonstrations`).
    pub dataset_mean_return: Option<f64>,
    /// Their mean true return over their own starts, each once.
    pub random_mean_return: Option<f64>,
}

/// One learner's results.
#[derive(Debug, Clone, Serialize)]
pub struct ArmResult {
    /// Plot label.
    pub label: String,
    /// Demonstrations it learned from.
    pub demos: usize,
    /// Expert noise of those demonstrations.
    pub epsilon: f32,
    /// Training wall time per seed, seconds.
    pub train_wall_s: Vec<f64>,
    /// From the demonstrations' initial states.
    pub dataset: InitResult,
    /// From random initial states.
    pub random: InitResult,
}

impl ArmResult {
    /// Its results from dataset starts, or from random ones.
    pub fn init(&self, dataset: bool) -> &InitResult {
        if dataset { &self.dataset } else { &self.random }
    }
}

/// One scenario's results.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioResult {
    /// Wall time of the scenario, seconds.
    pub wall_time_s: f64,
    /// The observed swarm (the noise-free demonstrations) the `observed`
    /// figures are normalised against.
    pub observed: ObservedPool,
    /// Expert and random swarm, and every learner, by key.
    pub algorithms: BTreeMap<String, ArmResult>,
}

/// What `results.json` holds.
#[derive(Debug, Serialize)]
pub struct Results {
    /// `paper` or `sweep`.
    pub experiment: &'static str,
    /// The budget.
    pub budget: Budget,
    /// Per scenario.
    pub scenarios: BTreeMap<String, ScenarioResult>,
    /// Wall time, seconds.
    pub wall_time_s: f64,
    /// How to reproduce it.
    pub command: String,
}

/// The population standard deviation of `v` about its mean (0 for none).
pub(super) fn std(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// Each seed's mean return normalised from `random` (0) to `top` (1), and the
/// mean of those that are defined; none at all without a `top`.
pub(super) fn normalized_seeds(
    runs: &[Vec<f64>],
    random: f64,
    top: Option<f64>,
) -> (Option<f64>, Vec<Option<f64>>) {
    let per_seed: Vec<Option<f64>> = runs
        .iter()
        .map(|r| top.and_then(|t| normalized(mean(r), random, t)))
        .collect();
    let known: Vec<f64> = per_seed.iter().flatten().copied().collect();
    ((!known.is_empty()).then(|| mean(&known)), per_seed)
}

/// A normalised return to 3 decimals, or `n/a`.
pub(super) fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |v| format!("{v:.3}"))
}

/// A mean return to 2 decimals, or `n/a`.
fn fmt_return(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |v| format!("{v:.2}"))
}

/// What `results.md` says beyond the tables.
pub(super) struct Report<'a> {
    /// Its title.
    pub(super) title: &'a str,
    /// The paragraph naming the figures.
    pub(super) figures: &'a str,
    /// Who recorded the demonstrations, for the header: `the shipped experts`.
    pub(super) demonstrators: &'a str,
    /// The table rows, by key, in order.
    pub(super) keys: &'a [String],
}

/// Writes `results.json` and `results.md` (`report`'s title, the header, its
/// figures paragraph and the tables) to `out` and says where they are.
pub(super) fn publish(out: &Path, results: &Results, report: &Report) -> anyhow::Result<Published> {
    let mut md = String::new();
    header(&mut md, report, results);
    let _ = writeln!(md, "\n{}", report.figures);
    table(&mut md, results, report.keys);
    write_results(out, results, &md)?;
    Ok(Published {
        experiment: results.experiment.to_string(),
        wall_time_s: results.wall_time_s,
        results_md: out.join("results.md"),
    })
}

/// Where an experiment's results went.
#[derive(Debug, Clone)]
pub struct Published {
    /// `paper`, `sweep` or `zoo`.
    pub experiment: String,
    /// Seconds the experiment took.
    pub wall_time_s: f64,
    /// `results.md` (beside it `results.json` and the figures).
    pub results_md: std::path::PathBuf,
}

impl Published {
    /// The line an experiment ends with.
    pub fn line(&self) -> String {
        format!(
            "experiment {}: {:.0} s; results in {}",
            self.experiment,
            self.wall_time_s,
            self.results_md.display()
        )
    }
}

/// The results of `experiment`, timed from `start`.
pub(super) fn results(
    experiment: &'static str,
    budget: Budget,
    scenarios: BTreeMap<String, ScenarioResult>,
    start: std::time::Instant,
) -> Results {
    Results {
        experiment,
        budget,
        scenarios,
        wall_time_s: start.elapsed().as_secs_f64(),
        command: command_line(),
    }
}

fn header(md: &mut String, report: &Report, results: &Results) {
    let b = &results.budget;
    let _ = writeln!(md, "# {}\n", report.title);
    if b.quick {
        let _ = writeln!(
            md,
            "**`--quick`: smaller budgets than the paper's ({} demonstrations, {} learner episodes, {} evaluation episodes, one seed); these figures are not the paper's setting.**\n",
            b.demos, b.episodes, b.eval_episodes
        );
    }
    let _ = writeln!(
        md,
        "Command: `{}`. Demonstrations: {}, recorded to bags (pool seed {DEMO_SEED}) and read back. Learners: {} learner episodes, seeds {:?} unless a row says otherwise. Evaluation: {} episodes per init, seed {EVAL_SEED}, from the demonstrations' initial states (dataset) and from random ones; normalised = (learner - random) / (demonstrator - random) on the same starts, mean over seeds (per seed in brackets); vs observed = (learner - random) / (observed - random), the observed swarm being the noise-free demonstrations the dataset starts come from, each evaluation episode measured against the demonstration it starts from. Behaviour distance: sliced Wasserstein between cohesion-feature pairs of the learner's swarm and of the demonstrations. Behaviour score: the same distance over those pairs and each agent's relation to the fixed entities and its own track, from the random swarm (0) to the demonstrations' own spread, half of them against the other half (1). Standing still and random avoiding (a random swarm that never steps onto a fixed entity's cell) are baselines no one would call a twin. Total wall time {:.0} s on this machine.",
        results.command,
        report.demonstrators,
        b.episodes,
        b.seeds,
        b.eval_episodes,
        results.wall_time_s
    );
}

fn write_results(out: &Path, results: &Results, md: &str) -> anyhow::Result<()> {
    let json = out.join("results.json");
    std::fs::write(&json, serde_json::to_string_pretty(results)?)
        .with_context(|| format!("writing {}", json.display()))?;
    let path = out.join("results.md");
    std::fs::write(&path, md).with_context(|| format!("writing {}", path.display()))?;
    let _ = std::fs::remove_dir(out.join("scratch"));
    Ok(())
}

/// The normalised mean of `r`, with every seed's in brackets when there are
/// several.
fn per_seed(r: &InitResult) -> String {
    with_seeds(r.normalized_mean, &r.normalized_per_seed)
}

/// `mean`, with every seed's value in brackets when there are several.
fn with_seeds(mean: Option<f64>, seeds: &[Option<f64>]) -> String {
    let seeds: Vec<String> = seeds.iter().map(|v| fmt_opt(*v)).collect();
    if seeds.len() > 1 {
        format!("{} ({})", fmt_opt(mean), seeds.join(", "))
    } else {
        fmt_opt(mean)
    }
}

fn table(md: &mut String, results: &Results, keys: &[String]) {
    for (name, s) in &results.scenarios {
        let _ = writeln!(md, "\n### {name} ({:.0} s)\n", s.wall_time_s);
        let _ = writeln!(
            md,
            "Observed swarm: {} noise-free demonstrations, mean return {} on the dataset starts, {} over their own starts.\n",
            s.observed.demonstrations,
            fmt_return(s.observed.dataset_mean_return),
            fmt_return(s.observed.random_mean_return)
        );
        let _ = writeln!(
            md,
            "| learner | demos | epsilon | normalised, dataset starts | normalised, random starts | vs observed, dataset starts | behaviour, random starts | mean return (dataset) | std | mean return (random) | std | behaviour distance (dataset) | train s/seed |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        for key in keys {
            let Some(a) = s.algorithms.get(key) else {
                continue;
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.4} | {} |",
                a.label,
                a.demos,
                a.epsilon,
                per_seed(&a.dataset),
                per_seed(&a.random),
                with_seeds(
                    a.dataset.normalized_observed_mean,
                    &a.dataset.normalized_observed_per_seed
                ),
                with_seeds(a.random.behaviour_mean, &a.random.behaviour_per_seed),
                a.dataset.mean_return,
                a.dataset.std_return,
                a.random.mean_return,
                a.random.std_return,
                a.dataset.feature_distance,
                if a.train_wall_s.is_empty() {
                    "-".into()
                } else {
                    format!("{:.1}", mean(&a.train_wall_s))
                }
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn init(normalized: Option<f64>, observed: Option<f64>) -> InitResult {
        InitResult {
            normalized_mean: normalized,
            mean_return: 2.0,
            std_return: 1.0,
            normalized_per_seed: vec![normalized],
            feature_distance: 0.25,
            behaviour_mean: Some(0.5),
            behaviour_per_seed: vec![Some(0.5)],
            returns: vec![1.0, 3.0],
            observed_mean_return: Some(4.0),
            normalized_observed_mean: observed,
            normalized_observed_per_seed: vec![observed],
        }
    }

    #[test]
    fn each_seed_is_normalised_against_its_yardstick() {
        let runs = [vec![0.0, 2.0], vec![4.0, 4.0]];
        let (mean, seeds) = normalized_seeds(&runs, 0.0, Some(4.0));
        assert_eq!(seeds, vec![Some(0.25), Some(1.0)]);
        assert_eq!(mean, Some(0.625));
        assert_eq!(normalized_seeds(&runs, 0.0, None), (None, vec![None, None]));
        // A yardstick that scores as the random swarm gives no scale.
        assert_eq!(normalized_seeds(&runs, 4.0, Some(4.0)).0, None);
    }

    /// The observed swarm's column and line sit beside the expert's figures,
    /// which keep their place.
    #[test]
    fn the_table_has_the_observed_column() {
        let arm = ArmResult {
            label: "MA-GAIL".into(),
            demos: 10,
            epsilon: 0.0,
            train_wall_s: vec![1.5],
            dataset: init(Some(0.5), Some(0.75)),
            random: init(Some(0.25), None),
        };
        let scenario = ScenarioResult {
            wall_time_s: 3.0,
            observed: ObservedPool {
                demonstrations: 10,
                dataset_mean_return: Some(4.0),
                random_mean_return: Some(3.5),
            },
            algorithms: BTreeMap::from([("ma-gail".to_string(), arm)]),
        };
        let results = Results {
            experiment: "paper",
            budget: Budget {
                demos: 10,
                episodes: 1,
                eval_episodes: 2,
                seeds: vec![1],
                quick: true,
            },
            scenarios: BTreeMap::from([("homing".to_string(), scenario)]),
            wall_time_s: 3.0,
            command: "swarmtwin experiment paper".into(),
        };
        let mut md = String::new();
        table(&mut md, &results, &["ma-gail".to_string()]);
        assert!(
            md.contains("mean return 4.00 on the dataset starts, 3.50 over their own starts"),
            "{md}"
        );
        assert!(
            md.contains("| normalised, random starts | vs observed, dataset starts |"),
            "{md}"
        );
        assert!(
            md.contains("| MA-GAIL | 10 | 0 | 0.500 | 0.250 | 0.750 | 0.500 | 2.00 |"),
            "{md}"
        );
        let json = serde_json::to_value(&results).unwrap();
        let dataset = &json["scenarios"]["homing"]["algorithms"]["ma-gail"]["dataset"];
        assert_eq!(dataset["normalized_mean"], 0.5);
        assert_eq!(dataset["normalized_observed_mean"], 0.75);
        assert_eq!(
            json["scenarios"]["homing"]["observed"]["demonstrations"],
            10
        );
    }
}
