//! How a swarm moves when it does not hover between moves: each robot's speed
//! over half-second windows (long enough that the noise of the poses does not
//! pass for motion) and every robot's distance to its nearest neighbour, every
//! half second. `scenario from-bag --discretise` suggests its cell and period
//! from them.

use serde::Serialize;
use swarm_sim::stats::percentile;

/// A robot's speed is measured over windows of at least this long...
const WINDOW_NS: u64 = 500_000_000;
/// ...and a window longer than this (a silence, or the next episode) is no move.
const MAX_WINDOW_NS: u64 = 2 * WINDOW_NS;
/// Samples kept of each kind (a long recording is summarised by its first).
const MAX_SAMPLES: usize = 200_000;

/// The speeds and spacings seen so far.
#[derive(Debug, Default, Clone)]
pub(super) struct Flow {
    /// Per robot: where its current window began (ns, x, y).
    window: Vec<Option<(u64, [f64; 2])>>,
    /// Per robot: its latest pose.
    latest: Vec<Option<(u64, [f64; 2])>>,
    /// Speeds, m/s, and speeds along the axes (|vx| + |vy|).
    speeds: Vec<f64>,
    axis_speeds: Vec<f64>,
    /// Heights at the end of each window, metres.
    heights: Vec<f64>,
    /// Distances to the nearest neighbour, metres.
    neighbours: Vec<f64>,
    next_snapshot_ns: u64,
}

/// How the robots moved: the medians of their windowed speeds and spacings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlowSummary {
    /// The median speed of a robot over half-second windows, m/s.
    pub median_speed_mps: f64,
    /// The median of `|vx| + |vy|` over the same windows: the cells per second
    /// a walk on the grid's four neighbours needs, times the cell size.
    pub median_axis_speed_mps: f64,
    /// The 90th percentile of `|vx| + |vy|`, m/s.
    pub p90_axis_speed_mps: f64,
    /// The median distance from a robot to its nearest neighbour, metres;
    /// `None` for a single robot.
    pub median_neighbour_m: Option<f64>,
    /// The robots' median height, metres.
    pub median_height_m: f64,
    /// Windows measured.
    pub windows: usize,
}

impl Flow {
    /// Robot `robot`'s pose at `t_ns`.
    pub(super) fn pose(&mut self, robot: usize, t_ns: u64, p: [f64; 3]) {
        if self.window.len() <= robot {
            self.window.resize(robot + 1, None);
            self.latest.resize(robot + 1, None);
        }
        let xy = [p[0], p[1]];
        self.latest[robot] = Some((t_ns, xy));
        match self.window[robot] {
            Some((t0, q)) if t_ns >= t0 => {
                let dt = t_ns - t0;
                if dt < WINDOW_NS {
                    return self.snapshot_due(t_ns);
                }
                if dt <= MAX_WINDOW_NS && self.speeds.len() < MAX_SAMPLES {
                    let s = dt as f64 / 1e9;
                    let (dx, dy) = (xy[0] - q[0], xy[1] - q[1]);
                    self.speeds.push(dx.hypot(dy) / s);
                    self.axis_speeds.push((dx.abs() + dy.abs()) / s);
                    self.heights.push(p[2]);
                }
                self.window[robot] = Some((t_ns, xy));
            }
            _ => self.window[robot] = Some((t_ns, xy)),
        }
        self.snapshot_due(t_ns);
    }

    /// Every half second, each robot's distance to its nearest neighbour
    /// among those seen within a quarter second.
    fn snapshot_due(&mut self, t_ns: u64) {
        if t_ns < self.next_snapshot_ns || self.neighbours.len() >= MAX_SAMPLES {
            return;
        }
        self.next_snapshot_ns = t_ns + WINDOW_NS;
        let fresh: Vec<[f64; 2]> = self
            .latest
            .iter()
            .flatten()
            .filter(|(t, _)| t.abs_diff(t_ns) <= WINDOW_NS / 2)
            .map(|&(_, p)| p)
            .collect();
        if fresh.len() < 2 {
            return;
        }
        for (i, p) in fresh.iter().enumerate() {
            let nearest = fresh
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
                .fold(f64::INFINITY, f64::min);
            self.neighbours.push(nearest);
        }
    }

    /// The medians, once any window was measured.
    pub(super) fn summary(&self) -> Option<FlowSummary> {
        let quantile = |v: &[f64], q: f64| -> Option<f64> {
            let mut sorted = v.to_vec();
            sorted.sort_by(f64::total_cmp);
            (!sorted.is_empty()).then(|| percentile(&sorted, q))
        };
        let median = |v: &[f64]| quantile(v, 0.5);
        Some(FlowSummary {
            p90_axis_speed_mps: quantile(&self.axis_speeds, 0.9)?,
            median_speed_mps: median(&self.speeds)?,
            median_axis_speed_mps: median(&self.axis_speeds)?,
            median_neighbour_m: median(&self.neighbours),
            median_height_m: median(&self.heights)?,
            windows: self.speeds.len(),
        })
    }
}

impl FlowSummary {
    /// A cell for reading the swarm onto a grid: the robots' median distance
    /// to their nearest neighbour (neighbours about a cell apart, as on a
    /// lattice), to 5 cm, from 0.1 to 1 m; 0.3 m for a single robot.
    pub fn suggested_cell_m(&self) -> f64 {
        let spacing = self.median_neighbour_m.unwrap_or(0.3);
        ((spacing / 0.05).round() * 0.05).clamp(0.1, 1.0)
    }

    /// The control period that moves a robot at most about one cell per step
    /// along the axes in nine steps of ten (a walk on cells moves one a
    /// step): `cell / p90_axis_speed`, to 0.1 s, at least 0.1 s (10 s for a
    /// swarm that hardly moves).
    pub fn suggested_period_s(&self, cell_m: f64) -> f64 {
        if self.p90_axis_speed_mps <= cell_m / 10.0 {
            return 10.0;
        }
        ((cell_m / self.p90_axis_speed_mps * 10.0).round() / 10.0).max(0.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two robots circling 0.4 m apart at 0.3 m/s, poses at 100 Hz with a
    /// millimetre of noise: their speed, spacing and the suggestions.
    #[test]
    fn robots_circling_give_their_speed_and_spacing() {
        let mut flow = Flow::default();
        let mut noise = swarm_sim::Rng::new(3);
        for k in 0..6000_u64 {
            let t = k as f64 / 100.0;
            let a = 0.3 / 0.2 * t; // 0.3 m/s on a circle of 0.2 m
            for (r, side) in [(0, 1.0), (1, -1.0)] {
                let (jx, jy) = (noise.unit_f64() - 0.5, noise.unit_f64() - 0.5);
                let p = [
                    side * 0.2 * a.cos() + 0.002 * jx,
                    side * 0.2 * a.sin() + 0.002 * jy,
                    1.0,
                ];
                flow.pose(r, k * 10_000_000, p);
            }
        }
        let s = flow.summary().unwrap();
        assert!((s.median_speed_mps - 0.3).abs() < 0.01, "{s:?}");
        // |vx| + |vy| over a circle averages 4/pi times the speed.
        assert!((s.median_axis_speed_mps / 0.3 - 1.35).abs() < 0.1, "{s:?}");
        assert!((s.median_neighbour_m.unwrap() - 0.4).abs() < 0.01, "{s:?}");
        assert_eq!(s.suggested_cell_m(), 0.4);
        // The 90th percentile of |cos| + |sin| on a circle is about 1.40.
        assert!((s.p90_axis_speed_mps / 0.3 - 1.40).abs() < 0.05, "{s:?}");
        assert_eq!(s.suggested_period_s(0.4), 1.0);
        // A pause between episodes is no move.
        let mut paused = Flow::default();
        paused.pose(0, 0, [0.0, 0.0, 1.0]);
        paused.pose(0, 5_000_000_000, [2.0, 0.0, 1.0]);
        assert_eq!(paused.summary(), None);
    }
}
