//! Resampling a finished episode: each robot's pose once per control step,
//! mapped to its grid cell (for `timing = "sampled"`, walked onto cells by
//! `walk`), and the episode kept as a demonstration if every sample was found
//! and no two robots shared a cell.

use swarm_sim::metric::Point;
use swarm_sim::{Cell, Timing};

use super::report::Discretised;
use super::walk::walk;
use super::{Demonstration, EpisodeBuffer, Gap, Ingest};

/// An episode's samples: cells `[step][agent]`, whether every robot hovered
/// at each step, and the poses sampled (metres).
struct Sampled {
    cells: Vec<Vec<Cell>>,
    hovering: Vec<bool>,
    points: Vec<Vec<Point>>,
    /// For `timing = "sampled"`: what walking the poses onto cells cost.
    walked: Option<Discretised>,
}

/// A robot's poses within this many ns of a sample (or its neighbouring poses,
/// if farther) tell whether it hovered there.
const HOVER_WINDOW_NS: u64 = 100_000_000;

/// A move event is on goal k's grid point from this share of a period before
/// it to this share after (a fitted grid leaves its events within a few
/// hundredths of a period; a grid off by more, as an episode cut where the
/// run did not start, leaves them outside)...
const ON_GRID_BEFORE: f64 = 0.15;
const ON_GRID_AFTER: f64 = 0.25;

/// An episode whose cells disagree with the move events at more than one
/// step in this many (and more than one step) is not complete.
const OFF_FIT_SHARE: usize = 20;

/// One robot's poses: (time ns, x, y), sorted by time.
type Track = [(u64, f64, f64)];

/// Whether the robot hovered at pose `j`: the poses around it (within
/// [`HOVER_WINDOW_NS`], and its neighbours within `tolerance` ns) lie within
/// `radius` metres of it.
fn hovered(track: &Track, j: usize, radius: f64, tolerance: u64) -> bool {
    let (tj, xj, yj) = track[j];
    let near = |k: usize| {
        let (t, x, y) = track[k];
        let dt = t.abs_diff(tj);
        let neighbour = k + 1 == j || k == j + 1;
        (dt <= HOVER_WINDOW_NS || (neighbour && dt <= tolerance)).then(|| (x - xj).hypot(y - yj))
    };
    let before = (0..j).rev().map(near).take_while(Option::is_some).flatten();
    let after = (j + 1..track.len())
        .map(near)
        .take_while(Option::is_some)
        .flatten();
    before.chain(after).all(|d| d <= radius)
}

/// Steps of an episode starting at `start_ns` at whose goal (`phase + k *
/// period`) the cells `[step][agent]` and the swarm's move `events` (ns,
/// sorted) disagree: some robot's cell changed over the step without a move
/// event near its goal ([`ON_GRID_BEFORE`], [`ON_GRID_AFTER`]), or an event
/// came there and no cell changed. 0 without events.
fn steps_off_the_fit(
    events: &[u64],
    start_ns: u64,
    period: f64,
    phase: f64,
    cells: &[Vec<Cell>],
) -> usize {
    if events.is_empty() {
        return 0;
    }
    let at = |s: f64| start_ns.saturating_add((s.max(0.0) * 1e9).round() as u64);
    cells
        .windows(2)
        .enumerate()
        .filter(|(k, w)| {
            let goal = phase + *k as f64 * period;
            let (from, until) = (
                at(goal - ON_GRID_BEFORE * period),
                at(goal + ON_GRID_AFTER * period),
            );
            let i = events.partition_point(|&e| e < from);
            let moved_on_grid = events.get(i).is_some_and(|&e| e < until);
            moved_on_grid != (w[0] != w[1])
        })
        .count()
}

impl Ingest<'_> {
    /// Turns a finished episode into a demonstration, or counts why not.
    pub(super) fn finish(&mut self, mut buffer: EpisodeBuffer) {
        self.report.episodes_found += 1;
        let Some(Sampled {
            cells,
            hovering,
            points,
            walked,
        }) = self.sample_cells(&mut buffer)
        else {
            return;
        };
        let shared = cells
            .iter()
            .filter(|row| row.iter().enumerate().any(|(i, c)| row[..i].contains(c)))
            .count();
        if shared > 0 {
            self.report.shared_cells += shared as u64;
            return;
        }
        let off = self.off_the_fit(&buffer, &cells);
        if off > (self.plan.timing.steps as usize / OFF_FIT_SHARE).max(1) {
            self.report.off_the_fit.push((buffer.episode, off));
            return;
        }
        let (actions, ambiguous) = self.infer_actions(&cells);
        self.report.episodes_kept += 1;
        self.rows += hovering.len() as u64;
        self.hovered_rows += hovering.iter().filter(|&&h| h).count() as u64;
        let positions_m = match walked {
            Some(w) => {
                self.report
                    .discretised
                    .get_or_insert_with(|| Discretised::of(&self.map, &self.plan.timing))
                    .add(&w);
                points
            }
            None => Vec::new(),
        };
        self.demos.push(Demonstration {
            episode: buffer.episode,
            cells,
            actions,
            ambiguous,
            positions_m,
        });
    }

    /// [`steps_off_the_fit`] for this episode; 0 where the timing was not
    /// fitted to move events.
    fn off_the_fit(&self, buffer: &EpisodeBuffer, cells: &[Vec<Cell>]) -> usize {
        let t = &self.plan.timing;
        steps_off_the_fit(
            &self.plan.events_ns,
            buffer.start_ns,
            t.control_period_s,
            t.phase_s,
            cells,
        )
    }

    /// When each step's cell is sampled, ns: a quarter period before its goal
    /// (at it, for a swarm that does not hover: `timing = "sampled"`), no
    /// earlier than the episode's start, and no later than the episode's last
    /// pose when that pose is at most half a period short of the nominal end.
    fn sample_times(&self, buffer: &EpisodeBuffer) -> Vec<u64> {
        let t = &self.plan.timing;
        let (period, phase) = (t.control_period_s, t.phase_s);
        let lead = if self.sampled() { 0.0 } else { 0.25 * period };
        let nominal_end = phase + f64::from(t.steps) * period;
        let last = buffer.poses.iter().flatten().map(|p| p.0).max();
        let complete_last = last.filter(|&l| {
            l.saturating_sub(buffer.start_ns) as f64 / 1e9 >= nominal_end - 0.5 * period
        });
        (0..=t.steps)
            .map(|step| {
                let s = (phase + f64::from(step) * period - lead).max(0.0);
                let at = buffer.start_ns.saturating_add((s * 1e9).round() as u64);
                match complete_last {
                    Some(l) if at > l => l,
                    _ => at,
                }
            })
            .collect()
    }

    /// Whether the scenario reads a swarm that does not hover.
    fn sampled(&self) -> bool {
        self.scenario.episode.timing == Timing::Sampled
    }

    /// The cells of every agent at every control step, `[step][agent]`, per
    /// step whether every robot hovered, and the poses sampled; `None` (after
    /// reporting what is missing) when a robot or a sample is.
    fn sample_cells(&mut self, buffer: &mut EpisodeBuffer) -> Option<Sampled> {
        let n = self.scenario.n_agents();
        let times = self.sample_times(buffer);
        let robots = self.robots_in_order();
        let mut ok = robots.len() >= n;
        if robots.len() < n {
            for k in robots.len()..n {
                self.report
                    .missing_robots
                    .push((buffer.episode, format!("agent {k} (no robot)")));
            }
        }
        let mut cells = vec![vec![Cell::new(0, 0); n]; times.len()];
        let mut points = vec![vec![[0.0, 0.0]; n]; times.len()];
        let mut hovering = vec![true; times.len()];
        for (agent, (index, name)) in robots.iter().take(n).enumerate() {
            let mut track = buffer
                .poses
                .get_mut(*index)
                .map(std::mem::take)
                .unwrap_or_default();
            if track.is_empty() {
                self.report
                    .missing_robots
                    .push((buffer.episode, name.clone()));
                ok = false;
                continue;
            }
            track.sort_by_key(|p| p.0);
            let column = Column {
                episode: buffer.episode,
                name,
                agent,
            };
            let rows = (&mut cells[..], &mut points[..], &mut hovering[..]);
            ok &= self.sample_track(&track, &times, &column, rows);
        }
        if !ok {
            return None;
        }
        let walked = self.sampled().then(|| {
            let w = walk(&points, &self.map);
            cells = w.cells.clone();
            Discretised::of_walk(&w, n)
        });
        Some(Sampled {
            cells,
            hovering,
            points,
            walked,
        })
    }

    /// Fills column `agent` of `cells` and `points` from one robot's poses
    /// (sorted by time) at the sample `times`, and clears `hovering` where the
    /// robot moved; returns whether every sample had a pose within the
    /// tolerance, reporting a gap for each that had none.
    fn sample_track(
        &mut self,
        track: &Track,
        times: &[u64],
        column: &Column<'_>,
        (cells, points, hovering): (&mut [Vec<Cell>], &mut [Vec<Point>], &mut [bool]),
    ) -> bool {
        let tolerance = (self.options.tolerance_s * 1e9) as u64;
        let radius = self.plan.hover_radius_m;
        let mut ok = true;
        let mut cursor = 0;
        for (step, ((&at, row), xy)) in times.iter().zip(cells.iter_mut()).zip(points).enumerate() {
            while cursor + 1 < track.len() && track[cursor + 1].0 <= at {
                cursor += 1;
            }
            let nearest = [cursor, cursor + 1]
                .into_iter()
                .filter(|&k| k < track.len())
                .min_by_key(|&k| track[k].0.abs_diff(at));
            match nearest.filter(|&k| track[k].0.abs_diff(at) <= tolerance) {
                Some(k) => {
                    let (_, x, y) = track[k];
                    row[column.agent] = self.map.cell_of(x, y).unwrap_or(Cell::new(0, 0));
                    xy[column.agent] = [x, y];
                    if !hovered(track, k, radius, tolerance) {
                        hovering[step] = false;
                    }
                }
                None => {
                    self.report.gaps.push(Gap {
                        robot: column.name.to_string(),
                        episode: column.episode,
                        step,
                    });
                    ok = false;
                }
            }
        }
        ok
    }
}

/// Which column of an episode's cells a robot fills.
struct Column<'n> {
    episode: u32,
    name: &'n str,
    agent: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_that_change_where_the_swarm_moved_agree_with_the_fit() {
        let (start, period, phase) = (1_000_000_000_u64, 4.0, 2.0);
        // The robot moves on goals 0, 1 and 3 of 5; onsets 50 ms after each.
        let moves = [0_u32, 1, 3];
        let events: Vec<u64> = moves
            .iter()
            .map(|&k| start + ((phase + f64::from(k) * period + 0.05) * 1e9) as u64)
            .collect();
        let x = [0, 1, 2, 2, 3, 3];
        let cells: Vec<Vec<Cell>> = x.iter().map(|&x| vec![Cell::new(x, 0)]).collect();
        assert_eq!(steps_off_the_fit(&events, start, period, phase, &cells), 0);
        // Sampled a step late: every cell a step ahead of the moves.
        let late: Vec<Vec<Cell>> = [0, 0, 1, 2, 2, 3]
            .iter()
            .map(|&x| vec![Cell::new(x, 0)])
            .collect();
        assert_eq!(steps_off_the_fit(&events, start, period, phase, &late), 4);
        // A period not the swarm's: the moves fall on other steps.
        assert!(steps_off_the_fit(&events, start, 3.0, phase, &cells) >= 2);
        // Cut a third of a period early: the moves come off the grid.
        let early = start - (period / 3.0 * 1e9) as u64;
        assert!(steps_off_the_fit(&events, early, period, phase, &cells) >= 3);
        // No events (timing not fitted): nothing to compare.
        assert_eq!(steps_off_the_fit(&[], start, period, phase, &late), 0);
    }
}
