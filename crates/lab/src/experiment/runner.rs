//! One scenario's bench: the demonstration pools of its demonstrator (the
//! shipped expert, or any controller that flies the scenario, such as a zoo
//! member) recorded to bags and read back, the dataset starts, the baselines
//! (the demonstrator and the random swarm), the observed swarm (the noise-free
//! demonstrations' own returns on the same starts), and the training and
//! evaluation of every learner over its seeds, a given number at a time.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;
use swarm_ingest::PoseSource;
use swarm_learn::behaviour::BehaviourReference;
use swarm_learn::distance::{FeatureReference, demonstration_rows};
use swarm_learn::eval::{NeuralPolicy, normalized};
use swarm_learn::model::PolicyModel;
use swarm_sim::stats::mean;
use swarm_sim::{
    AvoidingRandomPolicy, Init, Policy, RandomPolicy, Scenario, StillPolicy, Track, run_episodes,
};

use super::results::{ArmResult, InitResult, ObservedPool, fmt_opt, normalized_seeds, std};
use super::{Arm, Budget, DEMO_SEED, EVAL_SEED};
use crate::eval::{demonstration_returns, observed_on_starts, observed_over_all};
use swarm_models::Controller;
use swarm_models::episode_returns;
use swarm_reconstruction::{Recipe, save_trained, train};

/// A scenario's shared material: demonstrations, starts, baselines.
pub(super) struct Bench {
    pub(super) scenario: Scenario,
    /// Demonstrations per epsilon (as text, for the key), the largest pool.
    pools: BTreeMap<String, Vec<Track>>,
    pub(super) dataset: Init,
    reference: FeatureReference,
    /// The behaviour score's yardstick, from the demonstrations used.
    behaviour: BehaviourReference,
    /// The random swarm's behaviour distance `(dataset, random)`: the score's 0.
    random_behaviour: (f64, f64),
    /// Who recorded the demonstrations: the normalisation's 1.
    pub(super) demonstrator: Controller,
    /// The demonstrator's network, where it has one.
    model: Option<PolicyModel>,
    /// `(dataset, random)` mean returns of demonstrator and random swarm.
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

/// Records `pool_size` episodes of `demonstrator` at each noise level of
/// `epsilons` to a scratch bag under `scratch` and reads them back as
/// demonstrations.
fn record_pools(
    scenario: &Scenario,
    demonstrator: &Controller,
    model: Option<&PolicyModel>,
    scratch: &Path,
    pool_size: usize,
    epsilons: &[f32],
) -> anyhow::Result<BTreeMap<String, Vec<Track>>> {
    let mut pools = BTreeMap::new();
    for &e in epsilons {
        let bag = scratch.join(format!("{}_{}_eps{e}", scenario.name, demonstrator.name()));
        let _ = std::fs::remove_dir_all(&bag);
        let eps = swarm_models::noisy_episodes(
            scenario,
            demonstrator.policy(scenario, model)?,
            e,
            pool_size,
            DEMO_SEED,
            true,
        )?;
        crate::bags_cmd::write_pool(&bag, scenario, &eps, None, true)?;
        let source = PoseSource::PoseTopics(swarm_msgs::topics::POSE_PATTERN.into());
        let demos =
            swarm_ingest::load_demonstrations(std::slice::from_ref(&bag), scenario, &source)?;
        std::fs::remove_dir_all(&bag)
            .with_context(|| format!("removing the scratch bag {}", bag.display()))?;
        pools.insert(eps_key(e), demos);
    }
    Ok(pools)
}

impl Bench {
    /// Records `demonstrator`'s pools, takes the dataset starts and the
    /// behaviour reference from the first `budget.demos` noise-free
    /// demonstrations, and flies the baselines.
    pub(super) fn new(
        scenario: Scenario,
        demonstrator: Controller,
        scratch: &Path,
        pool_size: usize,
        epsilons: &[f32],
        budget: &Budget,
    ) -> anyhow::Result<Self> {
        let model = demonstrator.model(&scenario)?;
        let pools = record_pools(
            &scenario,
            &demonstrator,
            model.as_ref(),
            scratch,
            pool_size,
            epsilons,
        )?;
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
        let behaviour = BehaviourReference::new(&scenario, used)?;
        let mut me = Self {
            scenario,
            pools,
            dataset,
            reference,
            behaviour,
            random_behaviour: (0.0, 0.0),
            demonstrator,
            model,
            expert_means: (0.0, 0.0),
            random_means: (0.0, 0.0),
            observed,
            baseline_rows: Vec::new(),
        };
        me.fly_baselines(n_used, budget.eval_episodes)?;
        Ok(me)
    }

    /// The demonstrator as a control-layer policy (a fresh one: a stateful
    /// controller starts every flight with nothing remembered).
    pub(super) fn demonstrator_policy(&self) -> anyhow::Result<Box<dyn Policy + '_>> {
        self.demonstrator
            .policy(&self.scenario, self.model.as_ref())
    }

    /// [`Bench::fly`] for the demonstrator.
    fn fly_demonstrator(&self, init: &Init, n: usize) -> anyhow::Result<Flight> {
        match &self.model {
            Some(model) => self.fly_model(model, init, n),
            None => self.fly(self.demonstrator_policy()?.as_mut(), init, n),
        }
    }

    /// Flies the demonstrator, the random swarm and the two baselines no one
    /// would call a twin (standing still, random but never onto a fixed
    /// entity) `n` episodes from both inits: the normalisation's ends and
    /// their rows of the table.
    fn fly_baselines(&mut self, n_used: usize, n: usize) -> anyhow::Result<()> {
        let both = |me: &Self,
                    policy: &mut dyn FnMut() -> Box<dyn Policy>|
         -> anyhow::Result<(Flight, Flight)> {
            Ok((
                me.fly(policy().as_mut(), &me.dataset, n)?,
                me.fly(policy().as_mut(), &Init::Random, n)?,
            ))
        };
        let expert = (
            self.fly_demonstrator(&self.dataset, n)?,
            self.fly_demonstrator(&Init::Random, n)?,
        );
        let random = both(self, &mut || Box::new(RandomPolicy))?;
        let still = both(self, &mut || Box::new(StillPolicy))?;
        let avoiding = both(self, &mut || Box::new(AvoidingRandomPolicy))?;
        self.expert_means = (mean(&expert.0.returns), mean(&expert.1.returns));
        self.random_means = (mean(&random.0.returns), mean(&random.1.returns));
        self.random_behaviour = (random.0.behaviour, random.1.behaviour);
        let (key, label) = match self.demonstrator {
            Controller::Expert => ("expert", "Expert".to_string()),
            ref other => ("controller", other.name()),
        };
        let row = |me: &Self, label: &str, demos: usize, flights: (Flight, Flight)| {
            me.arm_result(label, demos, 0.0, Vec::new(), vec![flights])
        };
        self.baseline_rows = vec![
            (key.into(), row(self, &label, n_used, expert)),
            ("random".into(), row(self, "Random", 0, random)),
            ("still".into(), row(self, "Standing still", 0, still)),
            (
                "avoiding".into(),
                row(self, "Random, avoiding", 0, avoiding),
            ),
        ];
        Ok(())
    }

    /// Flies `policy` for `n` episodes from `init`, once: every episode's true
    /// return, and the behaviour distances of those same episodes.
    fn fly(&self, policy: &mut dyn Policy, init: &Init, n: usize) -> anyhow::Result<Flight> {
        let eps = run_episodes(&self.scenario, policy, n, EVAL_SEED, init, true)?;
        let tracks: Vec<Track> = eps.iter().filter_map(|e| e.cells.clone()).collect();
        let rows = demonstration_rows(&self.scenario, &tracks)?;
        Ok(Flight {
            returns: episode_returns(&eps),
            distance: self.reference.distance(&rows)?,
            behaviour: self.behaviour.distance(&self.scenario, &tracks)?,
        })
    }

    /// [`Bench::fly`] for a model, as its card says it flies.
    fn fly_model(&self, model: &PolicyModel, init: &Init, n: usize) -> anyhow::Result<Flight> {
        model.check(&self.scenario)?;
        let mut policy = NeuralPolicy::as_carded(model);
        let out = self.fly(&mut policy, init, n)?;
        match policy.error {
            Some(e) => Err(e.into()),
            None => Ok(out),
        }
    }

    /// The bench's key in the results: the scenario's name for its shipped
    /// expert, `scenario/controller` for any other demonstrator.
    pub(super) fn key(&self) -> String {
        match self.demonstrator {
            Controller::Expert => self.scenario.name.clone(),
            ref other => format!("{}/{}", self.scenario.name, other.name()),
        }
    }

    fn init_result(&self, flights: &[&Flight], dataset: bool) -> InitResult {
        let (random, expert, observed, random_behaviour) = if dataset {
            (
                self.random_means.0,
                self.expert_means.0,
                self.observed.dataset_mean_return,
                self.random_behaviour.0,
            )
        } else {
            (
                self.random_means.1,
                self.expert_means.1,
                self.observed.random_mean_return,
                self.random_behaviour.1,
            )
        };
        let runs: Vec<Vec<f64>> = flights.iter().map(|f| f.returns.clone()).collect();
        let (normalized_mean, per_seed) = normalized_seeds(&runs, random, Some(expert));
        let (observed_mean, observed_per_seed) = normalized_seeds(&runs, random, observed);
        let behaviour_per_seed: Vec<Option<f64>> = flights
            .iter()
            .map(|f| self.behaviour.score(f.behaviour, random_behaviour))
            .collect();
        let known: Vec<f64> = behaviour_per_seed.iter().flatten().copied().collect();
        let distances: Vec<f64> = flights.iter().map(|f| f.distance).collect();
        let all: Vec<f64> = runs.concat();
        InitResult {
            normalized_mean,
            mean_return: mean(&all),
            std_return: std(&all),
            normalized_per_seed: per_seed,
            feature_distance: mean(&distances),
            behaviour_mean: (!known.is_empty()).then(|| mean(&known)),
            behaviour_per_seed,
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
        flights: Vec<(Flight, Flight)>,
    ) -> ArmResult {
        let dataset: Vec<&Flight> = flights.iter().map(|f| &f.0).collect();
        let random: Vec<&Flight> = flights.iter().map(|f| &f.1).collect();
        ArmResult {
            label: label.into(),
            demos,
            epsilon,
            train_wall_s,
            dataset: self.init_result(&dataset, true),
            random: self.init_result(&random, false),
        }
    }

    /// Trains one seed of `arm`, saves the model under `models` and flies it
    /// from both inits.
    fn run_seed(&self, arm: &Arm, seed: u64, n: usize, models: &Path) -> anyhow::Result<SeedRun> {
        let pool = self
            .pools
            .get(&eps_key(arm.epsilon))
            .context("no pool for this noise level")?;
        let demos = &pool[..arm.demos.min(pool.len())];
        let recipe = Recipe {
            seed,
            ..arm.recipe.clone()
        };
        let source = serde_json::json!({
            "experiment": "swarmtwin experiment",
            "demonstrator": self.demonstrator.name(),
            "epsilon": arm.epsilon,
            "pool_seed": DEMO_SEED,
        });
        let trained = train(&self.scenario, demos, &recipe, source, true)?;
        let dir = models.join(format!("{}-seed{seed}", arm.key));
        let _ = std::fs::remove_dir_all(&dir);
        save_trained(&dir, &self.scenario, &trained)?;
        let model = PolicyModel::from_parts(trained.card.clone(), &trained.record)?;
        let d = self.fly_model(&model, &self.dataset, n)?;
        let r = self.fly_model(&model, &Init::Random, n)?;
        let nd = normalized(mean(&d.returns), self.random_means.0, self.expert_means.0);
        let nr = normalized(mean(&r.returns), self.random_means.1, self.expert_means.1);
        log::info!(
            "  [{}] {} seed {seed}: trained in {:.1} s; normalised {} from dataset starts, {} from random starts",
            self.key(),
            arm.label,
            trained.wall_time_s,
            fmt_opt(nd),
            fmt_opt(nr)
        );
        Ok(SeedRun {
            demos: demos.len(),
            wall_s: trained.wall_time_s,
            flights: (d, r),
            model,
        })
    }

    /// Trains every arm with each of its seeds (`workers` at a time), saves
    /// the models under `models` and evaluates them. Returns, in the order of
    /// `arms`, each arm's result and its first seed's model. Every seed's
    /// training is fixed by its seed alone, so the results do not depend on
    /// `workers`; only the training wall times do (learners share the cores).
    pub(super) fn run(
        &self,
        arms: &[Arm],
        budget: &Budget,
        models: &Path,
        workers: usize,
    ) -> anyhow::Result<Vec<(ArmResult, PolicyModel)>> {
        let jobs: Vec<(usize, u64)> = arms
            .iter()
            .enumerate()
            .flat_map(|(i, arm)| {
                arm.seeds
                    .as_ref()
                    .unwrap_or(&budget.seeds)
                    .iter()
                    .map(move |&seed| (i, seed))
            })
            .collect();
        let done = run_jobs(&jobs, workers, |&(i, seed)| {
            self.run_seed(&arms[i], seed, budget.eval_episodes, models)
        })?;
        let mut per_arm: Vec<Vec<SeedRun>> = arms.iter().map(|_| Vec::new()).collect();
        for (&(i, _), run) in jobs.iter().zip(done) {
            per_arm[i].push(run);
        }
        arms.iter()
            .zip(per_arm)
            .map(|(arm, seeds)| {
                let demos = seeds.first().map_or(0, |s| s.demos);
                let (mut walls, mut flights) = (Vec::new(), Vec::new());
                let mut first = None;
                for s in seeds {
                    walls.push(s.wall_s);
                    flights.push(s.flights);
                    first.get_or_insert(s.model);
                }
                let first = first.with_context(|| format!("{} has no seed to run", arm.label))?;
                let result = self.arm_result(&arm.label, demos, arm.epsilon, walls, flights);
                Ok((result, first))
            })
            .collect()
    }
}

/// One seed of one learner: what it learned from, how long it trained, its
/// `(dataset, random)` flights, and the model.
struct SeedRun {
    demos: usize,
    wall_s: f64,
    flights: (Flight, Flight),
    model: PolicyModel,
}

/// One swarm's episodes from one init: their true returns, the cohesion
/// feature distance and the behaviour distance to the demonstrations.
struct Flight {
    returns: Vec<f64>,
    distance: f64,
    behaviour: f64,
}

/// Runs `job` on every item of `items`, `workers` at a time, and returns the
/// outcomes in the order of `items`; the first error (in that order) if any
/// failed. A failure stops workers from starting further items.
fn run_jobs<T: Sync, R: Send>(
    items: &[T],
    workers: usize,
    job: impl Fn(&T) -> anyhow::Result<R> + Sync,
) -> anyhow::Result<Vec<R>> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let slots: Mutex<Vec<Option<anyhow::Result<R>>>> =
        Mutex::new(items.iter().map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..workers.clamp(1, items.len().max(1)) {
            scope.spawn(|| {
                while !failed.load(Ordering::Relaxed) {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(k) else { break };
                    let outcome = job(item);
                    if outcome.is_err() {
                        failed.store(true, Ordering::Relaxed);
                    }
                    if let Ok(mut slots) = slots.lock() {
                        slots[k] = Some(outcome);
                    }
                }
            });
        }
    });
    let slots = slots
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a learner's thread panicked"))?;
    let mut out = Vec::with_capacity(items.len());
    for (k, slot) in slots.into_iter().enumerate() {
        match slot {
            Some(Ok(r)) => out.push(r),
            Some(Err(e)) => return Err(e),
            None if failed.load(Ordering::Relaxed) => continue,
            None => anyhow::bail!("learner {k} was never run"),
        }
    }
    if failed.load(Ordering::Relaxed) {
        anyhow::bail!("a learner failed without an error");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::run_jobs;

    #[test]
    fn jobs_come_back_in_order_and_the_first_error_wins() {
        for workers in [1, 2, 5] {
            let squares = run_jobs(&[1, 2, 3, 4, 5], workers, |&x| Ok(x * x)).unwrap();
            assert_eq!(squares, vec![1, 4, 9, 16, 25]);
            let err = run_jobs(&[1, 2, 3], workers, |&x| {
                if x >= 2 {
                    anyhow::bail!("item {x} failed")
                }
                Ok(x)
            })
            .unwrap_err();
            assert!(err.to_string().starts_with("item "), "{err}");
        }
        assert!(run_jobs(&[] as &[u8], 2, |&x| Ok(x)).unwrap().is_empty());
    }
}
