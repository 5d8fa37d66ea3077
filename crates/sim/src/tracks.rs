//! Episodes as the cells their agents stood in: the [`Track`] type every part
//! passes around (a demonstration, a flown episode, a replayed one), its true
//! return scored in the control layer, and the one count of cell visits that
//! coverage heat maps and coverage overlaps are made from.

use crate::env::{Cell, EnvError, VecEnv};
use crate::scenario::Scenario;

/// One episode's cells, `[step][agent]` (the start included).
pub type Track = Vec<Vec<Cell>>;

/// The true return of a track, scored in the control layer (a move no single
/// action explains counts as staying). 0 for an empty track.
pub fn track_return(scenario: &Scenario, track: &[Vec<Cell>]) -> Result<f64, EnvError> {
    let Some(start) = track.first() else {
        return Ok(0.0);
    };
    let mut env = VecEnv::new(scenario, 1);
    env.reset_with(std::slice::from_ref(start))?;
    for pair in track.windows(2) {
        if env.done() {
            break;
        }
        let actions: Vec<u8> = pair[0]
            .iter()
            .zip(&pair[1])
            .map(|(a, b)| a.action_to(*b).unwrap_or(0))
            .collect();
        env.step(&actions)?;
    }
    Ok(f64::from(env.episode_return(0)))
}

/// Walks `env` (of one environment) through every row of `track`: the first
/// row starts an episode ([`VecEnv::reset_with`]), each next one is followed
/// ([`VecEnv::follow`]), and `each(step, env)` sees the environment at every
/// row. How learners read a demonstration: observations, features and memory
/// cues as flying it gave them. A refused row gives its step with the error.
pub fn walk_track(
    env: &mut VecEnv,
    track: &[Vec<Cell>],
    mut each: impl FnMut(usize, &VecEnv),
) -> Result<(), (usize, EnvError)> {
    for (step, row) in track.iter().enumerate() {
        let row = std::slice::from_ref(row);
        if step == 0 {
            env.reset_with(row)
        } else {
            env.follow(row)
        }
        .map_err(|e| (step, e))?;
        each(step, env);
    }
    Ok(())
}

/// Visits of every grid cell over `tracks` (row-major, `y * width + x`); cells
/// off the grid are not counted.
pub fn visit_counts(scenario: &Scenario, tracks: &[Track]) -> Vec<u32> {
    let (w, h) = (
        usize::from(scenario.grid.width),
        usize::from(scenario.grid.height),
    );
    let mut counts = vec![0u32; w * h];
    for c in tracks.iter().flatten().flatten() {
        if let (Ok(x), Ok(y)) = (usize::try_from(c.x), usize::try_from(c.y))
            && x < w
            && y < h
        {
            counts[y * w + x] += 1;
        }
    }
    counts
}

/// [`visit_counts`] normalised to sum to 1 (all zeros for no visits).
pub fn coverage(scenario: &Scenario, tracks: &[Track]) -> Vec<f64> {
    let counts = visit_counts(scenario, tracks);
    let total: f64 = counts.iter().map(|&c| f64::from(c)).sum();
    counts
        .iter()
        .map(|&c| {
            if total > 0.0 {
                f64::from(c) / total
            } else {
                0.0
            }
        })
        .collect()
}

/// `sum min(p, q)` of two visit distributions: 1 when they agree, 0 when disjoint.
pub fn overlap(p: &[f64], q: &[f64]) -> f64 {
    p.iter().zip(q).map(|(a, b)| a.min(*b)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario() -> Scenario {
        Scenario::resolve("homing").unwrap()
    }

    #[test]
    fn visits_count_every_agent_at_every_step() {
        let s = scenario();
        let track: Track = vec![
            vec![Cell::new(0, 0), Cell::new(1, 0)],
            vec![Cell::new(0, 1), Cell::new(1, 0)],
        ];
        let counts = visit_counts(&s, std::slice::from_ref(&track));
        let w = usize::from(s.grid.width);
        assert_eq!(counts[1], 2);
        assert_eq!(counts[0], 1);
        assert_eq!(counts[w], 1);
        assert_eq!(counts.iter().sum::<u32>(), 4);
        let p = coverage(&s, &[track]);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(coverage(&s, &[]).iter().all(|&x| x == 0.0));
    }

    #[test]
    fn overlap_is_one_for_the_same_visits_and_zero_for_disjoint() {
        let s = scenario();
        let a: Track = vec![vec![Cell::new(0, 0), Cell::new(1, 1), Cell::new(2, 2)]];
        let b: Track = vec![vec![Cell::new(5, 5), Cell::new(6, 6), Cell::new(7, 7)]];
        let (pa, pb) = (coverage(&s, std::slice::from_ref(&a)), coverage(&s, &[b]));
        assert!((overlap(&pa, &pa) - 1.0).abs() < 1e-12);
        assert_eq!(overlap(&pa, &pb), 0.0);
    }

    #[test]
    fn an_empty_track_returns_nothing() {
        assert_eq!(track_return(&scenario(), &[]).unwrap(), 0.0);
    }
}
