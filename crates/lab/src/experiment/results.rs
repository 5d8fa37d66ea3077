//! What an experiment reports: the result types `results.json` serialises, the
//! statistics they are made of, and `results.md` (its header and one table per
//! scenario).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use serde::Serialize;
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
    /// Every episode's return, seeds one after another.
    pub returns: Vec<f64>,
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

/// One scenario's results.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioResult {
    /// Wall time of the scenario, seconds.
    pub wall_time_s: f64,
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

/// A normalised return to 3 decimals, or `n/a`.
pub(super) fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |v| format!("{v:.3}"))
}

/// What `results.md` says beyond the tables.
pub(super) struct Report<'a> {
    /// Its title.
    pub(super) title: &'a str,
    /// The paragraph naming the figures.
    pub(super) figures: &'a str,
    /// The table rows, by key, in order.
    pub(super) keys: &'a [String],
}

/// Writes `results.json` and `results.md` (`report`'s title, the header, its
/// figures paragraph and the tables) to `out` and says where they are.
pub(super) fn publish(out: &Path, results: &Results, report: &Report) -> anyhow::Result<()> {
    let mut md = String::new();
    header(&mut md, report.title, results);
    let _ = writeln!(md, "\n{}", report.figures);
    table(&mut md, results, report.keys);
    write_results(out, results, &md)?;
    println!(
        "experiment {}: {:.0} s; results in {}",
        results.experiment,
        results.wall_time_s,
        out.join("results.md").display()
    );
    Ok(())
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

fn header(md: &mut String, title: &str, results: &Results) {
    let b = &results.budget;
    let _ = writeln!(md, "# {title}\n");
    if b.quick {
        let _ = writeln!(
            md,
            "**`--quick`: smaller budgets than the paper's ({} demonstrations, {} learner episodes, {} evaluation episodes, one seed); these figures are not the paper's setting.**\n",
            b.demos, b.episodes, b.eval_episodes
        );
    }
    let _ = writeln!(
        md,
        "Command: `{}`. Demonstrations: the shipped experts, recorded to bags (pool seed {DEMO_SEED}) and read back. Learners: {} learner episodes, seeds {:?}. Evaluation: {} episodes per init, seed {EVAL_SEED}, from the demonstrations' initial states (dataset) and from random ones; normalised = (learner - random) / (expert - random) on the same starts, mean over seeds (per seed in brackets). Behaviour distance: sliced Wasserstein between cohesion-feature pairs of the learner's swarm and of the demonstrations. Total wall time {:.0} s on this machine.",
        results.command, b.episodes, b.seeds, b.eval_episodes, results.wall_time_s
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
    let seeds: Vec<String> = r.normalized_per_seed.iter().map(|v| fmt_opt(*v)).collect();
    if seeds.len() > 1 {
        format!("{} ({})", fmt_opt(r.normalized_mean), seeds.join(", "))
    } else {
        fmt_opt(r.normalized_mean)
    }
}

fn table(md: &mut String, results: &Results, keys: &[String]) {
    for (name, s) in &results.scenarios {
        let _ = writeln!(md, "\n### {name} ({:.0} s)\n", s.wall_time_s);
        let _ = writeln!(
            md,
            "| learner | demos | epsilon | normalised, dataset starts | normalised, random starts | mean return (dataset) | std | mean return (random) | std | behaviour distance (dataset) | train s/seed |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
        for key in keys {
            let Some(a) = s.algorithms.get(key) else {
                continue;
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.4} | {} |",
                a.label,
                a.demos,
                a.epsilon,
                per_seed(&a.dataset),
                per_seed(&a.random),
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
