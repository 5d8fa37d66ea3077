//! How far a swarm's behaviour is from a recorded one, measured on observed data
//! only: the sliced Wasserstein-1 distance between two sets of cohesion-feature
//! rows (Bonneel et al. 2015). Each of a fixed, seeded set of unit directions
//! projects both sets onto a line, where Wasserstein-1 is the mean gap between
//! matching quantiles; the distance is the mean over directions.
//!
//! It needs no reward, so it serves where the true reward is unknown: choosing
//! the training snapshot of a reconstruction whose swarm looks most like the
//! recording, and comparing a twin with the swarm it copies.

use swarm_sim::{Cell, Init, Policy, Rng, Scenario, Track, run_episodes};

use crate::LearnError;
use crate::eval::NeuralPolicy;
use crate::magail::expert_features;
use crate::mappo::record_bytes;
use crate::model::AgentNets;
use crate::nets::Mlp;
use crate::tensors::{matrix, values};

/// Directions the rows are projected on.
pub const PROJECTIONS: usize = 64;
/// Quantiles compared along each direction.
pub const QUANTILES: usize = 200;

/// A reference set of rows, projected and summarised once.
#[derive(Debug, Clone)]
pub struct FeatureReference {
    dim: usize,
    /// `[direction][dim]`, unit length.
    directions: Vec<f32>,
    /// `[direction][quantile]`.
    quantiles: Vec<f32>,
}

impl FeatureReference {
    /// The reference for `rows` (`[row][dim]`, flat), with directions from `seed`.
    pub fn new(rows: &[f32], dim: usize, seed: u64) -> Result<Self, LearnError> {
        check(rows, dim)?;
        let directions = directions(dim, seed);
        let mut lines = project(&directions, dim, rows)?;
        for line in &mut lines {
            line.sort_unstable_by(f32::total_cmp);
        }
        Ok(Self {
            dim,
            quantiles: quantiles(&lines),
            directions,
        })
    }

    /// Length of a row.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The sliced Wasserstein-1 distance from `rows` to the reference.
    pub fn distance(&self, rows: &[f32]) -> Result<f64, LearnError> {
        check(rows, self.dim)?;
        let mut lines = project(&self.directions, self.dim, rows)?;
        for line in &mut lines {
            line.sort_unstable_by(f32::total_cmp);
        }
        Ok(mean_gap(&quantiles(&lines), &self.quantiles))
    }
}

/// A set of rows that grows, kept projected and sorted along each direction, so
/// its distance to another such set costs the new rows' projections and a merge,
/// not a pass over every row so far (what `replay` measures at every step).
#[derive(Debug, Clone)]
pub struct RunningProjection {
    dim: usize,
    directions: Vec<f32>,
    /// `[direction]`: every row's projection, ascending.
    lines: Vec<Vec<f32>>,
}

impl RunningProjection {
    /// An empty set of rows of `dim` values, with the directions of a
    /// [`FeatureReference`] made with the same `seed`.
    pub fn new(dim: usize, seed: u64) -> Self {
        Self {
            dim,
            directions: directions(dim, seed),
            lines: vec![Vec::new(); PROJECTIONS],
        }
    }

    /// Rows so far.
    pub fn len(&self) -> usize {
        self.lines.first().map_or(0, Vec::len)
    }

    /// Whether no row was pushed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Adds `rows` (`[row][dim]`, flat).
    pub fn push(&mut self, rows: &[f32]) -> Result<(), LearnError> {
        if rows.is_empty() {
            return Ok(());
        }
        check(rows, self.dim)?;
        for (line, mut new) in self
            .lines
            .iter_mut()
            .zip(project(&self.directions, self.dim, rows)?)
        {
            new.sort_unstable_by(f32::total_cmp);
            let old = std::mem::take(line);
            let mut merged = Vec::with_capacity(old.len() + new.len());
            let (mut a, mut b) = (old.iter().peekable(), new.iter().peekable());
            while let (Some(&&x), Some(&&y)) = (a.peek(), b.peek()) {
                if x.total_cmp(&y).is_le() {
                    merged.push(x);
                    a.next();
                } else {
                    merged.push(y);
                    b.next();
                }
            }
            merged.extend(a);
            merged.extend(b);
            *line = merged;
        }
        Ok(())
    }

    /// The sliced Wasserstein-1 distance between the two sets (which must share
    /// a row length and a seed); none while either is empty.
    pub fn distance(&self, other: &Self) -> Option<f64> {
        if self.is_empty() || other.is_empty() || self.dim != other.dim {
            return None;
        }
        Some(mean_gap(&quantiles(&self.lines), &quantiles(&other.lines)))
    }
}

/// [`PROJECTIONS`] seeded unit directions in `dim` dimensions, `[direction][dim]`.
fn directions(dim: usize, seed: u64) -> Vec<f32> {
    let mut rng = Rng::stream(seed, 0x5157);
    let mut directions = Vec::with_capacity(PROJECTIONS * dim);
    for _ in 0..PROJECTIONS {
        // A Gaussian vector, normalised, is uniform on the sphere.
        let v: Vec<f32> = (0..dim).map(|_| gaussian(&mut rng)).collect();
        let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-12);
        directions.extend(v.iter().map(|x| x / norm));
    }
    directions
}

/// Every row's projection on each direction, `[direction][row]`, unsorted.
fn project(directions: &[f32], dim: usize, rows: &[f32]) -> Result<Vec<Vec<f32>>, LearnError> {
    let n = rows.len() / dim.max(1);
    // One matrix product, `[rows, dim] x [dim, directions]`, a block of rows at a
    // time (a scalar dot product per row and direction cost 30 times as much at
    // 100 agents, and a whole copy of the rows as a tensor would double their
    // memory).
    let device = crate::backend::inference_device();
    let directions = matrix(directions.to_vec(), PROJECTIONS, dim, &device).transpose();
    let mut lines: Vec<Vec<f32>> = (0..PROJECTIONS).map(|_| Vec::with_capacity(n)).collect();
    for block in rows.chunks(BLOCK_ROWS * dim) {
        let m = block.len() / dim;
        let projected = values(matrix(block.to_vec(), m, dim, &device).matmul(directions.clone()))?;
        for row in projected.chunks_exact(PROJECTIONS) {
            for (line, &x) in lines.iter_mut().zip(row) {
                line.push(x);
            }
        }
    }
    Ok(lines)
}

/// The [`QUANTILES`] midpoint quantiles of each ascending line, flat.
fn quantiles(lines: &[Vec<f32>]) -> Vec<f32> {
    let mut out = Vec::with_capacity(lines.len() * QUANTILES);
    for line in lines {
        let n = line.len();
        for q in 0..QUANTILES {
            // The midpoint quantile (q + 1/2) / Q, linearly interpolated.
            let pos = (q as f64 + 0.5) / QUANTILES as f64 * n as f64 - 0.5;
            let pos = pos.clamp(0.0, n.saturating_sub(1) as f64);
            let (lo, frac) = (pos.floor() as usize, pos.fract() as f32);
            let hi = (lo + 1).min(n.saturating_sub(1));
            out.push(line[lo] + (line[hi] - line[lo]) * frac);
        }
    }
    out
}

/// The mean absolute gap between matching quantiles.
fn mean_gap(a: &[f32], b: &[f32]) -> f64 {
    let total: f64 = a.iter().zip(b).map(|(x, y)| f64::from((x - y).abs())).sum();
    total / (PROJECTIONS * QUANTILES) as f64
}

/// Rows projected at a time.
const BLOCK_ROWS: usize = 4096;

/// The behaviour of a policy as the distance sees it: the cohesion-feature pairs
/// `(f_t, f_{t+1})` of every agent and step of `episodes` episodes from `init`.
pub fn behaviour_rows(
    scenario: &Scenario,
    policy: &mut dyn Policy,
    init: &Init,
    episodes: usize,
    seed: u64,
) -> Result<Vec<f32>, LearnError> {
    let eps = run_episodes(scenario, policy, episodes, seed, init, true)?;
    let tracks: Vec<Track> = eps.into_iter().filter_map(|e| e.cells).collect();
    demonstration_rows(scenario, &tracks)
}

/// The same rows for recorded episodes (cells `[episode][step][agent]`).
pub fn demonstration_rows(scenario: &Scenario, episodes: &[Track]) -> Result<Vec<f32>, LearnError> {
    Ok(expert_features(scenario, episodes, true)?.concat())
}

/// A trainer's snapshot.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The actor's burn record.
    pub record: Vec<u8>,
    /// Whether it flies with sampled actions (else greedy).
    pub stochastic: bool,
    /// Its distance to the demonstrations.
    pub distance: f64,
    /// Learner episodes when it was taken.
    pub episodes: u64,
}

/// Keeps, of the snapshots it is shown, the one whose swarm (greedy or sampled,
/// whichever is closer) flies nearest the demonstrations, from the
/// demonstrations' own initial states. It needs no reward.
pub struct SnapshotSelector {
    scenario: Scenario,
    reference: FeatureReference,
    init: Init,
    episodes: usize,
    seed: u64,
    best: Option<Snapshot>,
    /// Learner episodes at which the next snapshot is due (`u64::MAX`: never).
    next: u64,
    /// Episodes between snapshots.
    every: u64,
}

impl SnapshotSelector {
    /// A selector scoring snapshots on `episodes` episodes from the starts of
    /// `demos`, with seed `seed`.
    pub fn new(
        scenario: &Scenario,
        demos: &[Track],
        episodes: usize,
        seed: u64,
    ) -> Result<Self, LearnError> {
        let rows = demonstration_rows(scenario, demos)?;
        let reference = FeatureReference::new(&rows, 2 * scenario.feature_dim(), seed)?;
        let starts: Vec<Vec<Cell>> = demos.iter().filter_map(|d| d.first().cloned()).collect();
        Ok(Self {
            scenario: scenario.clone(),
            reference,
            init: Init::Dataset(starts),
            episodes: episodes.max(1),
            seed,
            best: None,
            next: u64::MAX,
            every: 0,
        })
    }

    /// Scores snapshots on `config`'s schedule: from `select_from` of the
    /// budget on, every `select_every` learner episodes (never when 0).
    pub fn scheduled(mut self, config: &crate::magail::MagailConfig) -> Self {
        self.every = config.select_every;
        self.next = if config.select_every == 0 {
            u64::MAX
        } else {
            (config.select_from.clamp(0.0, 1.0) * config.episodes as f64) as u64
        };
        self
    }

    /// Offers `actors` when a snapshot is due at `episodes` learner episodes,
    /// or when training is `finished` (the final policy is always offered).
    /// Returns the greedy and sampled distances when it scored.
    pub fn tick(
        &mut self,
        actors: &[Mlp],
        episodes: u64,
        finished: bool,
    ) -> Result<Option<(f64, f64)>, LearnError> {
        let due = episodes >= self.next;
        if due {
            self.next = episodes.saturating_add(self.every);
        }
        if due || finished {
            self.offer(actors, episodes).map(Some)
        } else {
            Ok(None)
        }
    }

    /// Learner episodes at which the next snapshot is due.
    pub fn next_due(&self) -> u64 {
        self.next
    }

    /// The distance of the swarm of `actors` (one shared, or one per agent),
    /// greedy and sampled.
    pub fn score(&self, actors: &[Mlp]) -> Result<(f64, f64), LearnError> {
        let od = self.scenario.obs_dim();
        let one = |stochastic: bool| -> Result<f64, LearnError> {
            let mut policy = NeuralPolicy::of_actors(actors, od, stochastic);
            let rows = behaviour_rows(
                &self.scenario,
                &mut policy,
                &self.init,
                self.episodes,
                self.seed,
            )?;
            if let Some(e) = policy.error {
                return Err(e);
            }
            self.reference.distance(&rows)
        };
        Ok((one(false)?, one(true)?))
    }

    /// Scores `actor` and keeps it if it is the closest yet. Returns the greedy
    /// and sampled distances.
    pub fn offer(&mut self, actors: &[Mlp], episodes: u64) -> Result<(f64, f64), LearnError> {
        let (greedy, sampled) = self.score(actors)?;
        let (distance, stochastic) = if sampled <= greedy {
            (sampled, true)
        } else {
            (greedy, false)
        };
        if self.best.as_ref().is_none_or(|b| distance < b.distance) {
            self.best = Some(Snapshot {
                record: match actors {
                    [one] => record_bytes(one)?,
                    many => record_bytes(&AgentNets {
                        nets: many.to_vec(),
                    })?,
                },
                stochastic,
                distance,
                episodes,
            });
        }
        Ok((greedy, sampled))
    }

    /// The closest snapshot so far.
    pub fn best(&self) -> Option<&Snapshot> {
        self.best.as_ref()
    }

    /// Restores a resumed run's schedule and closest snapshot.
    pub fn restore(&mut self, next_due: u64, best: Option<Snapshot>) {
        self.next = next_due;
        self.best = best;
    }
}

fn check(rows: &[f32], dim: usize) -> Result<(), LearnError> {
    if dim == 0 || rows.is_empty() || !rows.len().is_multiple_of(dim) {
        return Err(LearnError::Shape(format!(
            "{} feature values do not make rows of {dim}",
            rows.len()
        )));
    }
    if let Some(i) = rows.iter().position(|v| !v.is_finite()) {
        return Err(LearnError::Shape(format!(
            "feature value {i} is {}",
            rows[i]
        )));
    }
    Ok(())
}

/// A standard normal draw (Box-Muller).
fn gaussian(rng: &mut Rng) -> f32 {
    let u1 = ((rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let u2 = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(n: usize, shift: f32, seed: u64) -> Vec<f32> {
        let mut rng = Rng::stream(seed, 1);
        (0..n * 3).map(|_| gaussian(&mut rng) + shift).collect()
    }

    #[test]
    fn zero_for_the_same_set_and_growing_with_a_shift() {
        let a = cloud(4000, 0.0, 1);
        let r = FeatureReference::new(&a, 3, 7).unwrap();
        assert!(r.distance(&a).unwrap() < 1e-6);
        let near = r.distance(&cloud(4000, 0.0, 2)).unwrap();
        let off = r.distance(&cloud(4000, 0.5, 3)).unwrap();
        let far = r.distance(&cloud(4000, 2.0, 4)).unwrap();
        assert!(near < 0.05, "{near}");
        assert!(near < off && off < far, "{near} {off} {far}");
        // A shift of s along every axis moves the projection on a unit direction
        // w by s * sum(w): mean |sum(w)| for uniform w in 3-D is about 0.92 s.
        assert!((far / 2.0 - 0.92).abs() < 0.15, "{far}");
    }

    #[test]
    fn a_running_projection_measures_what_a_reference_does() {
        let (a, b) = (cloud(300, 0.0, 1), cloud(200, 0.7, 2));
        let want = FeatureReference::new(&a, 3, 0)
            .unwrap()
            .distance(&b)
            .unwrap();
        let (mut ra, mut rb) = (RunningProjection::new(3, 0), RunningProjection::new(3, 0));
        assert_eq!(ra.distance(&rb), None);
        // In pieces of uneven size.
        for piece in a.chunks(3 * 17) {
            ra.push(piece).unwrap();
        }
        for piece in b.chunks(3 * 50) {
            rb.push(piece).unwrap();
        }
        assert_eq!(ra.len(), 300);
        let got = ra.distance(&rb).unwrap();
        assert!((got - want).abs() < 1e-6 * (1.0 + want), "{got} vs {want}");
        assert!(want > 0.1, "{want}");
        assert!(ra.push(&[1.0, 2.0]).is_err(), "a ragged row");
    }

    #[test]
    fn refuses_ragged_or_non_finite_rows() {
        assert!(FeatureReference::new(&[1.0, 2.0], 3, 0).is_err());
        let r = FeatureReference::new(&[1.0, 2.0, 3.0], 3, 0).unwrap();
        let e = r.distance(&[0.0, f32::NAN, 1.0]).unwrap_err().to_string();
        assert!(e.contains("NaN"), "{e}");
    }
}
