//! Cohesion features in metres: the control layer's features (minus the
//! distance to every other agent, then to every fixed entity) measured on
//! continuous positions, so that a swarm recorded in continuous space and a
//! lattice swarm flown on the twin are compared on the same footing.

use crate::env::Cell;
use crate::motion::GridMap;
use crate::scenario::Scenario;

/// A position in the world frame, metres (x, y).
pub type Point = [f64; 2];

/// Appends every agent's features at `positions` (metres, agent order; the
/// fixed entities at their cells' centres): minus the distance in metres to
/// every other agent (nearest first with `[features] sort_agents`), then to
/// every fixed entity.
pub fn features_m(scenario: &Scenario, positions: &[Point], out: &mut Vec<f32>) {
    let map = GridMap::of(scenario);
    let fixed: Vec<Point> = scenario
        .entity_cells()
        .map(|c| {
            let (x, y) = map.centre(c);
            [x, y]
        })
        .collect();
    let dist = |a: &Point, b: &Point| -((a[0] - b[0]).hypot(a[1] - b[1])) as f32;
    for (i, p) in positions.iter().enumerate() {
        let start = out.len();
        out.extend(
            positions
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, q)| dist(p, q)),
        );
        if scenario.features.sort_agents {
            out[start..].sort_unstable_by(|a, b| b.total_cmp(a));
        }
        out.extend(fixed.iter().map(|q| dist(p, q)));
    }
}

/// The feature pairs `(f_{t-1}, f_t)` of every agent at every step of
/// `episodes` (`[episode][step][agent]`, metres), one row of `2 *
/// feature_dim` per agent and step, as the behaviour distance compares them.
pub fn pair_rows_m(scenario: &Scenario, episodes: &[Vec<Vec<Point>>]) -> Vec<f32> {
    let fd = scenario.feature_dim();
    let mut out = Vec::new();
    let (mut before, mut now) = (Vec::new(), Vec::new());
    for episode in episodes {
        for (step, row) in episode.iter().enumerate() {
            now.clear();
            features_m(scenario, row, &mut now);
            if step > 0 && before.len() == now.len() {
                for k in 0..row.len() {
                    out.extend_from_slice(&before[k * fd..(k + 1) * fd]);
                    out.extend_from_slice(&now[k * fd..(k + 1) * fd]);
                }
            }
            std::mem::swap(&mut before, &mut now);
        }
    }
    out
}

/// The centres of a track's cells, metres, `[step][agent]`.
pub fn centres(map: &GridMap, track: &[Vec<Cell>]) -> Vec<Vec<Point>> {
    track
        .iter()
        .map(|row| {
            row.iter()
                .map(|&c| {
                    let (x, y) = map.centre(c);
                    [x, y]
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::VecEnv;

    /// At cell centres, the features in metres are the control layer's
    /// times the grid's diagonal in metres (square cells).
    #[test]
    fn at_cell_centres_the_features_are_the_grids_scaled() {
        let scenario = Scenario::resolve("homing").unwrap();
        let map = GridMap::of(&scenario);
        let cells = vec![Cell::new(1, 2), Cell::new(5, 5), Cell::new(9, 0)];
        let cells: Vec<Cell> = cells.into_iter().take(scenario.n_agents()).collect();
        let mut env = VecEnv::new(&scenario, 1);
        env.reset_with(std::slice::from_ref(&cells)).unwrap();
        let grid = env.features().to_vec();
        let mut metres = Vec::new();
        let points = &centres(&map, std::slice::from_ref(&cells))[0];
        features_m(&scenario, points, &mut metres);
        assert_eq!(grid.len(), metres.len());
        let (w, h) = (
            f64::from(scenario.grid.width),
            f64::from(scenario.grid.height),
        );
        let diagonal_m = ((w - 1.0).powi(2) + (h - 1.0).powi(2)).sqrt() * map.cell_x_m;
        for (g, m) in grid.iter().zip(&metres) {
            assert!(
                (f64::from(*g) * diagonal_m - f64::from(*m)).abs() < 1e-4,
                "{g} {m}"
            );
        }
    }

    #[test]
    fn pairs_join_consecutive_steps_per_agent() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let n = scenario.n_agents();
        let step = |d: f64| (0..n).map(|i| [i as f64 * d, 0.0]).collect::<Vec<_>>();
        let rows = pair_rows_m(&scenario, &[vec![step(0.3), step(0.6), step(0.9)]]);
        let fd = scenario.feature_dim();
        assert_eq!(rows.len(), 2 * n * 2 * fd);
        // Agent 0's distance to agent 1 before and after the first step.
        assert!((rows[0] + 0.3).abs() < 1e-6 && (rows[fd] + 0.6).abs() < 1e-6);
    }
}
