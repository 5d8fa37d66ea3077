//! `swarmtwin experiment paper`, `experiment sweep` and `experiment zoo`: the
//! paper's evaluation from scratch with fixed seeds. Demonstrations (of the
//! shipped experts, or for `zoo` of each stateful controller) are recorded to
//! bags and read back (the same path as a live recording), each learner trains,
//! and each flies 200 episodes from the demonstrations' initial states (the
//! paper's first setup) and 200 from random ones (its second), beside the
//! demonstrator and the random swarm on the same starts. Scores are normalised
//! against the demonstrator that recorded the demonstrations and, beside that,
//! against the demonstrations themselves (the observed swarm).
//!
//! This module holds the settings, the budget, the learners ([`Arm`]s) and the
//! loop over scenarios the experiments share; `runner` trains and flies one
//! scenario's learners, `results` holds the tables and `results.json`,
//! `figures` the per-scenario figures, and `paper`, `sweep` and `zoo` the
//! three experiments.

mod figures;
mod paper;
mod results;
mod runner;
mod sweep;
mod zoo;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;
use swarm_learn::magail::MagailConfig;
use swarm_learn::model::PolicyModel;
use swarm_sim::Scenario;

use swarm_models::Controller;
use swarm_reconstruction::{Algo, Preset, Recipe};

pub use paper::paper;
pub use results::{ArmResult, InitResult, ObservedPool, Published, Results, ScenarioResult};
pub use sweep::sweep;
pub use zoo::zoo;

use runner::Bench;

/// The seed of the demonstration pools.
const DEMO_SEED: u64 = 11;
/// The seed of every evaluation's starts and actions.
const EVAL_SEED: u64 = 0;

/// What `swarmtwin experiment paper|sweep` runs.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Folder for the plots, results.md, results.json and the trained models.
    pub out: PathBuf,
    /// Scenarios (default: the paper's three).
    pub scenarios: Option<Vec<String>>,
    /// Small budgets: a check in minutes, not the paper's setting.
    pub quick: bool,
    /// Training seeds, 1 to N (default: 3 for paper and zoo, 1 for sweep).
    pub seeds: Option<u64>,
    /// `zoo` only: the controllers (default: every zoo member of each scenario).
    pub controllers: Option<Vec<String>>,
    /// Learners trained at a time (default: [`default_jobs`]; `paper` 1).
    pub jobs: Option<usize>,
}

/// Threads a learner keeps busy: the generator's rollouts and updates, and
/// its discriminators in two blocks of one thread each.
const THREADS_PER_LEARNER: usize = 2;

/// Learners at a time that suit this machine: its cores over the threads a
/// learner keeps busy, at least 1.
pub fn default_jobs() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    (cores / THREADS_PER_LEARNER).max(1)
}

/// How big an experiment is.
#[derive(Debug, Clone, Serialize)]
pub struct Budget {
    /// Demonstrations per learner (the sweep varies it).
    pub demos: usize,
    /// Learner episodes (MA-GAIL, PS-AIRL).
    pub episodes: u64,
    /// Evaluation episodes per init.
    pub eval_episodes: usize,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// Whether this is `--quick` (not the paper's setting).
    pub quick: bool,
}

impl Budget {
    fn of(args: &Settings, seeds: usize) -> Self {
        let seeds = args.seeds.unwrap_or(seeds as u64).max(1);
        if args.quick {
            Self {
                demos: 100,
                episodes: 1_500,
                eval_episodes: 50,
                seeds: vec![1],
                quick: true,
            }
        } else {
            Self {
                demos: 400,
                episodes: 10_000,
                eval_episodes: 200,
                seeds: (1..=seeds).collect(),
                quick: false,
            }
        }
    }
}

/// One learner of an experiment.
#[derive(Debug, Clone)]
struct Arm {
    key: String,
    label: String,
    recipe: Recipe,
    demos: usize,
    epsilon: f32,
    /// Its own training seeds, where not the budget's.
    seeds: Option<Vec<u64>>,
}

impl Arm {
    fn new(key: &str, label: &str, algo: Algo, preset: Preset, budget: &Budget) -> Self {
        let mut imitation = preset.config();
        imitation.episodes = budget.episodes;
        Self {
            key: key.into(),
            label: label.into(),
            recipe: Recipe {
                algo,
                imitation,
                bc: swarm_learn::bc::BcConfig::default(),
                seed: 0,
            },
            demos: budget.demos,
            epsilon: 0.0,
            seeds: None,
        }
    }

    /// MA-GAIL with this project's preset (`ma-gail`).
    fn magail(budget: &Budget) -> Self {
        Self::new(
            "ma-gail",
            "MA-GAIL",
            Algo::MaGail,
            Preset::Swarmtwin,
            budget,
        )
    }

    /// Behaviour cloning (`bc`).
    fn bc(budget: &Budget) -> Self {
        Self::new("bc", "BC", Algo::Bc, Preset::Swarmtwin, budget)
    }

    /// PS-AIRL (`ps-airl`).
    fn ps_airl(budget: &Budget) -> Self {
        Self::new(
            "ps-airl",
            "PS-AIRL",
            Algo::PsAirl,
            Preset::Swarmtwin,
            budget,
        )
    }

    fn with(mut self, edit: impl FnOnce(&mut MagailConfig)) -> Self {
        edit(&mut self.recipe.imitation);
        self
    }
}

/// What an experiment runs in every scenario, and where it keeps its files.
struct Plan<'a> {
    /// `paper` or `sweep`, for the progress lines.
    experiment: &'static str,
    /// The budget.
    budget: &'a Budget,
    /// The learners, in order.
    arms: &'a [Arm],
    /// The learner whose first-seed model the per-scenario step receives.
    keep: Option<&'a str>,
    /// Demonstrations recorded per noise level.
    pool_size: usize,
    /// The expert noise levels to record pools for (0 among them).
    epsilons: &'a [f32],
    /// Where the pools are recorded.
    scratch: &'a Path,
    /// Where the trained models go, one folder per scenario.
    models_root: &'a Path,
    /// Learners trained at a time.
    workers: usize,
}

/// Runs `plan` in every scenario of `chosen`, with its demonstrator: the
/// baselines and every learner, each bench timed and announced; `each` then
/// sees the bench, its results and the kept learner (for its figures) before
/// the bench's wall time is taken. Results are keyed by [`Bench::key`].
fn run_scenarios(
    plan: &Plan,
    chosen: Vec<(Scenario, Controller)>,
    mut each: impl FnMut(
        &Bench,
        &BTreeMap<String, ArmResult>,
        Option<&PolicyModel>,
    ) -> anyhow::Result<()>,
) -> anyhow::Result<BTreeMap<String, ScenarioResult>> {
    let mut scenarios = BTreeMap::new();
    for (scenario, demonstrator) in chosen {
        let t0 = Instant::now();
        let bench = Bench::new(
            scenario,
            demonstrator,
            plan.scratch,
            plan.pool_size,
            plan.epsilons,
            plan.budget,
        )?;
        log::info!("{}: {} ...", plan.experiment, bench.key());
        let models = plan.models_root.join(bench.key());
        let mut algorithms: BTreeMap<String, ArmResult> =
            bench.baseline_rows.iter().cloned().collect();
        let mut learner = None;
        let trained = bench.run(plan.arms, plan.budget, &models, plan.workers)?;
        for (arm, (result, model)) in plan.arms.iter().zip(trained) {
            if plan.keep == Some(arm.key.as_str()) {
                learner = Some(model);
            }
            algorithms.insert(arm.key.clone(), result);
        }
        each(&bench, &algorithms, learner.as_ref())?;
        let wall = t0.elapsed().as_secs_f64();
        log::info!("{}: {} done in {wall:.0} s", plan.experiment, bench.key());
        scenarios.insert(
            bench.key(),
            ScenarioResult {
                wall_time_s: wall,
                observed: bench.observed,
                algorithms,
            },
        );
    }
    Ok(scenarios)
}

fn scenarios_of(args: &Settings) -> anyhow::Result<Vec<Scenario>> {
    let names: Vec<String> = match &args.scenarios {
        Some(list) => list.clone(),
        None => swarm_sim::scenario::BUILTIN
            .iter()
            .map(|(n, _)| (*n).to_string())
            .collect(),
    };
    let mut seen = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for name in &names {
        if name.trim().is_empty() {
            anyhow::bail!(
                "--scenarios has an empty name; give a comma-separated list such as `aggregation,homing`"
            );
        }
        if !seen.insert(name.clone()) {
            anyhow::bail!("--scenarios names `{name}` twice");
        }
        out.push(Scenario::resolve(name)?);
    }
    Ok(out)
}

/// Each scenario with its shipped expert as the demonstrator.
fn with_experts(scenarios: Vec<Scenario>) -> Vec<(Scenario, Controller)> {
    scenarios
        .into_iter()
        .map(|s| (s, Controller::Expert))
        .collect()
}

fn prepare(out: &Path) -> anyhow::Result<(PathBuf, PathBuf)> {
    if out.join("results.json").exists() || out.join("models").exists() {
        anyhow::bail!(
            "{} already holds an experiment; choose another --out (nothing was overwritten)",
            out.display()
        );
    }
    if out.exists() && !out.is_dir() {
        anyhow::bail!("--out {} is a file, not a folder", out.display());
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let scratch = out.join("scratch");
    let models = out.join("models");
    std::fs::create_dir_all(&scratch).with_context(|| format!("creating {}", scratch.display()))?;
    Ok((scratch, models))
}

fn command_line() -> String {
    let mut words = vec!["swarmtwin".to_string()];
    words.extend(std::env::args().skip(1));
    words.join(" ")
}
