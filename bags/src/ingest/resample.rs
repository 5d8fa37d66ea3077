//! Resampling a finished episode: each robot's pose once per control step,
//! mapped to its grid cell, and the episode kept as a demonstration if every
//! sample was found and no two robots shared a cell.

use swarm_sim::Cell;

use super::{Demonstration, EpisodeBuffer, Gap, Ingest};

impl Ingest<'_> {
    /// Turns a finished episode into a demonstration, or counts why not.
    pub(super) fn finish(&mut self, mut buffer: EpisodeBuffer) {
        self.report.episodes_found += 1;
        let Some(cells) = self.sample_cells(&mut buffer) else {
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
        let actions = self.infer_actions(&cells);
        self.report.episodes_kept += 1;
        self.demos.push(Demonstration {
            episode: buffer.episode,
            cells,
            actions,
        });
    }

    /// The cells of every agent at every control step, `[step][agent]`; `None`
    /// (after reporting what is missing) when a robot or a sample is.
    fn sample_cells(&mut self, buffer: &mut EpisodeBuffer) -> Option<Vec<Vec<Cell>>> {
        let n = self.scenario.n_agents();
        let steps = self.scenario.episode.steps as usize;
        let robots = self.robots_in_order();
        let mut ok = robots.len() >= n;
        if robots.len() < n {
            for k in robots.len()..n {
                self.report
                    .missing_robots
                    .push((buffer.episode, format!("agent {k} (no robot)")));
            }
        }
        let mut cells = vec![vec![Cell::new(0, 0); n]; steps + 1];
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
            ok &= self.sample_track(&track, buffer, name, agent, &mut cells);
        }
        ok.then_some(cells)
    }

    /// Fills column `agent` of `cells` from one robot's poses (sorted by time),
    /// sampling a quarter period before each next goal, when the drone has long
    /// arrived and hovers; returns whether every sample had a pose within the
    /// tolerance, reporting a gap for each that had none.
    fn sample_track(
        &mut self,
        track: &[(u64, f64, f64)],
        buffer: &EpisodeBuffer,
        name: &str,
        agent: usize,
        cells: &mut [Vec<Cell>],
    ) -> bool {
        let m = &self.scenario.motion;
        let tolerance = (self.options.tolerance_s * 1e9) as u64;
        let lead = (0.25 * m.control_period_s).min(0.5 * m.takeoff_s);
        let mut ok = true;
        let mut cursor = 0;
        for (step, row) in cells.iter_mut().enumerate() {
            let at = buffer.start_ns
                + ((m.takeoff_s + step as f64 * m.control_period_s - lead) * 1e9).round() as u64;
            while cursor + 1 < track.len() && track[cursor + 1].0 <= at {
                cursor += 1;
            }
            let nearest = [cursor, cursor + 1]
                .into_iter()
                .filter_map(|k| track.get(k))
                .min_by_key(|p| p.0.abs_diff(at));
            match nearest.filter(|p| p.0.abs_diff(at) <= tolerance) {
                Some(&(_, x, y)) => {
                    row[agent] = self.map.cell_of(x, y).unwrap_or(Cell::new(0, 0));
                }
                None => {
                    self.report.gaps.push(Gap {
                        robot: name.to_string(),
                        episode: buffer.episode,
                        step,
                    });
                    ok = false;
                }
            }
        }
        ok
    }
}
