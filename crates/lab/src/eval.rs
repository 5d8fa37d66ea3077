//! `swarmtwin eval`: a model's true episode return over many episodes, beside the
//! random swarm, the recorded (observed) swarm of `--bag` and an expert that fits
//! the scenario, all on the same initial states.
//!
//! Normalised returns put the random swarm at 0. The yardstick (the 1) is the
//! expert where one fits (`--expert`, or the shipped expert of the scenario's name
//! whose card fits it), else the observed swarm: a user's own scenario has no
//! expert, and the swarm it recorded is the reference it has. Both scales are
//! reported where both exist ([`yardstick`]).
//!
//! Beside the random swarm, two baselines that no one would call a twin fly
//! the same starts: a swarm that stands still and a random swarm that never
//! steps onto a fixed entity's cell. With `--bag`, every swarm also gets a
//! behaviour score ([`swarm_learn::behaviour`]): 0 for the random swarm, 1 for
//! one the features cannot tell from the recorded swarm.

use serde::Serialize;
use swarm_learn::behaviour::BehaviourReference;
use swarm_learn::distance::{FeatureReference, demonstration_rows};
use swarm_learn::eval::NeuralPolicy;
use swarm_learn::model::PolicyModel;
use swarm_sim::stats::mean;
use swarm_sim::{
    AvoidingRandomPolicy, Episode, Init, Policy, RandomPolicy, Scenario, StillPolicy, Track,
    run_episodes,
};

use std::path::PathBuf;

use swarm_ingest::PoseSource;

use swarm_models::model_io::load_model;
use swarm_models::{ReturnStats, episode_returns as returns};

pub use swarm_models::yardstick::{
    Normalized, Yardstick, demonstration_returns, fitting_expert, observed_on_starts,
    observed_over_all,
};

/// Where evaluation episodes start (with the `clap` feature, a command line's
/// `--init` value).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum InitFrom {
    /// Random distinct free cells from the seed (unforeseen states).
    Random,
    /// The initial states found in a bag's demonstrations (needs --bag).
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
    /// Demonstrations: their initial states for [`InitFrom::Dataset`], the
    /// observed swarm's return, and each swarm's behaviour distance to them.
    pub bag: Option<PathBuf>,
    /// Where the bag's robot poses come from.
    pub source: PoseSource,
    /// Seed of the initial states.
    pub seed: u64,
    /// The expert to normalise against (default: the shipped one, where it fits
    /// the scenario).
    pub expert: Option<PathBuf>,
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
    /// The random swarm's mean return on the same initial states (the 0).
    pub random_mean_return: f64,
    /// The expert's mean return on the same initial states (`null` where no
    /// expert fits the scenario).
    pub expert_mean_return: Option<f64>,
    /// Which expert (`null` where none fits).
    pub expert: Option<String>,
    /// With `--bag`: the observed swarm's mean true return, scored from the
    /// bag's cells. From dataset starts, episode `k`'s is the return of the
    /// demonstration it starts from; from random starts, the mean over the bag's
    /// demonstrations on their own starts (`observed_same_starts` says which).
    pub observed_mean_return: Option<f64>,
    /// Whether `observed_mean_return` is over the very starts the episodes flew
    /// from (`--init dataset`) rather than the bag's own (`--init random`).
    pub observed_same_starts: Option<bool>,
    /// What `normalized` is measured against: `expert` where one fits, else
    /// `observed`.
    pub yardstick: Yardstick,
    /// `(model - random) / (yardstick - random)` of the means: against the
    /// expert where one fits, else against the observed swarm.
    pub normalized: Option<f64>,
    /// `(model - random) / (expert - random)`; `null` where no expert fits.
    pub normalized_expert: Option<f64>,
    /// `(model - random) / (observed - random)`; `null` without `--bag`.
    pub normalized_observed: Option<f64>,
    /// With `--bag`: each swarm's behaviour distance to the bag's demonstrations.
    pub feature_distance: Option<Distances>,
    /// A swarm that stands still: its mean return on the same starts.
    pub still_mean_return: f64,
    /// A random swarm that never steps onto a fixed entity's cell: its mean
    /// return on the same starts.
    pub avoiding_mean_return: f64,
    /// With `--bag` (two demonstrations or more): every swarm's behaviour
    /// score against the bag's demonstrations.
    pub behaviour: Option<BehaviourScores>,
}

/// Every swarm's behaviour score: 0 for the random swarm, 1 for a swarm no
/// farther from the recorded one than the recording is from itself.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct BehaviourScores {
    /// The recording's own spread: half its demonstrations' distance to the
    /// other half (where the score is 1).
    pub own_spread: f64,
    /// The model's swarm.
    pub model: Scored,
    /// The expert's (`null` where none fits).
    pub expert: Option<Scored>,
    /// The random swarm (score 0).
    pub random: Scored,
    /// The swarm that stands still.
    pub still: Scored,
    /// The random swarm that avoids the fixed entities.
    pub avoiding: Scored,
}

/// A swarm's behaviour distance to the reference half of the demonstrations,
/// and its score (`null` where the random swarm is no farther than the
/// recording's own spread).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Scored {
    /// Distance.
    pub distance: f64,
    /// Score.
    pub score: Option<f64>,
}

/// The demonstrations of `--bag`, if given.
fn bag_demos(args: &Settings, scenario: &Scenario) -> anyhow::Result<Option<Vec<Track>>> {
    let Some(bag) = &args.bag else {
        return Ok(None);
    };
    Ok(Some(swarm_ingest::load_demonstrations(
        std::slice::from_ref(bag),
        scenario,
        &args.source,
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

/// The expert to normalise against and its name: `--expert` (which must fit),
/// else the shipped one where it fits; none without one when there is a bag to
/// normalise against instead.
fn expert_of(
    args: &Settings,
    scenario: &Scenario,
    has_bag: bool,
) -> anyhow::Result<Option<(PolicyModel, String)>> {
    let Some(dir) = &args.expert else {
        return match fitting_expert(scenario) {
            Ok(found) => Ok(Some(found)),
            Err(_) if has_bag => Ok(None),
            Err(why) => anyhow::bail!(
                "no shipped expert fits scenario {} ({why}); pass --bag BAG to normalise against the recorded swarm, or --expert DIR",
                args.scenario
            ),
        };
    };
    let (expert, expert_name) = (load_model(dir)?, dir.display().to_string());
    if let Err(e) = expert.check(scenario) {
        anyhow::bail!(
            "the expert to normalise against ({expert_name}) does not fit {}: {e}; pass one that does with --expert DIR",
            args.scenario
        );
    }
    Ok(Some((expert, expert_name)))
}

/// The observed swarm's mean return on the starts `episodes` episodes fly from
/// (`init`), from the demonstrations' true returns.
fn observed_mean(
    scenario: &Scenario,
    demos: &[Track],
    init: InitFrom,
    episodes: usize,
) -> anyhow::Result<Option<f64>> {
    let returns = demonstration_returns(scenario, demos)?;
    Ok(match init {
        InitFrom::Dataset => observed_on_starts(&returns, episodes),
        InitFrom::Random => observed_over_all(&returns),
    })
}

/// Evaluates as `args` says.
pub fn evaluate(args: &Settings) -> anyhow::Result<EvalReport> {
    let scenario = Scenario::resolve(&args.scenario)?;
    let model = load_model(&args.model)?;
    model.check(&scenario)?;
    let demos = bag_demos(args, &scenario)?;
    let init = init_of(args.init, demos.as_ref())?;
    let expert = expert_of(args, &scenario, demos.is_some())?;
    let episodes = args.episodes as usize;
    let observed = match &demos {
        Some(d) => observed_mean(&scenario, d, args.init, episodes)?,
        None => None,
    };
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
    let ours_eps = fly_model(&model)?;
    let theirs_eps = expert.as_ref().map(|(m, _)| fly_model(m)).transpose()?;
    let random_eps = fly(&mut RandomPolicy)?;
    let still_eps = fly(&mut StillPolicy)?;
    let avoiding_eps = fly(&mut AvoidingRandomPolicy)?;
    let (ours, random) = (returns(&ours_eps), returns(&random_eps));
    let behaviour = match demos.as_ref().filter(|d| d.len() >= 2) {
        Some(demos) => Some(behaviour_scores(
            &scenario,
            demos,
            [&ours_eps, &random_eps, &still_eps, &avoiding_eps],
            theirs_eps.as_deref(),
        )?),
        None => None,
    };
    let distances = match &demos {
        Some(demos) => Some(distances(
            &scenario,
            demos,
            &ours_eps,
            theirs_eps.as_deref(),
            &random_eps,
        )?),
        None => None,
    };
    let stats = ReturnStats::of(&ours)?;
    let random_mean = mean(&random);
    let expert_mean = theirs_eps.as_deref().map(|e| mean(&returns(e)));
    let scaled = Normalized::of(stats.mean_return, random_mean, expert_mean, observed);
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
        expert: expert.map(|(_, name)| name),
        observed_mean_return: observed,
        observed_same_starts: observed.map(|_| args.init == InitFrom::Dataset),
        yardstick: scaled.yardstick,
        normalized: scaled.chosen(),
        normalized_expert: scaled.expert,
        normalized_observed: scaled.observed,
        feature_distance: distances,
        still_mean_return: mean(&returns(&still_eps)),
        avoiding_mean_return: mean(&returns(&avoiding_eps)),
        behaviour,
    })
}

/// Every swarm's behaviour score against `demos`, from the episodes each flew
/// (cells recorded): `[model, random, still, avoiding]`, and the expert's.
fn behaviour_scores(
    scenario: &Scenario,
    demos: &[Track],
    [model, random, still, avoiding]: [&[Episode]; 4],
    expert: Option<&[Episode]>,
) -> anyhow::Result<BehaviourScores> {
    let yard = BehaviourReference::new(scenario, demos)?;
    let distance = |eps: &[Episode]| -> anyhow::Result<f64> {
        let tracks: Vec<Track> = eps.iter().filter_map(|e| e.cells.clone()).collect();
        Ok(yard.distance(scenario, &tracks)?)
    };
    let random_d = distance(random)?;
    let scored = |eps: &[Episode]| -> anyhow::Result<Scored> {
        let d = distance(eps)?;
        Ok(Scored {
            distance: d,
            score: yard.score(d, random_d),
        })
    };
    Ok(BehaviourScores {
        own_spread: yard.own_spread(),
        model: scored(model)?,
        expert: expert.map(scored).transpose()?,
        random: scored(random)?,
        still: scored(still)?,
        avoiding: scored(avoiding)?,
    })
}

/// Each swarm's behaviour distance to the bag's demonstrations, from the
/// episodes it flew (cells recorded).
fn distances(
    scenario: &Scenario,
    demos: &[Track],
    model: &[Episode],
    expert: Option<&[Episode]>,
    random: &[Episode],
) -> anyhow::Result<Distances> {
    let rows = demonstration_rows(scenario, demos)?;
    let reference = FeatureReference::new(&rows, 2 * scenario.feature_dim(), 0)?;
    let of = |eps: &[Episode]| -> anyhow::Result<f64> {
        let tracks: Vec<Track> = eps.iter().filter_map(|e| e.cells.clone()).collect();
        Ok(reference.distance(&demonstration_rows(scenario, &tracks)?)?)
    };
    Ok(Distances {
        model: of(model)?,
        expert: expert.map(of).transpose()?,
        random: of(random)?,
    })
}

/// Sliced Wasserstein distances between each swarm's cohesion-feature pairs and
/// the demonstrations' (`swarm_learn::distance`): 0 is indistinguishable.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Distances {
    /// The model's swarm.
    pub model: f64,
    /// The expert's swarm (`null` where no expert fits).
    pub expert: Option<f64>,
    /// The random swarm.
    pub random: f64,
}

/// The table `eval` prints: each swarm's mean return, normalised against the
/// expert and against the observed swarm, and which yardstick leads.
pub fn text(r: &EvalReport) -> String {
    use std::fmt::Write as _;
    // `+ 0.0` prints the random swarm's -0 against a yardstick below it as 0.
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{:.3}", v + 0.0));
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} ({}) in {}: {} episodes from {} starts, seed {}",
        r.model, r.algorithm, r.scenario, r.episodes, r.init, r.seed
    );
    let _ = writeln!(out, "{}", r.stats.line());
    let _ = writeln!(
        out,
        "  {:<10} {:>12} {:>10} {:>12} {:>10}",
        "swarm", "mean return", "vs expert", "vs observed", "behaviour"
    );
    let (random, expert, observed) = (
        r.random_mean_return,
        r.expert_mean_return,
        r.observed_mean_return,
    );
    let b = r.behaviour.as_ref();
    let rows = [
        ("model", Some(r.stats.mean_return), b.map(|b| b.model)),
        ("random", Some(random), b.map(|b| b.random)),
        ("still", Some(r.still_mean_return), b.map(|b| b.still)),
        (
            "avoiding",
            Some(r.avoiding_mean_return),
            b.map(|b| b.avoiding),
        ),
        ("observed", observed, None),
        ("expert", expert, b.and_then(|b| b.expert)),
    ];
    for (name, value, scored) in rows {
        let scaled = value.map(|v| Normalized::of(v, random, expert, observed));
        let _ = writeln!(
            out,
            "  {name:<10} {:>12} {:>10} {:>12} {:>10}",
            f(value),
            f(scaled.and_then(|s| s.expert)),
            f(scaled.and_then(|s| s.observed)),
            f(scored.and_then(|s| s.score))
        );
    }
    let _ = writeln!(
        out,
        "  still: a swarm that stands still; avoiding: a random swarm that never steps onto a fixed entity's cell"
    );
    if let Some(b) = b {
        let _ = writeln!(
            out,
            "  behaviour: random swarm 0, 1 at the recording's own spread; its distance, over the worst fifth of the episode, to half the demonstrations: model {:.4}, random {:.4}, the other half {:.4}",
            b.model.distance, b.random.distance, b.own_spread
        );
    }
    if let Some(w) =
        still_warning(Normalized::of(r.still_mean_return, random, expert, observed).chosen())
    {
        let _ = writeln!(out, "  {w}");
    }
    let _ = writeln!(out, "  {}", yardstick_note(r));
    if let Some(d) = r.feature_distance {
        let _ = writeln!(
            out,
            "cohesion-feature distance to the bag's demonstrations (all of them, whole episodes; not the behaviour score's): model {:.4}, expert {}, random {:.4}",
            d.model,
            d.expert.map_or("n/a".to_string(), |v| format!("{v:.4}")),
            d.random
        );
    }
    out
}

/// A warning where a swarm that stands still earns most of the yardstick's
/// return: the reward then does not tell the swarm's behaviour (a
/// placeholder reward, or a scenario whose return flatters), and the
/// behaviour score is the judge.
pub fn still_warning(still_normalized: Option<f64>) -> Option<String> {
    still_normalized.filter(|&v| v >= 0.8).map(|v| {
        format!(
            "warning: a swarm that stands still scores {v:.3} of the yardstick's return: this reward does not tell the swarm's behaviour; judge by the behaviour score, or choose the reward in [reward]"
        )
    })
}

/// What `normalized` is measured against, and over which starts the observed
/// swarm was scored: two lines.
fn yardstick_note(r: &EvalReport) -> String {
    let lead = match (&r.expert, r.yardstick) {
        (Some(e), Yardstick::Expert) => format!("yardstick: the expert {e} (random 0, expert 1)"),
        _ => format!(
            "yardstick: the recorded swarm (random 0, observed 1): no expert fits {}",
            r.scenario
        ),
    };
    let observed = match r.observed_same_starts {
        Some(true) => "observed: the bag's demonstrations the episodes start from",
        Some(false) => {
            "observed: the bag's demonstrations on their own starts (the episodes start from random cells)"
        }
        None => "observed: n/a without --bag",
    };
    format!("{lead}\n  {observed}")
}

#[cfg(test)]
mod tests;
