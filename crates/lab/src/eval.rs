//! `swarmtwin eval`: a model's true episode return over many episodes, beside the
//! random swarm and the scenario's expert on the same initial states.

use serde::Serialize;
use swarm_learn::distance::{FeatureReference, demonstration_rows};
use swarm_learn::eval::{NeuralPolicy, normalized};
use swarm_learn::model::PolicyModel;
use swarm_sim::stats::mean;
use swarm_sim::{Episode, Init, Policy, RandomPolicy, Scenario, Track, run_episodes};

use std::path::PathBuf;

use swarm_bags::PoseSource;

use crate::model_io::load_model;
use crate::shipped;
use crate::sim::{ReturnStats, episode_returns as returns};

/// Where evaluation episodes start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InitFrom {
    /// Random distinct free cells from the seed (unforeseen states).
    Random,
    /// The initial states found in a bag's demonstrations.
    Dataset,
}

impl InitFrom {
    /// `random` or `dataset`, as the command line and the reports say it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Random => "random",
            Self::Dataset => "dataset",
        }
    }
}

/// What `swarmtwin eval` evaluates.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The model folder.
    pub model: PathBuf,
    /// Scenario name or file.
    pub scenario: String,
    /// Episodes.
    pub episodes: u32,
    /// Where episodes start.
    pub init: InitFrom,
    /// Demonstrations: their initial states for [`InitFrom::Dataset`], and each
    /// swarm's behaviour distance to them.
    pub bag: Option<PathBuf>,
    /// Seed of the initial states.
    pub seed: u64,
    /// The expert to normalise against (default: the shipped one).
    pub expert: Option<PathBuf>,
    /// Print one JSON object instead of a table.
    pub json: bool,
}

/// What `eval --json` prints.
#[derive(Debug, Serialize)]
pub struct EvalReport {
    /// Scenario.
    pub scenario: String,
    /// The model folder.
    pub model: String,
    /// The model's algorithm.
    pub algorithm: String,
    /// `random` or `dataset`.
    pub init: &'static str,
    /// Episodes.
    pub episodes: usize,
    /// Seed.
    pub seed: u64,
    /// The model's returns (actions chosen as its card says).
    #[serde(flatten)]
    pub stats: ReturnStats,
    /// Every episode's return.
    pub returns: Vec<f64>,
    /// The random swarm's mean return on the same initial states.
    pub random_mean_return: f64,
    /// The expert's mean return on the same initial states.
    pub expert_mean_return: f64,
    /// Which expert.
    pub expert: String,
    /// `(model - random) / (expert - random)` of the means.
    pub normalized: Option<f64>,
    /// With `--bag`: each swarm's behaviour distance to the bag's demonstrations.
    pub feature_distance: Option<Distances>,
}

/// The demonstrations of `--bag`, if given.
fn bag_demos(args: &Settings, scenario: &Scenario) -> anyhow::Result<Option<Vec<Track>>> {
    let Some(bag) = &args.bag else {
        return Ok(None);
    };
    let source = PoseSource::PoseTopics(swarm_msgs::topics::POSE_PATTERN.into());
    Ok(Some(crate::bags_cmd::load_demonstrations(
        std::slice::from_ref(bag),
        scenario,
        &source,
    )?))
}

/// Where the episodes start: random cells, or the initial states of `demos`.
fn init_of(init: InitFrom, demos: Option<&Vec<Track>>) -> anyhow::Result<Init> {
    Ok(match (init, demos) {
        (InitFrom::Random, _) => Init::Random,
        (InitFrom::Dataset, None) => {
            anyhow::bail!("--init dataset takes its initial states from a bag: add --bag DIR")
        }
        (InitFrom::Dataset, Some(demos)) => {
            Init::Dataset(demos.iter().filter_map(|d| d.first().cloned()).collect())
        }
    })
}

/// The expert to normalise against and its name: `--expert` or the shipped one.
fn expert_of(args: &Settings, scenario: &Scenario) -> anyhow::Result<(PolicyModel, String)> {
    let (expert, expert_name) = match &args.expert {
        Some(dir) => (load_model(dir)?, dir.display().to_string()),
        None => shipped::expert(&scenario.name)?,
    };
    if let Err(e) = expert.check(scenario) {
        anyhow::bail!(
            "the expert to normalise against ({expert_name}) does not fit {}: {e}; pass one that does with --expert DIR",
            args.scenario
        );
    }
    Ok((expert, expert_name))
}

/// Evaluates as `args` says.
pub fn evaluate(args: &Settings) -> anyhow::Result<EvalReport> {
    let scenario = Scenario::resolve(&args.scenario)?;
    let model = load_model(&args.model)?;
    model.check(&scenario)?;
    let demos = bag_demos(args, &scenario)?;
    let init = init_of(args.init, demos.as_ref())?;
    let (expert, expert_name) = expert_of(args, &scenario)?;
    let episodes = args.episodes as usize;
    // Each swarm flies once; with a bag its cells are kept for the distance too.
    let record = demos.is_some();
    let fly = |policy: &mut dyn Policy| -> anyhow::Result<Vec<Episode>> {
        Ok(run_episodes(
            &scenario, policy, episodes, args.seed, &init, record,
        )?)
    };
    let fly_model = |m: &PolicyModel| -> anyhow::Result<Vec<Episode>> {
        m.check(&scenario)?;
        let mut policy = NeuralPolicy::as_carded(m);
        let out = fly(&mut policy)?;
        match policy.error {
            Some(e) => Err(e.into()),
            None => Ok(out),
        }
    };
    let (ours_eps, theirs_eps) = (fly_model(&model)?, fly_model(&expert)?);
    let random_eps = fly(&mut RandomPolicy)?;
    let (ours, theirs, random) = (
        returns(&ours_eps),
        returns(&theirs_eps),
        returns(&random_eps),
    );
    let distances = match &demos {
        Some(demos) => Some(distances(
            &scenario,
            demos,
            [&ours_eps, &theirs_eps, &random_eps],
        )?),
        None => None,
    };
    let stats = ReturnStats::of(&ours)?;
    let (random_mean, expert_mean) = (mean(&random), mean(&theirs));
    Ok(EvalReport {
        scenario: scenario.name.clone(),
        model: args.model.display().to_string(),
        algorithm: model.card.algorithm.clone(),
        init: args.init.name(),
        episodes,
        seed: args.seed,
        stats,
        returns: ours,
        random_mean_return: random_mean,
        expert_mean_return: expert_mean,
        expert: expert_name,
        normalized: normalized(stats.mean_return, random_mean, expert_mean),
        feature_distance: distances,
    })
}

/// Each swarm's behaviour distance to the bag's demonstrations, from the
/// episodes it flew (model, expert, random; cells recorded).
fn distances(
    scenario: &Scenario,
    demos: &[Track],
    flown: [&[Episode]; 3],
) -> anyhow::Result<Distances> {
    let rows = demonstration_rows(scenario, demos)?;
    let reference = FeatureReference::new(&rows, 2 * scenario.feature_dim(), 0)?;
    let of = |eps: &[Episode]| -> anyhow::Result<f64> {
        let tracks: Vec<Track> = eps.iter().filter_map(|e| e.cells.clone()).collect();
        Ok(reference.distance(&demonstration_rows(scenario, &tracks)?)?)
    };
    Ok(Distances {
        model: of(flown[0])?,
        expert: of(flown[1])?,
        random: of(flown[2])?,
    })
}

/// Sliced Wasserstein distances between each swarm's cohesion-feature pairs and
/// the demonstrations' (`swarm_learn::distance`): 0 is indistinguishable.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Distances {
    /// The model's swarm.
    pub model: f64,
    /// The expert's swarm.
    pub expert: f64,
    /// The random swarm.
    pub random: f64,
}

/// `swarmtwin eval`.
pub fn run(args: &Settings) -> anyhow::Result<()> {
    let r = evaluate(args)?;
    if args.json {
        println!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    println!(
        "{} ({}) in {}: {} episodes from {} starts, seed {}",
        r.model, r.algorithm, r.scenario, r.episodes, r.init, r.seed
    );
    println!("{}", r.stats.line());
    println!(
        "random swarm {:.3}, expert {:.3} ({}): normalised {}",
        r.random_mean_return,
        r.expert_mean_return,
        r.expert,
        r.normalized
            .map_or("undefined (expert = random)".into(), |n| format!("{n:.3}"))
    );
    if let Some(d) = r.feature_distance {
        println!(
            "behaviour distance to the bag's demonstrations: model {:.4}, expert {:.4}, random {:.4}",
            d.model, d.expert, d.random
        );
    }
    Ok(())
}
