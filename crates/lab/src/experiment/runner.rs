//! One scenario's bench: the demonstration pools (recorded to bags and read
//! back), the dataset starts, the baselines (expert and random swarm), the
//! observed swarm (the noise-free demonstrations' own returns on the same
//! starts), and the training and evaluation of one learner over every seed.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;
use swarm_bags::PoseSource;
use swarm_learn::distance::{FeatureReference, demonstration_rows};
use swarm_learn::eval::{NeuralPolicy, normalized};
use swarm_learn::model::PolicyModel;
use swarm_sim::stats::mean;
use swarm_sim::{Init, Policy, RandomPolicy, Scenario, Track, run_episodes};

use super::results::{ArmResult, InitResult, ObservedPool, fmt_opt, normalized_seeds, std};
use super::{Arm, Budget, DEMO_SEED, EVAL_SEED};
use crate::eval::{demonstration_returns, observed_on_starts, observed_over_all};
use crate::reconstruct::{Recipe, save_trained, train};
use crate::sim::episode_returns;

/// A scenario's shared material: demonstrations, starts, baselines.
pub(super) struct Bench {
    pub(super) scenario: Scenario,
    /// Demonstrations per epsilon (as text, for the key), the largest pool.
    pools: BTreeMap<String, Vec<Track>>,
    pub(super) dataset: Init,
    reference: FeatureReference,
    pub(super) expert: PolicyModel,
    /// `(dataset, random)` mean returns of expert and random swarm.
    expert_means: (f64, f64),
    random_means: (f64, f64),
    /// The noise-free demonstrations the dataset starts come from: their mean
    /// return on the dataset starts and over their own starts.
    pub(super) observed: ObservedPool,
    pub(super) baseline_rows: Vec<(String, ArmResult)>,
}

fn eps_key(e: f32) -> String {
    format!("{e}")
}

/// Records `pool_size` episodes of `expert` at each noise level of `epsilons`
/// to a scratch bag under `scratch` and reads them back as demonstrations.
fn record_pools(
    scenario: &Scenario,
    expert: &PolicyModel,
    scratch: &Path,
    pool_size: usize,
    epsilons: &[f32],
) -> anyhow::Result<BTreeMap<String, Vec<Track>>> {
    let mut pools = BTreeMap::new();
    for &e in epsilons {
        let bag = scratch.join(format!("{}_eps{e}", scenario.name));
        let _ = std::fs::remove_dir_all(&bag);
        let eps = crate::sim::noisy_episodes(
            scenario,
            Box::new(NeuralPolicy::as_carded(expert)),
            e,
            pool_size,
            DEMO_SEED,
            true,
        )?;
        crate::bags_cmd::write_pool(&bag, scenario, &eps, None, true)?;
        let source = PoseSource::PoseTopics(swarm_msgs::topics::POSE_PATTERN.into());
        let demos =
            crate::bags_cmd::load_demonstrations(std::slice::from_ref(&bag), scenario, &source)?;
        std::fs::remove_dir_all(&bag)
            .with_context(|| format!("removing the scratch bag {}", bag.display()))?;
        pools.insert(eps_key(e), demos);
    }
    Ok(pools)
}

impl Bench {
    /// Records the pools, takes the dataset starts and the behaviour reference
    /// from the first `budget.demos` noise-free demonstrations, and flies the
    /// baselines.
    pub(super) fn new(
        scenario: Scenario,
        scratch: &Path,
        pool_size: usize,
        epsilons: &[f32],
        budget: &Budget,
    ) -> anyhow::Result<Self> {
        let (expert, _) = crate::shipped::expert(&scenario.name)?;
        let pools = record_pools(&scenario, &expert, scratch, pool_size, epsilons)?;
        let clean = pools
            .get(&eps_key(0.0))
            .context("the experiment needs the noise-free pool")?;
        let used = &clean[..budget.demos.min(clean.len())];
        let n_used = used.len();
        let returns = demonstration_returns(&scenario, used)?;
        let observed = ObservedPool {
            demonstrations: returns.len(),
            dataset_mean_return: observed_on_starts(&returns, budget.eval_episodes),
            random_mean_return: observed_over_all(&returns),
        };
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
            observed,
            baseline_rows: Vec::new(),
        };
        me.fly_baselines(n_used, budget.eval_episodes)?;
        Ok(me)
    }

    /// Flies the expert and the random swarm `n` episodes from both inits: their
    /// means (the normalisation's ends) and their rows of the table.
    fn fly_baselines(&mut self, n_used: usize, n: usize) -> anyhow::Result<()> {
        let expert_model = self.expert.clone();
        let (ed, er) = (
            self.fly_model(&expert_model, &self.dataset, n)?,
            self.fly_model(&expert_model, &Init::Random, n)?,
        );
        let (rd, rr) = (
            self.fly(&mut RandomPolicy, &self.dataset, n)?,
            self.fly(&mut RandomPolicy, &Init::Random, n)?,
        );
        let (expert_runs, expert_d) = ((ed.0, er.0), (ed.1, er.1));
        let (random_runs, random_d) = ((rd.0, rr.0), (rd.1, rr.1));
        self.expert_means = (mean(&expert_runs.0), mean(&expert_runs.1));
        self.random_means = (mean(&random_runs.0), mean(&random_runs.1));
        let expert_row = self.arm_result(
            "Expert",
            n_used,
            0.0,
            Vec::new(),
            vec![expert_runs],
            vec![expert_d],
        );
        let random_row = self.arm_result(
            "Random",
            0,
            0.0,
            Vec::new(),
            vec![random_runs],
            vec![random_d],
        );
        self.baseline_rows = vec![("expert".into(), expert_row), ("random".into(), random_row)];
        Ok(())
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
        let tracks: Vec<Track> = eps.iter().filter_map(|e| e.cells.clone()).collect();
        let rows = demonstration_rows(&self.scenario, &tracks)?;
        Ok((episode_returns(&eps), self.reference.distance(&rows)?))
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
        let (random, expert, observed) = if dataset {
            (
                self.random_means.0,
                self.expert_means.0,
                self.observed.dataset_mean_return,
            )
        } else {
            (
                self.random_means.1,
                self.expert_means.1,
                self.observed.random_mean_return,
            )
        };
        let (normalized_mean, per_seed) = normalized_seeds(runs, random, Some(expert));
        let (observed_mean, observed_per_seed) = normalized_seeds(runs, random, observed);
        let all: Vec<f64> = runs.concat();
        InitResult {
            normalized_mean,
            mean_return: mean(&all),
            std_return: std(&all),
            normalized_per_seed: per_seed,
            feature_distance: mean(distances),
            returns: all,
            observed_mean_return: observed,
            normalized_observed_mean: observed_mean,
            normalized_observed_per_seed: observed_per_seed,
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
    pub(super) fn run(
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
