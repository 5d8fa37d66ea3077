//! The comparison of the twin with the observed swarm: [`StepMetrics`] at each
//! control step (true returns so far, feature distance, coverage overlap), the
//! running feature distance kept step by step, and the whole-track one measured
//! at the end. Pure: no DDS here.

use serde::{Deserialize, Serialize};
use swarm_learn::distance::{FeatureReference, RunningProjection, demonstration_rows};
use swarm_sim::metric::{Point, pair_rows_m};
use swarm_sim::tracks::{Track, coverage, overlap, track_return};
use swarm_sim::{Cell, Scenario};

/// The comparison at one control step.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StepMetrics {
    /// Episode (0-based, of this replay).
    pub episode: usize,
    /// Control steps flown in the episode.
    pub step: usize,
    /// The twin's true return so far in the episode.
    pub twin_return: f64,
    /// The observed swarm's true return so far in the episode.
    pub observed_return: f64,
    /// Sliced Wasserstein distance between the two swarms' cohesion-feature pairs
    /// over every step flown so far (0: indistinguishable).
    pub feature_distance: Option<f64>,
    /// Overlap of the two swarms' cell-visit distributions so far (1: the same).
    pub coverage_overlap: f64,
}

/// The cohesion-feature pairs of a track's last step, `(f_{t-1}, f_t)` per
/// agent (none while it has one step).
fn last_pair_rows(scenario: &Scenario, track: &[Vec<Cell>]) -> anyhow::Result<Vec<f32>> {
    if track.len() < 2 {
        return Ok(Vec::new());
    }
    Ok(demonstration_rows(
        scenario,
        &[track[track.len() - 2..].to_vec()],
    )?)
}

/// The feature distance from `tracks` to `reference` (both need two steps).
pub fn feature_distance(
    scenario: &Scenario,
    reference: &[Track],
    tracks: &[Track],
) -> anyhow::Result<Option<f64>> {
    let usable =
        |t: &[Track]| -> Vec<Track> { t.iter().filter(|e| e.len() >= 2).cloned().collect() };
    let (reference, tracks) = (usable(reference), usable(tracks));
    if reference.is_empty() || tracks.is_empty() {
        return Ok(None);
    }
    let rows = demonstration_rows(scenario, &reference)?;
    let fitted = FeatureReference::new(&rows, 2 * scenario.feature_dim(), 0)?;
    Ok(Some(
        fitted.distance(&demonstration_rows(scenario, &tracks)?)?,
    ))
}

/// The feature distance in metres from `tracks` to `reference`, both
/// episodes of positions `[step][agent]` (x, y metres): the cohesion features
/// of continuous positions ([`swarm_sim::metric`]), so that a lattice twin of
/// a swarm that does not hover is judged against its poses, not against its
/// cells. `None` where either side has no step pair.
pub fn feature_distance_m(
    scenario: &Scenario,
    reference: &[Vec<Vec<Point>>],
    tracks: &[Vec<Vec<Point>>],
) -> anyhow::Result<Option<f64>> {
    let (rows, other) = (
        pair_rows_m(scenario, reference),
        pair_rows_m(scenario, tracks),
    );
    if rows.is_empty() || other.is_empty() {
        return Ok(None);
    }
    let fitted = FeatureReference::new(&rows, 2 * scenario.feature_dim(), 0)?;
    Ok(Some(fitted.distance(&other)?))
}

/// Every feature pair so far of both swarms, kept projected: the distance at
/// each step then costs the step's rows, not all of them again.
pub struct RunningComparison {
    observed_rows: RunningProjection,
    twin_rows: RunningProjection,
}

impl RunningComparison {
    /// Nothing seen yet, for `scenario`'s features.
    pub fn new(scenario: &Scenario) -> Self {
        let pair_dim = 2 * scenario.feature_dim();
        Self {
            observed_rows: RunningProjection::new(pair_dim, 0),
            twin_rows: RunningProjection::new(pair_dim, 0),
        }
    }

    /// Takes in the observed swarm's newest step (the last of `track`).
    pub fn push_observed(
        &mut self,
        scenario: &Scenario,
        track: &[Vec<Cell>],
    ) -> anyhow::Result<()> {
        self.observed_rows.push(&last_pair_rows(scenario, track)?)?;
        Ok(())
    }

    /// Takes in the twin's newest step (the last of `track`).
    pub fn push_twin(&mut self, scenario: &Scenario, track: &[Vec<Cell>]) -> anyhow::Result<()> {
        self.twin_rows.push(&last_pair_rows(scenario, track)?)?;
        Ok(())
    }

    /// The metrics at `step` of `episode`: `observed` and `twin` hold every
    /// episode flown so far, the current one last (its returns so far; the
    /// coverage overlap over all of them).
    pub fn measure(
        &self,
        scenario: &Scenario,
        (episode, step): (usize, usize),
        observed: &[Track],
        twin: &[Track],
    ) -> anyhow::Result<StepMetrics> {
        Ok(StepMetrics {
            episode,
            step,
            twin_return: track_return(scenario, twin.last().map_or(&[][..], |t| t))?,
            observed_return: track_return(scenario, observed.last().map_or(&[][..], |t| t))?,
            feature_distance: self.observed_rows.distance(&self.twin_rows),
            coverage_overlap: overlap(&coverage(scenario, observed), &coverage(scenario, twin)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_sim::{Init, RandomPolicy, run_episodes};

    fn random_tracks(scenario: &Scenario, n: usize, seed: u64) -> Vec<Track> {
        run_episodes(scenario, &mut RandomPolicy, n, seed, &Init::Random, true)
            .unwrap()
            .into_iter()
            .filter_map(|e| e.cells)
            .collect()
    }

    /// The distance replay keeps step by step is the one measured on the whole
    /// tracks at the end.
    #[test]
    fn the_running_feature_distance_is_the_whole_tracks_one() {
        let scenario = Scenario::resolve("homing").unwrap();
        let tracks = random_tracks(&scenario, 3, 11);
        let (observed, twin) = (&tracks[..2], &tracks[2..]);
        let mut running = RunningComparison::new(&scenario);
        for track in observed {
            for step in 1..=track.len() {
                running.push_observed(&scenario, &track[..step]).unwrap();
            }
        }
        for step in 1..=twin[0].len() {
            running.push_twin(&scenario, &twin[0][..step]).unwrap();
        }
        let whole = feature_distance(&scenario, observed, twin)
            .unwrap()
            .unwrap();
        let m = running
            .measure(&scenario, (1, twin[0].len()), observed, twin)
            .unwrap();
        let running = m.feature_distance.unwrap();
        assert!((whole - running).abs() < 1e-6, "{whole} vs {running}");
        assert!(whole > 0.0);
    }

    /// A step's returns are the last tracks' so far; the overlap covers all of
    /// them; a swarm measured against itself overlaps fully.
    #[test]
    fn a_step_measures_the_last_tracks_and_every_visit() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let tracks = random_tracks(&scenario, 2, 5);
        let running = RunningComparison::new(&scenario);
        let m = running
            .measure(&scenario, (1, 7), &tracks, &tracks)
            .unwrap();
        assert_eq!((m.episode, m.step), (1, 7));
        let last = track_return(&scenario, &tracks[1]).unwrap();
        assert_eq!(m.twin_return, last);
        assert_eq!(m.observed_return, last);
        assert!((m.coverage_overlap - 1.0).abs() < 1e-12);
        assert_eq!(m.feature_distance, None, "no rows pushed yet");
        let none = running.measure(&scenario, (0, 0), &[], &[]).unwrap();
        assert_eq!((none.twin_return, none.coverage_overlap), (0.0, 0.0));
    }

    #[test]
    fn a_feature_distance_needs_two_steps_on_both_sides() {
        let scenario = Scenario::resolve("homing").unwrap();
        let tracks = random_tracks(&scenario, 2, 3);
        let one_step: Vec<Track> = tracks.iter().map(|t| t[..1].to_vec()).collect();
        assert_eq!(
            feature_distance(&scenario, &one_step, &tracks).unwrap(),
            None
        );
        assert_eq!(
            feature_distance(&scenario, &tracks, &one_step).unwrap(),
            None
        );
        assert!(
            last_pair_rows(&scenario, &tracks[0][..1])
                .unwrap()
                .is_empty()
        );
        assert!(
            feature_distance(&scenario, &tracks, &tracks)
                .unwrap()
                .is_some()
        );
    }
}
