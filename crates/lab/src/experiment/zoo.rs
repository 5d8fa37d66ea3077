//! `swarmtwin experiment zoo`: every controller of the zoo of stateful swarms
//! ([`swarm_sim::zoo`]) as a hidden swarm. Each records its own demonstrations;
//! MA-GAIL (on all of them and on half), BC and PS-AIRL learn from them, and
//! each learner is normalised against the controller itself (random 0, the
//! controller 1) on the same starts.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::time::Instant;

use anyhow::bail;
use swarm_sim::{Scenario, zoo};

use super::results::{ArmResult, Published, Report, ScenarioResult, fmt_opt, publish, results};
use super::{Arm, Budget, Plan, Settings, prepare, run_scenarios, scenarios_of};
use swarm_figures::charts::{BarGroup, grouped_bars};
use swarm_models::Controller;
use swarm_reconstruction::{Algo, Preset};

/// What MA-GAIL must reach from random starts on all the demonstrations, and
/// on half of them.
const TARGET_FULL: f64 = 0.85;
/// MA-GAIL's behaviour score from random starts must reach this too: a
/// return reached by another behaviour is no twin.
const TARGET_BEHAVIOUR: f64 = 0.8;
const TARGET_HALF: f64 = 0.8;

/// Learner episodes of `--quick` (the other experiments' 1,500 would take
/// the nine controllers' run to about 10 minutes on 2 cores).
const QUICK_EPISODES: u64 = 1_000;

/// The key of MA-GAIL on half the demonstrations.
fn half_key(budget: &Budget) -> String {
    format!("ma-gail-{}", budget.demos / 2)
}

/// The zoo's learners: MA-GAIL on all the demonstrations and on half of
/// them, and BC, each with every seed; PS-AIRL with the first seed only (it
/// trains about as long as MA-GAIL, and one seed keeps the full run well
/// under 90 minutes on 2 cores).
fn arms(budget: &Budget) -> Vec<Arm> {
    let first = budget.seeds.first().copied().unwrap_or(1);
    let half = budget.demos / 2;
    vec![
        Arm::magail(budget),
        Arm {
            demos: half,
            ..Arm::new(
                &half_key(budget),
                &format!("MA-GAIL-{half}"),
                Algo::MaGail,
                Preset::Swarmtwin,
                budget,
            )
        },
        Arm::bc(budget),
        Arm {
            label: format!("PS-AIRL (seed {first})"),
            seeds: Some(vec![first]),
            ..Arm::ps_airl(budget)
        },
    ]
}

/// The row keys of every table, in order.
fn order(budget: &Budget) -> Vec<String> {
    [
        "controller",
        "ma-gail",
        &half_key(budget),
        "bc",
        "ps-airl",
        "random",
        "still",
        "avoiding",
    ]
    .iter()
    .map(|k| (*k).to_string())
    .collect()
}

/// Every zoo controller of each chosen scenario, or those of `only` (each
/// of which must fly in at least one of them).
fn benches(
    scenarios: Vec<Scenario>,
    only: Option<&[String]>,
) -> anyhow::Result<Vec<(Scenario, Controller)>> {
    if let Some(only) = only {
        for name in only {
            if zoo::member(name).is_none() {
                bail!(
                    "--controllers names `{name}`, which is not in the zoo: choose from {}",
                    zoo::MEMBERS
                        .iter()
                        .map(|m| m.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            if !scenarios
                .iter()
                .any(|s| zoo::names_for(s).contains(&name.as_str()))
            {
                bail!(
                    "--controllers names `{name}`, which flies in none of the chosen scenarios ({})",
                    scenarios
                        .iter()
                        .map(|s| s.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
    }
    let mut out = Vec::new();
    for scenario in scenarios {
        for name in zoo::names_for(&scenario) {
            if only.is_none_or(|o| o.iter().any(|n| n == name)) {
                out.push((scenario.clone(), Controller::Zoo(name.to_string())));
            }
        }
    }
    Ok(out)
}

/// The behaviour score of `key` in `bench` from random starts.
fn behaviour(bench: &ScenarioResult, key: &str) -> Option<f64> {
    bench.algorithms.get(key)?.random.behaviour_mean
}

/// The normalised mean of `key` in `bench` from random or dataset starts.
fn norm(bench: &ScenarioResult, key: &str, dataset: bool) -> Option<f64> {
    bench.algorithms.get(key)?.init(dataset).normalized_mean
}

/// Whether MA-GAIL met the bar on one bench, and if not by how much it fell
/// short: `(met, what it says)`.
fn verdict(bench: &ScenarioResult, half: &str) -> (bool, String) {
    let full = norm(bench, "ma-gail", false);
    let halved = norm(bench, half, false);
    let bc = norm(bench, "bc", false);
    let mut short = Vec::new();
    match full {
        Some(v) if v >= TARGET_FULL => {}
        Some(v) => short.push(format!("{:.3} below {TARGET_FULL}", TARGET_FULL - v)),
        None => short.push("no normalised score".into()),
    }
    match halved {
        Some(v) if v >= TARGET_HALF => {}
        Some(v) => short.push(format!(
            "on half the demonstrations {:.3} below {TARGET_HALF}",
            TARGET_HALF - v
        )),
        None => short.push("no normalised score on half the demonstrations".into()),
    }
    if let (Some(m), Some(b)) = (full, bc)
        && m < b
    {
        short.push(format!("{:.3} below BC", b - m));
    }
    match behaviour(bench, "ma-gail") {
        Some(v) if v >= TARGET_BEHAVIOUR => {}
        Some(v) => short.push(format!(
            "behaviour {:.3} below {TARGET_BEHAVIOUR}",
            TARGET_BEHAVIOUR - v
        )),
        None => short.push("no behaviour score".into()),
    }
    if short.is_empty() {
        (true, "met".into())
    } else {
        (false, format!("short: {}", short.join("; ")))
    }
}

/// The summary table of `results.md`: one row per controller, the learners
/// normalised from random starts (dataset starts in brackets), and whether
/// MA-GAIL met the bar.
fn summary(scenarios: &BTreeMap<String, ScenarioResult>, budget: &Budget) -> String {
    let half = half_key(budget);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "\n\n## Summary\n\nNormalised return against each controller (random 0, the controller 1) from random starts, dataset starts in brackets; MA-GAIL must reach {TARGET_FULL} from random starts with {} demonstrations, {TARGET_HALF} with {}, at least BC's score, and a behaviour score of {TARGET_BEHAVIOUR} from random starts (random 0, 1 at the demonstrations' own spread).\n",
        budget.demos,
        budget.demos / 2
    );
    let _ = writeln!(
        md,
        "| scenario/controller | controller return (random starts) | random | MA-GAIL | MA-GAIL-{} | BC | PS-AIRL | behaviour: MA-GAIL | BC | still | avoiding | MA-GAIL verdict |",
        budget.demos / 2
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut met = 0;
    for (key, bench) in scenarios {
        let cell = |k: &str| {
            format!(
                "{} ({})",
                fmt_opt(norm(bench, k, false)),
                fmt_opt(norm(bench, k, true))
            )
        };
        let ret = |k: &str| {
            bench
                .algorithms
                .get(k)
                .map_or("n/a".into(), |a| format!("{:.2}", a.random.mean_return))
        };
        let (ok, says) = verdict(bench, &half);
        met += usize::from(ok);
        let _ = writeln!(
            md,
            "| {key} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {says} |",
            ret("controller"),
            ret("random"),
            cell("ma-gail"),
            cell(&half),
            cell("bc"),
            cell("ps-airl"),
            fmt_opt(behaviour(bench, "ma-gail")),
            fmt_opt(behaviour(bench, "bc")),
            fmt_opt(behaviour(bench, "still")),
            fmt_opt(behaviour(bench, "avoiding")),
        );
    }
    let _ = writeln!(
        md,
        "\nMA-GAIL met the bar on {met} of {} controllers.",
        scenarios.len()
    );
    md
}

/// The figures: per scenario, each controller's learners normalised from
/// random and from dataset starts.
fn draw(
    out: &std::path::Path,
    scenarios: &BTreeMap<String, ScenarioResult>,
    keys: &[String],
) -> anyhow::Result<Vec<String>> {
    let mut by_scenario: BTreeMap<&str, Vec<(&str, &ScenarioResult)>> = BTreeMap::new();
    for (key, bench) in scenarios {
        let (scenario, controller) = key.split_once('/').unwrap_or((key, key));
        by_scenario
            .entry(scenario)
            .or_default()
            .push((controller, bench));
    }
    let learners: Vec<&String> = keys
        .iter()
        .filter(|k| !["controller", "random", "still", "avoiding"].contains(&k.as_str()))
        .collect();
    let mut files = Vec::new();
    for (scenario, benches) in by_scenario {
        for (dataset, init) in [(false, "random"), (true, "dataset")] {
            let groups: Vec<BarGroup> = benches
                .iter()
                .map(|(controller, bench)| BarGroup {
                    name: (*controller).to_string(),
                    bars: learners
                        .iter()
                        .filter_map(|k| bench.algorithms.get(*k))
                        .map(|a: &ArmResult| {
                            (
                                a.label.clone(),
                                a.init(dataset).normalized_mean.unwrap_or(f64::NAN),
                            )
                        })
                        .collect(),
                })
                .collect();
            let file = format!("zoo_{scenario}_{init}_starts.png");
            grouped_bars(
                &out.join(&file),
                &format!(
                    "{scenario}: normalised return from {init} starts (random = 0, controller = 1)"
                ),
                "normalised return",
                &groups,
            )?;
            files.push(file);
        }
    }
    Ok(files)
}

/// `swarmtwin experiment zoo`.
pub fn zoo(args: &Settings) -> anyhow::Result<Published> {
    let start = Instant::now();
    let mut budget = Budget::of(args, 3);
    if budget.quick {
        budget.episodes = QUICK_EPISODES;
    }
    let chosen = benches(scenarios_of(args)?, args.controllers.as_deref())?;
    let (scratch, models_root) = prepare(&args.out)?;
    let arms = arms(&budget);
    let plan = Plan {
        experiment: "zoo",
        budget: &budget,
        arms: &arms,
        keep: None,
        pool_size: budget.demos,
        epsilons: &[0.0],
        scratch: &scratch,
        models_root: &models_root,
        // Each learner trains as its seed alone fixes, so only the `train
        // s/seed` column (wall time while sharing the cores) depends on this.
        workers: args.jobs.unwrap_or_else(super::default_jobs),
    };
    let scenarios = run_scenarios(&plan, chosen, |_, _, _| Ok(()))?;
    let keys = order(&budget);
    let files = draw(&args.out, &scenarios, &keys)?;
    let mut figures = format!(
        "Figures: {}.",
        files
            .iter()
            .map(|f| format!("`{f}`"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    figures.push_str(&summary(&scenarios, &budget));
    publish(
        &args.out,
        &results("zoo", budget, scenarios, start),
        &Report {
            title: "The zoo of stateful swarms, reconstructed",
            figures: &figures,
            keys: &keys,
            demonstrators: "each zoo controller, flown as a hidden swarm",
        },
    )
}

#[cfg(test)]
mod tests {
    use super::super::results::{InitResult, ObservedPool};
    use super::super::runner::Bench;
    use super::*;

    /// A zoo controller as the demonstrator: its bench is keyed by scenario
    /// and controller, its own row scores 1 and random 0 on both inits, an
    /// arm with its own seeds trains only those, and a seed's learner is the
    /// same trained beside another on two workers as trained alone.
    #[test]
    fn a_zoo_bench_is_normalised_against_its_controller() {
        let dir = std::env::temp_dir().join(format!("swarm-lab-zoo-{}", std::process::id()));
        let scratch = dir.join("scratch");
        std::fs::create_dir_all(&scratch).unwrap();
        let budget = Budget {
            demos: 20,
            episodes: 50,
            eval_episodes: 10,
            seeds: vec![1, 2],
            quick: true,
        };
        let bench = Bench::new(
            scenario("homing"),
            Controller::Zoo("persistent".into()),
            &scratch,
            budget.demos,
            &[0.0],
            &budget,
        )
        .unwrap();
        assert_eq!(bench.key(), "homing/persistent");
        let rows: BTreeMap<String, ArmResult> = bench.baseline_rows.iter().cloned().collect();
        let controller = &rows["controller"];
        assert_eq!(controller.label, "persistent");
        for init in [&controller.dataset, &controller.random] {
            let n = init.normalized_mean.unwrap();
            assert!((n - 1.0).abs() < 1e-9, "{n}");
        }
        for init in [&rows["random"].dataset, &rows["random"].random] {
            assert!(init.normalized_mean.unwrap().abs() < 1e-9);
        }
        // The controller homes: far above the random swarm.
        assert!(controller.random.mean_return > rows["random"].random.mean_return + 50.0);
        let bc = Arm::new("bc", "BC", Algo::Bc, Preset::Swarmtwin, &budget);
        let second = Arm {
            seeds: Some(vec![2]),
            ..Arm::new("bc-2", "BC seed 2", Algo::Bc, Preset::Swarmtwin, &budget)
        };
        let models = dir.join("models");
        let beside = bench.run(&[bc], &budget, &models, 2).unwrap();
        let alone = bench.run(&[second], &budget, &models, 1).unwrap();
        assert_eq!(beside[0].0.random.normalized_per_seed.len(), 2);
        assert_eq!(alone[0].0.random.normalized_per_seed.len(), 1);
        assert_eq!(
            beside[0].0.random.returns[10..],
            alone[0].0.random.returns[..],
            "seed 2 flew differently when trained beside another learner"
        );
        for model in ["bc-seed1", "bc-seed2", "bc-2-seed2"] {
            assert!(dir.join("models").join(model).is_dir(), "{model} not saved");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn init(normalized: f64) -> InitResult {
        InitResult {
            normalized_mean: Some(normalized),
            mean_return: normalized,
            std_return: 0.0,
            normalized_per_seed: vec![Some(normalized)],
            feature_distance: 0.0,
            behaviour_mean: Some(normalized),
            behaviour_per_seed: vec![Some(normalized)],
            returns: vec![normalized],
            observed_mean_return: None,
            normalized_observed_mean: None,
            normalized_observed_per_seed: vec![None],
        }
    }

    /// A bench whose learners scored `(key, random starts)`.
    fn bench(scores: &[(&str, f64)]) -> ScenarioResult {
        ScenarioResult {
            wall_time_s: 1.0,
            observed: ObservedPool {
                demonstrations: 4,
                dataset_mean_return: None,
                random_mean_return: None,
            },
            algorithms: scores
                .iter()
                .map(|&(k, v)| {
                    let arm = ArmResult {
                        label: k.into(),
                        demos: 4,
                        epsilon: 0.0,
                        train_wall_s: vec![],
                        dataset: init(v),
                        random: init(v),
                    };
                    (k.to_string(), arm)
                })
                .collect(),
        }
    }

    #[test]
    fn the_verdict_names_each_shortfall() {
        let ok = bench(&[("ma-gail", 0.9), ("ma-gail-200", 0.8), ("bc", 0.9)]);
        assert_eq!(verdict(&ok, "ma-gail-200"), (true, "met".into()));
        let short = bench(&[("ma-gail", 0.6), ("ma-gail-200", 0.5), ("bc", 0.7)]);
        let (met, says) = verdict(&short, "ma-gail-200");
        assert!(!met);
        assert!(says.contains("0.250 below 0.85"), "{says}");
        assert!(
            says.contains("half the demonstrations 0.300 below 0.8"),
            "{says}"
        );
        assert!(says.contains("0.100 below BC"), "{says}");
        assert!(says.contains("behaviour 0.200 below 0.8"), "{says}");
        let (met, says) = verdict(&bench(&[("bc", 0.7)]), "ma-gail-200");
        assert!(!met && says.contains("no normalised score"), "{says}");
        let mut scenarios = BTreeMap::new();
        scenarios.insert("homing/convoy".to_string(), ok);
        scenarios.insert("obstacle_avoidance/sweeper".to_string(), short);
        let budget = Budget {
            demos: 400,
            episodes: 1,
            eval_episodes: 1,
            seeds: vec![1],
            quick: false,
        };
        let md = summary(&scenarios, &budget);
        assert!(md.contains("| homing/convoy |"), "{md}");
        assert!(md.contains("met the bar on 1 of 2 controllers"), "{md}");
    }

    fn scenario(name: &str) -> Scenario {
        Scenario::resolve(name).unwrap()
    }

    #[test]
    fn every_zoo_member_is_a_bench_once() {
        let all = benches(
            vec![
                scenario("aggregation"),
                scenario("homing"),
                scenario("obstacle_avoidance"),
            ],
            None,
        )
        .unwrap();
        let keys: Vec<String> = all
            .iter()
            .map(|(s, c)| format!("{}/{}", s.name, c.name()))
            .collect();
        assert_eq!(keys.len(), 9, "{keys:?}");
        for m in zoo::MEMBERS {
            assert!(keys.iter().any(|k| k.ends_with(&format!("/{}", m.name))));
        }
        let picked = benches(
            vec![scenario("homing")],
            Some(&["convoy".to_string(), "scripted".to_string()]),
        )
        .unwrap();
        assert_eq!(picked.len(), 2);
        let err = benches(vec![scenario("homing")], Some(&["sweeper".to_string()]))
            .unwrap_err()
            .to_string();
        assert!(err.contains("none of the chosen scenarios"), "{err}");
        let err = benches(vec![scenario("homing")], Some(&["flock".to_string()]))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("not in the zoo") && err.contains("sweeper"),
            "{err}"
        );
    }
}
