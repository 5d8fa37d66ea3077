//! The behaviour score: how near a swarm flies to a recorded one, normalised
//! as the return is. 0 is the random swarm; 1 is a swarm that the features
//! cannot tell from the recorded one, no farther from it than the recording
//! is from itself (one half of its demonstrations against the other).
//!
//! The features are the behaviour distance's cohesion-feature pairs
//! ([`crate::distance`]) and, beside them, what tells a swarm that lingers,
//! sweeps or waits from one that does not: each agent's relation to the fixed
//! entities (whether it stands on one, how near the nearest is) and its own
//! track over the episode (how far into the episode, whether it moved,
//! whether onto a cell it had stood on, how many cells it has covered, how far
//! it is from its start), compared a fifth of the episode at a time. A
//! learner that gathers at once where the recorded swarm scouts first scores
//! low: its cohesion comes at the wrong times.

use swarm_sim::tracks::walk_track;
use swarm_sim::{Cell, Scenario, Track, VecEnv};

use crate::LearnError;
use crate::distance::FeatureReference;

/// Values each row adds to the cohesion-feature pair.
pub const TRACK_DIM: usize = 7;

/// The length of a behaviour row in `scenario`.
pub fn behaviour_dim(scenario: &Scenario) -> usize {
    2 * scenario.feature_dim() + TRACK_DIM
}

/// One agent's track so far.
#[derive(Debug, Clone)]
struct Walked {
    start: Cell,
    last: Cell,
    visited: Vec<bool>,
    distinct: u32,
}

/// Every agent's behaviour rows over every step of `tracks` (`[row][dim]`,
/// flat, rows per step in agent order): the cohesion features before and
/// after the step, then [on a fixed entity, Chebyshev distance to the nearest
/// one over the grid's side (0 without any), the step over the episode's
/// steps, moved, moved onto a cell stood on before, cells covered over steps
/// taken, Chebyshev distance from the start over the grid's side].
pub fn behaviour_rows(scenario: &Scenario, tracks: &[Track]) -> Result<Vec<f32>, LearnError> {
    let n = scenario.n_agents();
    let fd = scenario.feature_dim();
    let (w, h) = (
        i16::try_from(scenario.grid.width).unwrap_or(i16::MAX),
        i16::try_from(scenario.grid.height).unwrap_or(i16::MAX),
    );
    let side = f32::from((w.max(h) - 1).max(1));
    let fixed: Vec<Cell> = scenario.entity_cells().collect();
    let index = |c: Cell| {
        usize::try_from(c.y).unwrap_or(0) * usize::from(scenario.grid.width)
            + usize::try_from(c.x).unwrap_or(0)
    };
    let chebyshev = |a: Cell, b: Cell| f32::from(a.x.abs_diff(b.x).max(a.y.abs_diff(b.y)));
    let mut env = VecEnv::new(scenario, 1);
    let mut out = Vec::new();
    for (d, track) in tracks.iter().enumerate() {
        let steps = track.len().saturating_sub(1).max(1) as f32;
        let mut before: Vec<f32> = Vec::new();
        let mut agents: Vec<Walked> = Vec::new();
        walk_track(&mut env, track, |step, env| {
            let now = env.features();
            if step == 0 {
                agents = (0..n)
                    .map(|k| {
                        let c = env.cell(0, k);
                        let mut visited = vec![
                            false;
                            usize::from(scenario.grid.width)
                                * usize::from(scenario.grid.height)
                        ];
                        if let Some(v) = visited.get_mut(index(c)) {
                            *v = true;
                        }
                        Walked {
                            start: c,
                            last: c,
                            visited,
                            distinct: 1,
                        }
                    })
                    .collect();
            } else {
                for (k, a) in agents.iter_mut().enumerate() {
                    let c = env.cell(0, k);
                    let moved = c != a.last;
                    let seen = a.visited.get(index(c)).copied().unwrap_or(false);
                    if !seen {
                        if let Some(v) = a.visited.get_mut(index(c)) {
                            *v = true;
                        }
                        a.distinct += 1;
                    }
                    a.last = c;
                    out.extend_from_slice(&before[k * fd..(k + 1) * fd]);
                    out.extend_from_slice(&now[k * fd..(k + 1) * fd]);
                    let nearest = fixed
                        .iter()
                        .map(|&f| chebyshev(c, f))
                        .fold(f32::INFINITY, f32::min);
                    out.extend_from_slice(&[
                        f32::from(u8::from(fixed.contains(&c))),
                        if nearest.is_finite() {
                            nearest / side
                        } else {
                            0.0
                        },
                        step as f32 / steps,
                        f32::from(u8::from(moved)),
                        f32::from(u8::from(moved && seen)),
                        a.distinct as f32 / (step + 1) as f32,
                        chebyshev(c, a.start) / side,
                    ]);
                }
            }
            before.clear();
            before.extend_from_slice(now);
        })
        .map_err(|(step, e)| LearnError::Shape(format!("track {d}, step {step}: {e}")))?;
    }
    Ok(out)
}

/// Episodes are compared a fifth at a time, and the distance is the largest
/// of the five: a swarm that gathers at once and one that scouts first and
/// gathers later hold much the same rows over a whole episode, but not in
/// its first fifth, and a twin must behave like the swarm throughout.
pub const PHASES: usize = 5;

/// `rows` split by the fifth of the episode each lies in (its step over the
/// episode's steps, the third of the track values).
fn by_phase(scenario: &Scenario, rows: &[f32]) -> Vec<Vec<f32>> {
    let dim = behaviour_dim(scenario);
    let at = 2 * scenario.feature_dim() + 2;
    let mut out = vec![Vec::new(); PHASES];
    for row in rows.chunks_exact(dim) {
        let phase = ((row[at] * PHASES as f32).ceil() as usize).clamp(1, PHASES) - 1;
        out[phase].extend_from_slice(row);
    }
    out
}

/// The recorded swarm as the behaviour score's yardstick: half its
/// demonstrations (every other one, the first among them) as the reference,
/// each fifth of the episode apart, and the other half's distance to it, the
/// recording's own spread (the distance at which a swarm scores 1).
#[derive(Debug, Clone)]
pub struct BehaviourReference {
    phases: Vec<Option<FeatureReference>>,
    own_spread: f64,
}

impl BehaviourReference {
    /// The yardstick of `demos` (at least two).
    pub fn new(scenario: &Scenario, demos: &[Track]) -> Result<Self, LearnError> {
        if demos.len() < 2 {
            return Err(LearnError::Shape(format!(
                "a behaviour score needs at least two demonstrations (one half against the other); got {}",
                demos.len()
            )));
        }
        let kept: Vec<Track> = demos.iter().step_by(2).cloned().collect();
        let held: Vec<Track> = demos.iter().skip(1).step_by(2).cloned().collect();
        let dim = behaviour_dim(scenario);
        let phases = by_phase(scenario, &behaviour_rows(scenario, &kept)?)
            .into_iter()
            .map(|rows| {
                (!rows.is_empty())
                    .then(|| FeatureReference::new(&rows, dim, 0))
                    .transpose()
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut me = Self {
            phases,
            own_spread: 0.0,
        };
        me.own_spread = me.distance(scenario, &held)?;
        Ok(me)
    }

    /// The distance from `tracks` (at least one with two steps) to the
    /// reference half of the demonstrations: the largest over the fifths of
    /// the episode that both hold rows of.
    pub fn distance(&self, scenario: &Scenario, tracks: &[Track]) -> Result<f64, LearnError> {
        let rows = by_phase(scenario, &behaviour_rows(scenario, tracks)?);
        let mut worst: Option<f64> = None;
        for (reference, rows) in self.phases.iter().zip(&rows) {
            if let Some(r) = reference.as_ref().filter(|_| !rows.is_empty()) {
                let d = r.distance(rows)?;
                worst = Some(worst.map_or(d, |w| w.max(d)));
            }
        }
        worst.ok_or_else(|| {
            LearnError::Shape("no step of the tracks to compare with the demonstrations".into())
        })
    }

    /// The recording's own spread: its held-out half's distance.
    pub fn own_spread(&self) -> f64 {
        self.own_spread
    }

    /// The score of a swarm at `distance` when the random swarm is at
    /// `random`: `(random - distance) / (random - own spread)`, at most 1;
    /// `None` where the random swarm is no farther than the recording's own
    /// spread (the features cannot tell anything from it).
    pub fn score(&self, distance: f64, random: f64) -> Option<f64> {
        let scale = random - self.own_spread;
        (scale > 1e-12).then(|| ((random - distance) / scale).min(1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_sim::{Init, RandomPolicy, StillPolicy, run_episodes, scripted_for};

    fn tracks(
        scenario: &Scenario,
        policy: &mut dyn swarm_sim::Policy,
        n: usize,
        seed: u64,
    ) -> Vec<Track> {
        run_episodes(scenario, policy, n, seed, &Init::Random, true)
            .unwrap()
            .into_iter()
            .filter_map(|e| e.cells)
            .collect()
    }

    #[test]
    fn rows_hold_the_pairs_and_the_track() {
        let scenario = Scenario::resolve("obstacle_avoidance").unwrap();
        let t = tracks(&scenario, &mut RandomPolicy, 2, 3);
        let rows = behaviour_rows(&scenario, &t).unwrap();
        let steps: usize = t.iter().map(|t| t.len() - 1).sum();
        assert_eq!(
            rows.len(),
            steps * scenario.n_agents() * behaviour_dim(&scenario)
        );
        let dim = behaviour_dim(&scenario);
        let extra = |row: usize, k: usize| rows[row * dim + 2 * scenario.feature_dim() + k];
        // The first step of the first track, agent 0: a tenth of the way in
        // at most, covering one or two cells over two steps.
        assert!(extra(0, 2) > 0.0 && extra(0, 2) <= 0.1);
        assert!((0.5..=1.0).contains(&extra(0, 5)));
        assert!(rows.iter().all(|v| v.is_finite()));
    }

    /// The scripted swarm scores near 1 against its own demonstrations, the
    /// random swarm 0, and a swarm that stands still well below 1.
    #[test]
    fn the_score_runs_from_random_to_the_recording_itself() {
        let scenario = Scenario::resolve("obstacle_avoidance").unwrap();
        let demos = tracks(&scenario, &mut scripted_for(&scenario), 40, 1);
        let yard = BehaviourReference::new(&scenario, &demos).unwrap();
        let random = yard
            .distance(&scenario, &tracks(&scenario, &mut RandomPolicy, 40, 2))
            .unwrap();
        let same = yard
            .distance(
                &scenario,
                &tracks(&scenario, &mut scripted_for(&scenario), 40, 3),
            )
            .unwrap();
        let still = yard
            .distance(&scenario, &tracks(&scenario, &mut StillPolicy, 40, 4))
            .unwrap();
        assert_eq!(yard.score(random, random), Some(0.0));
        let (same, still) = (
            yard.score(same, random).unwrap(),
            yard.score(still, random).unwrap(),
        );
        assert!(same > 0.8, "scripted {same}");
        assert!(still < 0.5, "still {still}");
        assert!(BehaviourReference::new(&scenario, &demos[..1]).is_err());
    }

    /// The worked example of `docs/decisions.md`: `timer` scouts for a fifth
    /// of the episode, then gathers. A swarm that gathers at once (the
    /// scripted aggregation swarm) earns about the same return, but not the
    /// behaviour score; another flight of `timer` does.
    #[test]
    fn a_swarm_that_gathers_at_once_is_no_twin_of_one_that_scouts_first() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let timer = |seed| {
            let mut p = swarm_sim::zoo::by_name("timer", &scenario).unwrap();
            tracks(&scenario, &mut p, 40, seed)
        };
        let yard = BehaviourReference::new(&scenario, &timer(1)).unwrap();
        let random = yard
            .distance(&scenario, &tracks(&scenario, &mut RandomPolicy, 40, 2))
            .unwrap();
        let again = yard.distance(&scenario, &timer(3)).unwrap();
        let at_once = yard
            .distance(
                &scenario,
                &tracks(&scenario, &mut scripted_for(&scenario), 40, 4),
            )
            .unwrap();
        let (again, at_once) = (
            yard.score(again, random).unwrap(),
            yard.score(at_once, random).unwrap(),
        );
        eprintln!("timer again {again:.3}, gathering at once {at_once:.3}");
        assert!(again > 0.8, "timer again {again}");
        assert!(at_once < 0.3, "at once {at_once}, timer again {again}");
    }
}
