//! What a replay reports: [`ReplayReport`] (what `replay --json` prints and
//! `report.json` holds, serde both ways), its [`EpisodeReport`]s, the summary
//! text, and [`summarise`]: the flown tracks against a random swarm, the
//! observed swarm and the shipped expert (where it fits the scenario) from the
//! same starts. Normalised returns put the random swarm at 0 and the yardstick
//! at 1: the shipped expert where it fits, else the observed swarm itself.
//! Pure: no DDS here.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use swarm_learn::behaviour::BehaviourReference;
use swarm_learn::eval::evaluate_model;
use swarm_models::yardstick::{Normalized, Yardstick, fitting_expert};
use swarm_sim::stats::{mean, percentile};
use swarm_sim::tracks::{Track, coverage, overlap};
use swarm_sim::{
    AvoidingRandomPolicy, Cell, Init, RandomPolicy, Scenario, StillPolicy, run_episodes,
};

use crate::metrics::{StepMetrics, feature_distance, feature_distance_m};
use crate::{GoalMode, Settings};
use swarm_sim::metric::{Point, centres};

/// What the twin is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Against {
    /// The episodes of a bag (`--bag`).
    Bag,
    /// The live swarm (`--live`).
    Live,
}

impl Against {
    /// The name in reports: `bag` or `live`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Bag => "bag",
            Self::Live => "live",
        }
    }
}

impl std::fmt::Display for Against {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One replayed episode.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EpisodeReport {
    /// The bag's episode number (`--bag`).
    pub bag_episode: Option<u32>,
    /// The cells the episode starts from.
    pub start: Vec<[i16; 2]>,
    /// Whether the twin stood in exactly those cells when the episode began.
    pub start_matched: bool,
    /// The twin's true return.
    pub twin_return: f64,
    /// The observed swarm's true return over the same steps.
    pub observed_return: f64,
    /// Steps where some twin drone was not in the cell it was sent to.
    pub off_plan_steps: usize,
}

/// What `replay --json` prints (and `report.json` holds).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ReplayReport {
    /// Scenario.
    pub scenario: String,
    /// The model folder.
    pub model: String,
    /// `bag` or `live`.
    pub against: Against,
    /// Episodes replayed.
    pub episodes: usize,
    /// The twin's mean true return.
    pub twin_mean_return: f64,
    /// The observed swarm's mean true return over the same episodes.
    pub observed_mean_return: f64,
    /// The random swarm's mean return from the same starts (the 0 of the scale).
    pub random_mean_return: f64,
    /// The shipped expert's mean return from the same starts (none where no
    /// shipped expert fits the scenario).
    pub expert_mean_return: Option<f64>,
    /// The 1 of the scale of `twin_normalized` and `observed_normalized`:
    /// `expert` where the shipped expert fits the scenario, else `observed`.
    #[serde(default)]
    pub normalization: Yardstick,
    /// The twin's normalised return, against `normalization`.
    pub twin_normalized: Option<f64>,
    /// The observed swarm's normalised return, against `normalization` (1 when
    /// that is the observed swarm itself).
    pub observed_normalized: Option<f64>,
    /// `twin_normalized / observed_normalized`: the twin's return as a fraction
    /// of the observed swarm's, both measured from the random swarm's.
    pub return_ratio: Option<f64>,
    /// The twin's return against the expert: `(twin - random) / (expert -
    /// random)`; none where no shipped expert fits.
    #[serde(default)]
    pub twin_normalized_expert: Option<f64>,
    /// The twin's return against the observed swarm: `(twin - random) /
    /// (observed - random)`; none where observed and random score the same.
    #[serde(default)]
    pub twin_normalized_observed: Option<f64>,
    /// Feature distance, twin to observed swarm.
    pub feature_distance_twin: Option<f64>,
    /// Feature distance, a random swarm from the same starts to the observed swarm.
    pub feature_distance_random: Option<f64>,
    /// Coverage overlap, twin and observed swarm.
    pub coverage_overlap_twin: f64,
    /// Coverage overlap, random swarm and observed swarm.
    pub coverage_overlap_random: f64,
    /// How the goals went out (`--goals`): `per-drone` or `swarm`.
    pub goals: GoalMode,
    /// Goals published (one per drone and tick, heartbeats included; with
    /// `--goals swarm` an array carries one per drone).
    pub goals_published: u64,
    /// `/compare/metrics` and `/viz/markers` messages that could not be sent
    /// (the report and its figures hold every step either way).
    #[serde(default)]
    pub unsent_messages: u64,
    /// Control ticks timed (the twin's cells in, every drone's goal published):
    /// every step but each episode's first, whose goals go out before the twin
    /// has flown any step.
    pub ticks: usize,
    /// Median milliseconds of a control tick (`null` in JSON, NaN here, for no
    /// ticks).
    #[serde(deserialize_with = "number_or_nan")]
    pub tick_p50_ms: f64,
    /// 99th percentile milliseconds of a control tick (as `tick_p50_ms`).
    #[serde(deserialize_with = "number_or_nan")]
    pub tick_p99_ms: f64,
    /// Whether SIGINT/SIGTERM cut the replay short.
    pub interrupted: bool,
    /// The report folder.
    pub report_dir: String,
    /// Per episode.
    pub per_episode: Vec<EpisodeReport>,
    /// Per control step.
    pub metrics: Vec<StepMetrics>,
    /// A baseline that no one would call a twin, from the same starts: a
    /// swarm that stands still; its normalised return.
    #[serde(default)]
    pub still_normalized: Option<f64>,
    /// The other: a random swarm that never steps onto a fixed entity's cell.
    #[serde(default)]
    pub avoiding_normalized: Option<f64>,
    /// Behaviour scores against the observed episodes (random swarm 0, 1 at
    /// the observed swarm's own spread); none for fewer than two episodes.
    #[serde(default)]
    pub behaviour: Option<Behaviour>,
    /// For a swarm that does not hover (`timing = "sampled"`): the feature
    /// distances to its recorded poses, in metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metres: Option<InMetres>,
}

/// Behaviour scores against the observed episodes
/// ([`swarm_learn::behaviour`]): the random swarm 0, 1 at the observed
/// swarm's own spread (half its episodes against the other half).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Behaviour {
    /// The observed episodes' own spread.
    pub own_spread: f64,
    /// The twin.
    pub twin: Option<f64>,
    /// The swarm that stands still.
    pub still: Option<f64>,
    /// The random swarm that avoids the fixed entities.
    pub avoiding: Option<f64>,
}

/// The comparison in metres with a swarm that does not hover: the cohesion
/// features of positions, not of cells ([`crate::metrics::feature_distance_m`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InMetres {
    /// The twin's positions at each control step, to the recorded poses.
    pub twin: Option<f64>,
    /// A random swarm from the same starts (its cells' centres), to the
    /// recorded poses.
    pub random: Option<f64>,
    /// The recorded swarm's own walk on cells (their centres), to its poses:
    /// how near a twin that walked the cells exactly would come.
    pub cells: Option<f64>,
}

/// A number JSON holds as `null` where it was not finite (serde_json writes
/// NaN so): NaN again.
fn number_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// What flying produced.
#[derive(Debug, Default)]
pub(crate) struct Flown {
    /// The observed swarm's cells, per episode.
    pub observed: Vec<Track>,
    /// The twin's cells, per episode.
    pub twin: Vec<Track>,
    /// The twin's positions, `[episode][drone][pose]`.
    pub twin_positions: Vec<Vec<Vec<Vector3<f64>>>>,
    /// For a swarm that does not hover: the recorded poses at each step,
    /// `[episode][step][agent]`.
    pub observed_m: Vec<Vec<Vec<Point>>>,
    /// The twin's positions at each control step, likewise.
    pub twin_m: Vec<Vec<Vec<Point>>>,
    /// Per episode.
    pub per_episode: Vec<EpisodeReport>,
    /// Per control step.
    pub metrics: Vec<StepMetrics>,
    /// Goals published.
    pub published: u64,
    /// `/compare/metrics` and `/viz/markers` messages that could not be sent.
    pub unsent: u64,
    /// Milliseconds of each control tick, the twin's cells in to the goals out.
    pub ticks_ms: Vec<f64>,
}

/// The summary `replay` prints and writes to `summary.md`.
pub fn summary_text(r: &ReplayReport) -> String {
    use std::fmt::Write as _;
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.3}"));
    let mut out = String::new();
    let mut println = |line: String| {
        let _ = writeln!(out, "{line}");
    };
    println(format!(
        "replayed {} episode(s) of {} on the twin against the {}{}",
        r.episodes,
        r.scenario,
        r.against,
        if r.interrupted { " (interrupted)" } else { "" }
    ));
    println(format!("  {}", yardstick_line(r)));
    println(format!("  {:<28} {:>10} {:>10}", "", "twin", "random"));
    println(format!(
        "  {:<28} {:>10} {:>10}",
        "normalised return",
        f(r.twin_normalized),
        "0.000"
    ));
    let other = match r.normalization {
        Yardstick::Expert => ("  against the observed swarm", r.twin_normalized_observed),
        Yardstick::Observed => ("  against the expert", r.twin_normalized_expert),
    };
    println(format!(
        "  {:<28} {:>10} {:>10}",
        other.0,
        f(other.1),
        if other.1.is_some() { "0.000" } else { "n/a" }
    ));
    println(format!(
        "  {:<28} {:>10} {:>10}",
        "feature distance to observed",
        f(r.feature_distance_twin),
        f(r.feature_distance_random)
    ));
    if let Some(m) = &r.metres {
        println(format!(
            "  {:<28} {:>10} {:>10}",
            "  to the recorded poses, m",
            f(m.twin),
            f(m.random)
        ));
    }
    println(format!(
        "  {:<28} {:>10.3} {:>10.3}",
        "coverage overlap", r.coverage_overlap_twin, r.coverage_overlap_random
    ));
    if let Some(m) = &r.metres {
        println(format!(
            "  the swarm does not hover: its walk on cells lies {} m from its poses (as above), the least a twin on cells can reach",
            f(m.cells)
        ));
    }
    if let Some(b) = &r.behaviour {
        println(format!(
            "  {:<28} {:>10} {:>10}",
            "behaviour score",
            f(b.twin),
            "0.000"
        ));
    }
    println(format!(
        "  observed swarm: normalised return {}; twin / observed {}",
        f(r.observed_normalized),
        f(r.return_ratio)
    ));
    println(format!(
        "  baselines no one would call a twin: standing still {} (behaviour {}), random avoiding the fixed entities {} (behaviour {})",
        f(r.still_normalized),
        f(r.behaviour.as_ref().and_then(|b| b.still)),
        f(r.avoiding_normalized),
        f(r.behaviour.as_ref().and_then(|b| b.avoiding))
    ));
    if r.still_normalized.is_some_and(|v| v >= 0.8) {
        println(format!(
            "  warning: a swarm that stands still scores {} of the yardstick's return: this reward does not tell the swarm's behaviour; judge the twin by its behaviour score, or choose the reward in [reward]",
            f(r.still_normalized)
        ));
    }
    println(format!(
        "  control tick (twin's cells in, goals out, {}): p50 {:.3} ms, p99 {:.3} ms over {} ticks",
        r.goals, r.tick_p50_ms, r.tick_p99_ms, r.ticks
    ));
    if r.unsent_messages > 0 {
        println(format!(
            "  {} /compare/metrics or /viz/markers messages could not be sent (the report holds every step)",
            r.unsent_messages
        ));
    }
    println(format!("  report: {}", r.report_dir));
    out
}

/// Which yardstick the normalised returns are measured against.
fn yardstick_line(r: &ReplayReport) -> String {
    match r.normalization {
        Yardstick::Expert => {
            "normalised return: random swarm 0, shipped expert 1 (on the same starts)".into()
        }
        Yardstick::Observed => format!(
            "normalised return: random swarm 0, observed swarm 1 (no shipped expert fits {})",
            r.scenario
        ),
    }
}

/// The scale's ends from the observed episodes' starts: a random swarm (the 0)
/// and the shipped expert where it fits the scenario (a 1).
struct Baselines {
    random_tracks: Vec<Track>,
    random_mean: f64,
    expert_mean: Option<f64>,
    /// The swarm that stands still and the one that avoids the fixed
    /// entities: their tracks and mean returns.
    still: (Vec<Track>, f64),
    avoiding: (Vec<Track>, f64),
}

/// A random swarm, then the shipped expert where it fits `scenario` (a file
/// may carry a shipped scenario's name and describe another world), flown
/// `episodes` times from `init`.
fn baselines(
    scenario: &Scenario,
    episodes: usize,
    seed: u64,
    init: &Init,
) -> anyhow::Result<Baselines> {
    let fly = |policy: &mut dyn swarm_sim::Policy| -> anyhow::Result<(Vec<Track>, f64)> {
        let eps = run_episodes(scenario, policy, episodes, seed, init, true)?;
        let returns: Vec<f64> = eps.iter().map(|e| f64::from(e.episode_return)).collect();
        Ok((
            eps.into_iter().filter_map(|e| e.cells).collect(),
            mean(&returns),
        ))
    };
    let (random_tracks, random_mean) = fly(&mut RandomPolicy)?;
    let still = fly(&mut StillPolicy)?;
    let avoiding = fly(&mut AvoidingRandomPolicy)?;
    // Without a fitting expert the observed swarm is the 1 on the scale.
    let expert_mean = match fitting_expert(scenario) {
        Ok((expert, _)) => Some(mean(
            &evaluate_model(&expert, scenario, episodes, seed, init)?
                .iter()
                .map(|e| f64::from(e.episode_return))
                .collect::<Vec<_>>(),
        )),
        Err(_) => None,
    };
    Ok(Baselines {
        random_tracks,
        random_mean,
        expert_mean,
        still,
        avoiding,
    })
}

/// The mean of one return of every episode.
fn mean_of(per_episode: &[EpisodeReport], f: impl Fn(&EpisodeReport) -> f64) -> f64 {
    mean(&per_episode.iter().map(f).collect::<Vec<_>>())
}

/// `twin / observed`, both normalised (none where observed is about 0).
fn return_ratio(twin: Option<f64>, observed: Option<f64>) -> Option<f64> {
    match (twin, observed) {
        (Some(t), Some(o)) if o.abs() > 1e-9 => Some(t / o),
        _ => None,
    }
}

/// The report on what was flown: returns, normalised against the baselines
/// from the same starts, feature distances, coverage overlaps, tick times.
pub(crate) fn summarise(
    args: &Settings,
    scenario: &Scenario,
    flown: &Flown,
    interrupted: bool,
) -> anyhow::Result<ReplayReport> {
    if flown.per_episode.is_empty() {
        anyhow::bail!("no episode was replayed (interrupted before the first one ended)");
    }
    let starts: Vec<Vec<Cell>> = flown
        .observed
        .iter()
        .filter_map(|t| t.first().cloned())
        .collect();
    let init = Init::Dataset(starts);
    let episodes = flown.per_episode.len();
    let base = baselines(scenario, episodes, args.seed, &init)?;
    let mut ticks = flown.ticks_ms.clone();
    ticks.sort_by(f64::total_cmp);
    let twin_mean = mean_of(&flown.per_episode, |e| e.twin_return);
    let observed_mean = mean_of(&flown.per_episode, |e| e.observed_return);
    let scaled =
        |v: f64| Normalized::of(v, base.random_mean, base.expert_mean, Some(observed_mean));
    let (twin, observed) = (scaled(twin_mean), scaled(observed_mean));
    let (twin_normalized, observed_normalized) = (twin.chosen(), observed.chosen());
    let observed_cov = coverage(scenario, &flown.observed);
    let metres = if flown.observed_m.is_empty() {
        None
    } else {
        let map = swarm_sim::GridMap::of(scenario);
        let at_centres = |tracks: &[Track]| -> Vec<Vec<Vec<Point>>> {
            tracks.iter().map(|t| centres(&map, t)).collect()
        };
        let recorded = &flown.observed_m;
        Some(InMetres {
            twin: feature_distance_m(scenario, recorded, &flown.twin_m)?,
            random: feature_distance_m(scenario, recorded, &at_centres(&base.random_tracks))?,
            cells: feature_distance_m(scenario, recorded, &at_centres(&flown.observed))?,
        })
    };
    let behaviour = if flown.observed.len() >= 2 {
        let yard = BehaviourReference::new(scenario, &flown.observed)?;
        let random = yard.distance(scenario, &base.random_tracks)?;
        let score = |tracks: &[Track]| -> anyhow::Result<Option<f64>> {
            Ok(yard.score(yard.distance(scenario, tracks)?, random))
        };
        Some(Behaviour {
            own_spread: yard.own_spread(),
            twin: score(&flown.twin)?,
            still: score(&base.still.0)?,
            avoiding: score(&base.avoiding.0)?,
        })
    } else {
        None
    };
    Ok(ReplayReport {
        scenario: scenario.name.clone(),
        model: args.model.display().to_string(),
        against: if args.live {
            Against::Live
        } else {
            Against::Bag
        },
        episodes,
        twin_mean_return: twin_mean,
        observed_mean_return: observed_mean,
        random_mean_return: base.random_mean,
        expert_mean_return: base.expert_mean,
        normalization: twin.yardstick,
        twin_normalized,
        observed_normalized,
        return_ratio: return_ratio(twin_normalized, observed_normalized),
        twin_normalized_expert: twin.expert,
        twin_normalized_observed: twin.observed,
        feature_distance_twin: feature_distance(scenario, &flown.observed, &flown.twin)?,
        feature_distance_random: feature_distance(scenario, &flown.observed, &base.random_tracks)?,
        coverage_overlap_twin: overlap(&observed_cov, &coverage(scenario, &flown.twin)),
        coverage_overlap_random: overlap(&observed_cov, &coverage(scenario, &base.random_tracks)),
        goals: args.goals,
        goals_published: flown.published,
        unsent_messages: flown.unsent,
        ticks: flown.ticks_ms.len(),
        tick_p50_ms: percentile(&ticks, 0.5),
        tick_p99_ms: percentile(&ticks, 0.99),
        interrupted,
        report_dir: args.out.display().to_string(),
        per_episode: flown.per_episode.clone(),
        metrics: flown.metrics.clone(),
        still_normalized: scaled(base.still.1).chosen(),
        avoiding_normalized: scaled(base.avoiding.1).chosen(),
        behaviour,
        metres,
    })
}

#[cfg(test)]
mod tests;
