//! `swarmtwin experiment paper` and `experiment sweep`: the paper's evaluation
//! from scratch with fixed seeds. Expert demonstrations are recorded to bags and
//! read back (the same path as a live recording), each learner trains, and each
//! flies 200 episodes from the demonstrations' initial states (the paper's first
//! setup) and 200 from random ones (its second), beside the expert and the random
//! swarm on the same starts.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;
use swarm_bags::PoseSource;
use swarm_learn::distance::{FeatureReference, demonstration_rows};
use swarm_learn::eval::{NeuralPolicy, normalized};
use swarm_learn::magail::{DiscInputs, MagailConfig};
use swarm_learn::model::PolicyModel;
use swarm_sim::motion::fly_cells;
use swarm_sim::{Cell, GridMap, Init, MotionWorld, Policy, RandomPolicy, Scenario, run_episodes};

use crate::figures::{
    BarGroup, BoxPanel, HeatMap, TracePanel, box_plots, grouped_bars, heat_maps, marks, traces,
};
use crate::plot::{Series, line_chart};
use crate::reconstruct::{Algo, Preset, Recipe, save_trained, train};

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
    /// Training seeds, 1 to N (default: 3 for paper, 1 for sweep).
    pub seeds: Option<u64>,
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
        }
    }

    fn with(mut self, edit: impl FnOnce(&mut MagailConfig)) -> Self {
        edit(&mut self.recipe.imitation);
        self
    }
}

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

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn std(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn returns(eps: &[swarm_sim::Episode]) -> Vec<f64> {
    eps.iter().map(|e| f64::from(e.episode_return)).collect()
}

/// A scenario's shared material: demonstrations, starts, baselines.
struct Bench {
    scenario: Scenario,
    /// Demonstrations per epsilon (as text, for the key), the largest pool.
    pools: BTreeMap<String, Vec<Vec<Vec<Cell>>>>,
    dataset: Init,
    reference: FeatureReference,
    expert: PolicyModel,
    /// `(dataset, random)` mean returns of expert and random swarm.
    expert_means: (f64, f64),
    random_means: (f64, f64),
    baseline_rows: Vec<(String, ArmResult)>,
}

fn eps_key(e: f32) -> String {
    format!("{e}")
}

impl Bench {
    fn new(
        scenario: Scenario,
        scratch: &Path,
        pool_size: usize,
        epsilons: &[f32],
        budget: &Budget,
    ) -> anyhow::Result<Self> {
        let (expert, _) = crate::shipped::expert(&scenario.name)?;
        let mut pools = BTreeMap::new();
        for &e in epsilons {
            let bag = scratch.join(format!("{}_eps{e}", scenario.name));
            let _ = std::fs::remove_dir_all(&bag);
            let eps = crate::sim::noisy_episodes(
                &scenario,
                Box::new(NeuralPolicy::as_carded(&expert)),
                e,
                pool_size,
                DEMO_SEED,
                true,
            )?;
            crate::bags_cmd::write_pool(&bag, &scenario, &eps, None, true)?;
            let source = PoseSource::PoseTopics(swarm_msgs::topics::POSE_PATTERN.into());
            let demos = crate::bags_cmd::load_demonstrations(
                std::slice::from_ref(&bag),
                &scenario,
                &source,
            )?;
            std::fs::remove_dir_all(&bag)
                .with_context(|| format!("removing the scratch bag {}", bag.display()))?;
            pools.insert(eps_key(e), demos);
        }
        let clean = pools
            .get(&eps_key(0.0))
            .context("the experiment needs the noise-free pool")?;
        let used = &clean[..budget.demos.min(clean.len())];
        let n_used = used.len();
        let dataset = Init::Dataset(used.iter().filter_map(|d| d.first().cloned()).collect());
        let reference = FeatureReference::new(
            &demonstration_rows(&scenario, used)?,
            2 * scenario.feature_dim(),
            0,
        )?;
        let mut me = Self {
            scenario,
            pools,
            dataset,
            reference,
            expert,
            expert_means: (0.0, 0.0),
            random_means: (0.0, 0.0),
            baseline_rows: Vec::new(),
        };
        let n = budget.eval_episodes;
        let expert_model = me.expert.clone();
        let (ed, er) = (
            me.fly_model(&expert_model, &me.dataset, n)?,
            me.fly_model(&expert_model, &Init::Random, n)?,
        );
        let (rd, rr) = (
            me.fly(&mut RandomPolicy, &me.dataset, n)?,
            me.fly(&mut RandomPolicy, &Init::Random, n)?,
        );
        let (expert_runs, expert_d) = ((ed.0, er.0), (ed.1, er.1));
        let (random_runs, random_d) = ((rd.0, rr.0), (rd.1, rr.1));
        me.expert_means = (mean(&expert_runs.0), mean(&expert_runs.1));
        me.random_means = (mean(&random_runs.0), mean(&random_runs.1));
        let expert_row = me.arm_result(
            "Expert",
            n_used,
            0.0,
            Vec::new(),
            vec![expert_runs],
            vec![expert_d],
        );
        let random_row = me.arm_result(
            "Random",
            0,
            0.0,
            Vec::new(),
            vec![random_runs],
            vec![random_d],
        );
        me.baseline_rows = vec![("expert".into(), expert_row), ("random".into(), random_row)];
        Ok(me)
    }

    /// Flies `policy` for `n` episodes from `init`, once: every episode's true
    /// return, and the behaviour distance of those same episodes.
    fn fly(
        &self,
        policy: &mut dyn Policy,
        init: &Init,
        n: usize,
    ) -> anyhow::Result<(Vec<f64>, f64)> {
        let eps = run_episodes(&self.scenario, policy, n, EVAL_SEED, init, true)?;
        let tracks: Vec<Vec<Vec<Cell>>> = eps.iter().filter_map(|e| e.cells.clone()).collect();
        let rows = demonstration_rows(&self.scenario, &tracks)?;
        Ok((returns(&eps), self.reference.distance(&rows)?))
    }

    /// [`Bench::fly`] for a model, as its card says it flies.
    fn fly_model(
        &self,
        model: &PolicyModel,
        init: &Init,
        n: usize,
    ) -> anyhow::Result<(Vec<f64>, f64)> {
        model.check(&self.scenario)?;
        let mut policy = NeuralPolicy::as_carded(model);
        let out = self.fly(&mut policy, init, n)?;
        match policy.error {
            Some(e) => Err(e.into()),
            None => Ok(out),
        }
    }

    fn init_result(&self, runs: &[Vec<f64>], distances: &[f64], dataset: bool) -> InitResult {
        let (random, expert) = if dataset {
            (self.random_means.0, self.expert_means.0)
        } else {
            (self.random_means.1, self.expert_means.1)
        };
        let per_seed: Vec<Option<f64>> = runs
            .iter()
            .map(|r| normalized(mean(r), random, expert))
            .collect();
        let all: Vec<f64> = runs.concat();
        let known: Vec<f64> = per_seed.iter().flatten().copied().collect();
        InitResult {
            normalized_mean: (!known.is_empty()).then(|| mean(&known)),
            mean_return: mean(&all),
            std_return: std(&all),
            normalized_per_seed: per_seed,
            feature_distance: mean(distances),
            returns: all,
        }
    }

    fn arm_result(
        &self,
        label: &str,
        demos: usize,
        epsilon: f32,
        train_wall_s: Vec<f64>,
        runs: Vec<(Vec<f64>, Vec<f64>)>,
        distances: Vec<(f64, f64)>,
    ) -> ArmResult {
        let (d, r): (Vec<_>, Vec<_>) = runs.into_iter().unzip();
        let (dd, dr): (Vec<_>, Vec<_>) = distances.into_iter().unzip();
        ArmResult {
            label: label.into(),
            demos,
            epsilon,
            train_wall_s,
            dataset: self.init_result(&d, &dd, true),
            random: self.init_result(&r, &dr, false),
        }
    }

    /// Trains `arm` with every seed, saves the models under `models`, evaluates.
    /// Returns the result and the first seed's model.
    fn run(
        &self,
        arm: &Arm,
        budget: &Budget,
        models: &Path,
    ) -> anyhow::Result<(ArmResult, PolicyModel)> {
        let pool = self
            .pools
            .get(&eps_key(arm.epsilon))
            .context("no pool for this noise level")?;
        let demos = &pool[..arm.demos.min(pool.len())];
        let (mut walls, mut runs, mut distances, mut first) =
            (Vec::new(), Vec::new(), Vec::new(), None);
        let n = budget.eval_episodes;
        for &seed in &budget.seeds {
            let recipe = Recipe {
                seed,
                ..arm.recipe.clone()
            };
            let source = serde_json::json!({
                "experiment": "swarmtwin experiment",
                "expert": "shipped",
                "epsilon": arm.epsilon,
                "pool_seed": DEMO_SEED,
            });
            let trained = train(&self.scenario, demos, &recipe, source, true)?;
            let dir = models.join(format!("{}-seed{seed}", arm.key));
            let _ = std::fs::remove_dir_all(&dir);
            save_trained(&dir, &self.scenario, &trained)?;
            let model = PolicyModel::from_parts(trained.card.clone(), &trained.record)?;
            let (d, dd) = self.fly_model(&model, &self.dataset, n)?;
            let (r, dr) = self.fly_model(&model, &Init::Random, n)?;
            let dist = (dd, dr);
            let nd = normalized(mean(&d), self.random_means.0, self.expert_means.0);
            let nr = normalized(mean(&r), self.random_means.1, self.expert_means.1);
            println!(
                "  [{}] {} seed {seed}: trained in {:.1} s; normalised {} from dataset starts, {} from random starts",
                self.scenario.name,
                arm.label,
                trained.wall_time_s,
                fmt_opt(nd),
                fmt_opt(nr)
            );
            walls.push(trained.wall_time_s);
            runs.push((d, r));
            distances.push(dist);
            first.get_or_insert(model);
        }
        let first = first.context("no seed was run")?;
        Ok((
            self.arm_result(&arm.label, demos.len(), arm.epsilon, walls, runs, distances),
            first,
        ))
    }
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |v| format!("{v:.3}"))
}

fn coverage(
    scenario: &Scenario,
    policy: &mut dyn Policy,
    init: &Init,
    episodes: usize,
) -> anyhow::Result<Vec<u32>> {
    let (w, h) = (
        usize::from(scenario.grid.width),
        usize::from(scenario.grid.height),
    );
    let mut counts = vec![0u32; w * h];
    for ep in run_episodes(scenario, policy, episodes, EVAL_SEED, init, true)? {
        for row in ep.cells.iter().flatten() {
            for c in row {
                if let (Ok(x), Ok(y)) = (usize::try_from(c.x), usize::try_from(c.y))
                    && x < w
                    && y < h
                {
                    counts[y * w + x] += 1;
                }
            }
        }
    }
    Ok(counts)
}

fn trace(
    scenario: &Scenario,
    policy: &mut dyn Policy,
    init: &Init,
) -> anyhow::Result<Vec<Vec<(f64, f64)>>> {
    let ep = run_episodes(scenario, policy, 1, EVAL_SEED, init, true)?;
    let cells = ep
        .into_iter()
        .next()
        .and_then(|e| e.cells)
        .context("the traced episode recorded no cells")?;
    let mut world = MotionWorld::new(scenario);
    let t = fly_cells(&mut world, &cells)?;
    Ok((0..t.n_drones)
        .map(|d| {
            t.positions
                .iter()
                .skip(d)
                .step_by(t.n_drones)
                .map(|p| (p.x, p.y))
                .collect()
        })
        .collect())
}

/// Figures 1 and 4 for one scenario: traces and coverage of expert, learner
/// (and, for traces, random) from the same starts.
fn scenario_figures(bench: &Bench, learner: &PolicyModel, out: &Path) -> anyhow::Result<()> {
    let s = &bench.scenario;
    let map = GridMap::of(s);
    let marks_cells = marks(s);
    let expert = bench.expert.clone();
    let maps = vec![
        HeatMap {
            title: "expert".into(),
            width: s.grid.width,
            height: s.grid.height,
            counts: coverage(s, &mut NeuralPolicy::as_carded(&expert), &bench.dataset, 10)?,
            marks: marks_cells.clone(),
        },
        HeatMap {
            title: "MA-GAIL learner".into(),
            width: s.grid.width,
            height: s.grid.height,
            counts: coverage(s, &mut NeuralPolicy::as_carded(learner), &bench.dataset, 10)?,
            marks: marks_cells.clone(),
        },
    ];
    heat_maps(
        &out.join(format!("fig4_coverage_{}.png", s.name)),
        &format!("{}: cells visited in 10 episodes", s.name),
        &maps,
    )?;
    let metre_marks: Vec<(f64, f64, &'static str)> = marks_cells
        .iter()
        .map(|&(x, y, m)| {
            let (cx, cy) = map.centre(Cell::new(x as i16, y as i16));
            (cx, cy, m)
        })
        .collect();
    let panels = vec![
        TracePanel {
            title: "expert".into(),
            tracks: trace(s, &mut NeuralPolicy::as_carded(&expert), &bench.dataset)?,
            marks: metre_marks.clone(),
        },
        TracePanel {
            title: "MA-GAIL learner".into(),
            tracks: trace(s, &mut NeuralPolicy::as_carded(learner), &bench.dataset)?,
            marks: metre_marks.clone(),
        },
        TracePanel {
            title: "random".into(),
            tracks: trace(s, &mut RandomPolicy, &bench.dataset)?,
            marks: metre_marks,
        },
    ];
    traces(
        &out.join(format!("fig1_traces_{}.png", s.name)),
        &format!(
            "{}: motion-layer positions over one 300 s episode (dot: start)",
            s.name
        ),
        (
            f64::from(s.grid.width) * map.cell_x_m,
            f64::from(s.grid.height) * map.cell_y_m,
        ),
        &panels,
    )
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

fn write_results(out: &Path, results: &Results, md: &str) -> anyhow::Result<()> {
    let json = out.join("results.json");
    std::fs::write(&json, serde_json::to_string_pretty(results)?)
        .with_context(|| format!("writing {}", json.display()))?;
    let path = out.join("results.md");
    std::fs::write(&path, md).with_context(|| format!("writing {}", path.display()))?;
    let _ = std::fs::remove_dir(out.join("scratch"));
    Ok(())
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
            let per_seed = |r: &InitResult| {
                let seeds: Vec<String> =
                    r.normalized_per_seed.iter().map(|v| fmt_opt(*v)).collect();
                if seeds.len() > 1 {
                    format!("{} ({})", fmt_opt(r.normalized_mean), seeds.join(", "))
                } else {
                    fmt_opt(r.normalized_mean)
                }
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

/// `swarmtwin experiment paper`.
pub fn paper(args: &Settings) -> anyhow::Result<()> {
    let start = Instant::now();
    let budget = Budget::of(args, 3);
    let chosen = scenarios_of(args)?;
    let (scratch, models_root) = prepare(&args.out)?;
    let arms = vec![
        Arm::new(
            "ma-gail",
            "MA-GAIL",
            Algo::MaGail,
            Preset::Swarmtwin,
            &budget,
        ),
        Arm::new(
            "ma-gail-paper",
            "MA-GAIL (paper settings)",
            Algo::MaGail,
            Preset::Paper,
            &budget,
        ),
        Arm::new("bc", "BC", Algo::Bc, Preset::Swarmtwin, &budget),
        Arm::new(
            "ps-airl",
            "PS-AIRL",
            Algo::PsAirl,
            Preset::Swarmtwin,
            &budget,
        ),
    ];
    let mut scenarios = BTreeMap::new();
    let mut box_panels = Vec::new();
    let (mut bars_dataset, mut bars_random) = (Vec::new(), Vec::new());
    for scenario in chosen {
        let t0 = Instant::now();
        println!("experiment paper: {} ...", scenario.name);
        let bench = Bench::new(scenario, &scratch, budget.demos, &[0.0], &budget)?;
        let models = models_root.join(&bench.scenario.name);
        let mut algorithms: BTreeMap<String, ArmResult> =
            bench.baseline_rows.iter().cloned().collect();
        let mut learner = None;
        for arm in &arms {
            let (result, model) = bench.run(arm, &budget, &models)?;
            if arm.key == "ma-gail" {
                learner = Some(model);
            }
            algorithms.insert(arm.key.clone(), result);
        }
        if let Some(learner) = &learner {
            scenario_figures(&bench, learner, &args.out)?;
        }
        let order = [
            "expert",
            "ma-gail",
            "ma-gail-paper",
            "bc",
            "ps-airl",
            "random",
        ];
        box_panels.push(BoxPanel {
            title: bench.scenario.name.clone(),
            boxes: order
                .iter()
                .filter_map(|k| algorithms.get(*k))
                .map(|a| (short(&a.label), a.dataset.returns.clone()))
                .collect(),
        });
        let bars = |dataset: bool| BarGroup {
            name: bench.scenario.name.clone(),
            bars: order
                .iter()
                .filter_map(|k| algorithms.get(*k))
                .map(|a| {
                    let r = if dataset { &a.dataset } else { &a.random };
                    (a.label.clone(), r.normalized_mean.unwrap_or(f64::NAN))
                })
                .collect(),
        };
        bars_dataset.push(bars(true));
        bars_random.push(bars(false));
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "experiment paper: {} done in {wall:.0} s",
            bench.scenario.name
        );
        scenarios.insert(
            bench.scenario.name.clone(),
            ScenarioResult {
                wall_time_s: wall,
                algorithms,
            },
        );
    }
    box_plots(
        &args.out.join("fig2_returns_dataset_starts.png"),
        &format!(
            "True episode returns from dataset starts ({} demonstrations, {} episodes x {} seeds; * paper settings)",
            budget.demos,
            budget.eval_episodes,
            budget.seeds.len()
        ),
        "true episode return",
        &box_panels,
    )?;
    grouped_bars(
        &args.out.join("fig3_normalized_random_starts.png"),
        "Normalised return from random starts (random = 0, expert = 1)",
        "normalised return",
        &bars_random,
    )?;
    grouped_bars(
        &args.out.join("fig3b_normalized_dataset_starts.png"),
        "Normalised return from dataset starts (random = 0, expert = 1)",
        "normalised return",
        &bars_dataset,
    )?;
    let results = Results {
        experiment: "paper",
        budget,
        scenarios,
        wall_time_s: start.elapsed().as_secs_f64(),
        command: command_line(),
    };
    let mut md = String::new();
    header(&mut md, "The paper's evaluation, reproduced", &results);
    let _ = writeln!(
        md,
        "\nFigures: `fig1_traces_*.png` (Figure 1), `fig2_returns_dataset_starts.png` (Figure 2), `fig3_normalized_random_starts.png` and `fig3b_normalized_dataset_starts.png` (Figure 3), `fig4_coverage_*.png` (Figure 4)."
    );
    let keys: Vec<String> = [
        "expert",
        "ma-gail",
        "ma-gail-paper",
        "bc",
        "ps-airl",
        "random",
    ]
    .iter()
    .map(|k| (*k).to_string())
    .collect();
    table(&mut md, &results, &keys);
    write_results(&args.out, &results, &md)?;
    println!(
        "experiment paper: {:.0} s; results in {}",
        results.wall_time_s,
        args.out.join("results.md").display()
    );
    Ok(())
}

fn short(label: &str) -> String {
    label.replace(" (paper settings)", "*")
}

/// `swarmtwin experiment sweep`.
pub fn sweep(args: &Settings) -> anyhow::Result<()> {
    let start = Instant::now();
    let budget = Budget::of(args, 1);
    let chosen = scenarios_of(args)?;
    let (scratch, models_root) = prepare(&args.out)?;
    let counts: Vec<usize> = if budget.quick {
        vec![50, 100]
    } else {
        vec![200, 300, 400, 500]
    };
    let epsilons = [0.0f32, 0.25, 0.5];
    let base =
        |key: &str, label: &str| Arm::new(key, label, Algo::MaGail, Preset::Swarmtwin, &budget);
    let mut arms: Vec<Arm> = counts
        .iter()
        .map(|&n| Arm {
            demos: n,
            ..base(&format!("demos-{n}"), &format!("MA-GAIL-{n}"))
        })
        .collect();
    for &e in &epsilons[1..] {
        arms.push(Arm {
            epsilon: e,
            ..base(&format!("epsilon-{e}"), &format!("epsilon {e}"))
        });
    }
    let ablations: Vec<Arm> = vec![
        base("no-sharing", "no demonstration sharing").with(|c| c.share_demonstrations = false),
        base("shared-discriminator", "one shared discriminator")
            .with(|c| c.shared_discriminator = true),
        base("raw-observations", "raw observations").with(|c| c.inputs = DiscInputs::Observations),
        base("single-step", "single-step features").with(|c| c.transitions = false),
        base("forgetful", "no learner memory").with(|c| c.learner_buffer = 0),
        base("no-warm-start", "no BC warm start").with(|c| c.warm_start_epochs = 0),
        base("final-policy", "final policy, no selection").with(|c| c.select_every = 0),
        Arm::new(
            "paper-preset",
            "paper settings",
            Algo::MaGail,
            Preset::Paper,
            &budget,
        ),
    ];
    arms.extend(ablations.clone());
    let pool = counts.iter().copied().max().unwrap_or(budget.demos);
    let mut scenarios = BTreeMap::new();
    let mut demo_series = Vec::new();
    let (mut noise_bars, mut ablation_bars) = (Vec::new(), Vec::new());
    let reference_key = format!("demos-{}", budget.demos);
    for scenario in chosen {
        let t0 = Instant::now();
        println!("experiment sweep: {} ...", scenario.name);
        let bench = Bench::new(scenario, &scratch, pool, &epsilons, &budget)?;
        let models = models_root.join(&bench.scenario.name);
        let mut algorithms: BTreeMap<String, ArmResult> =
            bench.baseline_rows.iter().cloned().collect();
        for arm in &arms {
            let (result, _) = bench.run(arm, &budget, &models)?;
            algorithms.insert(arm.key.clone(), result);
        }
        let norm = |key: &str, dataset: bool| {
            algorithms
                .get(key)
                .and_then(|a| {
                    if dataset {
                        a.dataset.normalized_mean
                    } else {
                        a.random.normalized_mean
                    }
                })
                .unwrap_or(f64::NAN)
        };
        for dataset in [true, false] {
            demo_series.push((
                format!(
                    "{}, {} starts",
                    bench.scenario.name,
                    if dataset { "dataset" } else { "random" }
                ),
                counts
                    .iter()
                    .map(|&n| (n as f64, norm(&format!("demos-{n}"), dataset)))
                    .collect::<Vec<_>>(),
            ));
        }
        let mut noise = vec![("epsilon 0".to_string(), norm(&reference_key, true))];
        noise.extend(
            epsilons[1..]
                .iter()
                .map(|e| (format!("epsilon {e}"), norm(&format!("epsilon-{e}"), true))),
        );
        noise_bars.push(BarGroup {
            name: bench.scenario.name.clone(),
            bars: noise,
        });
        let mut abl = vec![(
            "MA-GAIL (all of it)".to_string(),
            norm(&reference_key, true),
        )];
        abl.extend(
            ablations
                .iter()
                .map(|a| (a.label.clone(), norm(&a.key, true))),
        );
        ablation_bars.push(BarGroup {
            name: bench.scenario.name.clone(),
            bars: abl,
        });
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "experiment sweep: {} done in {wall:.0} s",
            bench.scenario.name
        );
        scenarios.insert(
            bench.scenario.name.clone(),
            ScenarioResult {
                wall_time_s: wall,
                algorithms,
            },
        );
    }
    let series: Vec<Series> = demo_series
        .iter()
        .map(|(label, points)| Series {
            label,
            points: points.clone(),
        })
        .collect();
    line_chart(
        &args.out.join("sweep_demonstrations.png"),
        "MA-GAIL: normalised return against demonstrations",
        "demonstrations",
        "normalised return",
        &series,
    )?;
    grouped_bars(
        &args.out.join("sweep_noise.png"),
        "MA-GAIL from noisy experts (dataset starts; normalised against the clean expert)",
        "normalised return",
        &noise_bars,
    )?;
    grouped_bars(
        &args.out.join("sweep_ablations.png"),
        "What each idea buys (dataset starts)",
        "normalised return",
        &ablation_bars,
    )?;
    let results = Results {
        experiment: "sweep",
        budget,
        scenarios,
        wall_time_s: start.elapsed().as_secs_f64(),
        command: command_line(),
    };
    let mut md = String::new();
    header(
        &mut md,
        "Demonstrations, expert noise and ablations",
        &results,
    );
    let _ = writeln!(
        md,
        "\nFigures: `sweep_demonstrations.png`, `sweep_noise.png`, `sweep_ablations.png`. Noisy pools replace each expert action by a random one with probability epsilon; learners are normalised against the clean expert."
    );
    let mut keys = vec!["expert".to_string(), "random".to_string()];
    keys.extend(arms.iter().map(|a| a.key.clone()));
    table(&mut md, &results, &keys);
    write_results(&args.out, &results, &md)?;
    println!(
        "experiment sweep: {:.0} s; results in {}",
        results.wall_time_s,
        args.out.join("results.md").display()
    );
    Ok(())
}
