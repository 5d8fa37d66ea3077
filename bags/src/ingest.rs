//! Ingestion: a bag of recorded poses becomes control-layer demonstrations.
//!
//! Each robot's pose is sampled once per control step, a quarter period before
//! each next goal (`takeoff_s + k * control_period_s - period / 4` after each
//! `/arena/episode` marker, or after the start of each fixed-length episode when a
//! bag has no markers), mapped to its grid cell, and
//! the actions are inferred from consecutive cells. Everything odd is counted in a
//! [`QualityReport`]: gaps, jumps of more than one cell per step, robots missing
//! from an episode, NaN or infinite poses, stamps out of order, ambiguous actions.
//!
//! Times are the bag's publish times by default ([`Clock::Publish`]): the header
//! stamp the observer stores there, the clock of whoever measured the pose, so a
//! swarm flown faster than real time (`swarm --time-scale`) resamples at its own
//! control period. An `/arena/episode` marker has no stamp of its own: its
//! episode starts at the next stamped message (the swarm's `/arena/entities`,
//! stamped with the episode's start). [`Clock::Log`] uses the receive times
//! instead, for robots whose clocks disagree.

use std::collections::BTreeMap;

use serde::Serialize;
use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::tf2_msgs::TFMessage;
use swarm_msgs::{RosMessage, decode};
use swarm_sim::{ACTION_DELTAS, Cell, GridMap, Scenario};

use crate::error::BagError;
use crate::pool::{ENTITIES_TOPIC, EPISODE_TOPIC};
use crate::reader::{Bag, Damage, MessageRef};

/// Where robot poses come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PoseSource {
    /// `geometry_msgs/PoseStamped` topics matching a pattern with one `*` that
    /// names the robot, e.g. `/cf*/pose`.
    PoseTopics(String),
    /// `tf2_msgs/TFMessage` on `/tf`: transforms whose child frame matches the
    /// pattern (e.g. `cf*`).
    Tf(String),
    /// `nav_msgs/Odometry` topics matching the pattern (e.g. `/cf*/odom`).
    Odometry(String),
}

/// How to ingest.
#[derive(Debug, Clone, PartialEq)]
pub struct IngestOptions {
    /// Where poses come from.
    pub source: PoseSource,
    /// Seconds between a sample time and the nearest pose that may stand for it.
    pub tolerance_s: f64,
    /// Which of a message's times to resample on.
    pub clock: Clock,
}

/// Which clock ingestion reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Clock {
    /// Each message's publish time (the header stamp, as `swarmtwin observe`
    /// records it); its log time where the publish time is 0.
    #[default]
    Publish,
    /// Each message's log time (when the recorder received it).
    Log,
}

impl Default for IngestOptions {
    fn default() -> Self {
        Self {
            source: PoseSource::PoseTopics("/cf*/pose".into()),
            tolerance_s: 0.5,
            clock: Clock::Publish,
        }
    }
}

/// One demonstration: the cells of every agent at every control step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Demonstration {
    /// The episode number (the marker's value, or the index without markers).
    pub episode: u32,
    /// `[step][agent]`, the start first (`steps + 1` rows).
    pub cells: Vec<Vec<Cell>>,
    /// `[step][agent]`: the action that moves between consecutive cells, `None`
    /// where no single action does (a jump).
    pub actions: Vec<Vec<Option<u8>>>,
}

/// A stretch without poses from one robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gap {
    /// The robot.
    pub robot: String,
    /// Episode.
    pub episode: u32,
    /// Control step whose sample had no pose within the tolerance.
    pub step: usize,
}

/// Everything odd that ingestion met.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct QualityReport {
    /// Robot names found (the `*` of the pattern), in agent order.
    pub robots: Vec<String>,
    /// Pose messages read per robot.
    pub poses_per_robot: BTreeMap<String, u64>,
    /// Episodes found.
    pub episodes_found: usize,
    /// Episodes turned into demonstrations.
    pub episodes_kept: usize,
    /// Samples without a pose within the tolerance.
    pub gaps: Vec<Gap>,
    /// Steps where a robot moved more than one cell.
    pub jumps: usize,
    /// Robots with no pose at all in an episode: (episode, robot).
    pub missing_robots: Vec<(u32, String)>,
    /// Poses with NaN or infinite coordinates (skipped).
    pub non_finite: u64,
    /// Poses outside the arena (skipped; an arena offset or a wrong scenario).
    pub off_arena: u64,
    /// Samples where two robots stood in one cell (the episode is left out).
    pub shared_cells: u64,
    /// Robots beyond the scenario's agent count (the first by number are used).
    pub extra_robots: usize,
    /// Poses whose log time is earlier than the robot's previous one.
    pub out_of_order: u64,
    /// Messages that did not decode as their type (skipped).
    pub undecodable: u64,
    /// Stays that a blocked move would also explain (the action cannot be told
    /// from the cells); jumps are counted apart.
    pub ambiguous_actions: usize,
    /// Whether `/arena/entities` disagreed with the scenario's fixed cells.
    pub entities_mismatch: bool,
    /// Whether episodes were split at markers (else by fixed length).
    pub used_markers: bool,
}

#[derive(Debug, Default)]
struct EpisodeBuffer {
    episode: u32,
    start_ns: u64,
    /// Per robot: (log time, x, y).
    poses: Vec<Vec<(u64, f64, f64)>>,
}

/// Matches `text` against `pattern` with one `*`; returns what `*` stood for.
pub fn match_star<'a>(pattern: &str, text: &'a str) -> Option<&'a str> {
    let (prefix, suffix) = pattern.split_once('*')?;
    let rest = text.strip_prefix(prefix)?;
    let middle = rest.strip_suffix(suffix)?;
    (!middle.is_empty() && !middle.contains('/')).then_some(middle)
}

/// Robots sort by the number in their name (cf2 before cf10), then by name.
fn robot_key(name: &str) -> (u64, String) {
    let digits: String = name.chars().filter(char::is_ascii_digit).collect();
    (digits.parse().unwrap_or(u64::MAX), name.to_string())
}

struct Ingest<'a> {
    scenario: &'a Scenario,
    options: &'a IngestOptions,
    map: GridMap,
    robots: Vec<String>,
    report: QualityReport,
    current: Option<EpisodeBuffer>,
    demos: Vec<Demonstration>,
    last_seen: Vec<u64>,
    /// A marker whose episode opens at the next stamped message (publish clock).
    pending: Option<u32>,
}

impl Ingest<'_> {
    fn robot_index(&mut self, name: &str) -> usize {
        if let Some(i) = self.robots.iter().position(|r| r == name) {
            return i;
        }
        self.robots.push(name.to_string());
        self.last_seen.push(0);
        self.robots.len() - 1
    }

    /// Opens the episode a marker announced, at `t` (publish clock).
    fn open_pending(&mut self, t: u64) {
        if let Some(episode) = self.pending.take() {
            self.current = Some(EpisodeBuffer {
                episode,
                start_ns: t,
                poses: Vec::new(),
            });
        }
    }

    fn pose(&mut self, robot: &str, t: u64, x: f64, y: f64) {
        self.open_pending(t);
        let i = self.robot_index(robot);
        *self
            .report
            .poses_per_robot
            .entry(robot.to_string())
            .or_default() += 1;
        if !(x.is_finite() && y.is_finite()) {
            self.report.non_finite += 1;
            return;
        }
        let m = &self.scenario.motion;
        if !(0.0..=m.arena_x_m).contains(&x) || !(0.0..=m.arena_y_m).contains(&y) {
            self.report.off_arena += 1;
            return;
        }
        if t < self.last_seen[i] {
            self.report.out_of_order += 1;
        }
        self.last_seen[i] = self.last_seen[i].max(t);
        let episode_len = self.episode_len_ns();
        let current = self.current.get_or_insert_with(|| EpisodeBuffer {
            episode: 0,
            start_ns: t,
            poses: Vec::new(),
        });
        if !self.report.used_markers && t >= current.start_ns + episode_len {
            // Fixed-length episodes: this pose opens the next one (so the spacing
            // between episodes never accumulates into drift).
            let next = EpisodeBuffer {
                episode: current.episode + 1,
                start_ns: t,
                poses: Vec::new(),
            };
            let done = std::mem::replace(current, next);
            self.finish(done);
        }
        let Some(current) = self.current.as_mut() else {
            return;
        };
        if current.poses.len() <= i {
            current.poses.resize(i + 1, Vec::new());
        }
        current.poses[i].push((t, x, y));
    }

    fn episode_len_ns(&self) -> u64 {
        let m = &self.scenario.motion;
        let s = m.takeoff_s + f64::from(self.scenario.episode.steps) * m.control_period_s;
        (s * 1e9).round() as u64
    }

    fn marker(&mut self, t: u64, episode: u32) {
        let first = !self.report.used_markers;
        self.report.used_markers = true;
        if first && let Some(current) = self.current.as_mut() {
            // The first marker came in after a few poses (it travels on its own
            // topic, and a latched marker reaches a late recorder after live
            // poses): poses spanning less than a control period are the start of
            // the marker's episode, not an episode of their own.
            let span = current
                .poses
                .iter()
                .flatten()
                .map(|p| p.0)
                .max()
                .unwrap_or(current.start_ns)
                .saturating_sub(current.start_ns);
            if (span as f64) < self.scenario.motion.control_period_s * 1e9 {
                current.episode = episode;
                return;
            }
        }
        if let Some(done) = self.current.take() {
            self.finish(done);
        }
        if let Some(skipped) = self.pending.replace(episode) {
            // Two markers with nothing between them: the first episode is empty.
            self.report.episodes_found += 1;
            self.report
                .missing_robots
                .push((skipped, "every robot (no message)".into()));
        }
        if self.options.clock == Clock::Publish {
            return;
        }
        self.pending = None;
        self.current = Some(EpisodeBuffer {
            episode,
            start_ns: t,
            poses: Vec::new(),
        });
    }

    fn finish(&mut self, mut buffer: EpisodeBuffer) {
        self.report.episodes_found += 1;
        let n = self.scenario.n_agents();
        let steps = self.scenario.episode.steps as usize;
        let m = &self.scenario.motion;
        let tolerance = (self.options.tolerance_s * 1e9) as u64;
        // Sample a quarter period before each next goal, when the drone has long
        // arrived and hovers (see docs/decisions.md).
        let lead = (0.25 * m.control_period_s).min(0.5 * m.takeoff_s);
        let mut robots: Vec<(usize, String)> = self.robots.iter().cloned().enumerate().collect();
        robots.sort_by_key(|(_, name)| robot_key(name));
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
            let track = buffer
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
            let mut track = track;
            track.sort_by_key(|p| p.0);
            let mut cursor = 0;
            for (step, row) in cells.iter_mut().enumerate() {
                let at = buffer.start_ns
                    + ((m.takeoff_s + step as f64 * m.control_period_s - lead) * 1e9).round()
                        as u64;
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
                            robot: name.clone(),
                            episode: buffer.episode,
                            step,
                        });
                        ok = false;
                    }
                }
            }
        }
        if !ok {
            return;
        }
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

    fn infer_actions(&mut self, cells: &[Vec<Cell>]) -> Vec<Vec<Option<u8>>> {
        let (w, h) = (
            self.scenario.grid.width as i16,
            self.scenario.grid.height as i16,
        );
        cells
            .windows(2)
            .map(|pair| {
                let (before, after) = (&pair[0], &pair[1]);
                before
                    .iter()
                    .zip(after)
                    .enumerate()
                    .map(|(i, (&from, &to))| {
                        let action = from.action_to(to);
                        match action {
                            None => self.report.jumps += 1,
                            Some(0) => {
                                // Staying put is also what a blocked move does; moves
                                // resolve in id order, so lower ids block from where
                                // they went, higher ids from where they were.
                                let blocked = ACTION_DELTAS[1..].iter().any(|&(dx, dy)| {
                                    let c = Cell::new(from.x + dx, from.y + dy);
                                    c.x < 0
                                        || c.y < 0
                                        || c.x >= w
                                        || c.y >= h
                                        || after[..i].contains(&c)
                                        || before[i + 1..].contains(&c)
                                });
                                if blocked {
                                    self.report.ambiguous_actions += 1;
                                }
                            }
                            Some(_) => {}
                        }
                        action
                    })
                    .collect()
            })
            .collect()
    }
}

/// Reads every demonstration of `bag` for `scenario`.
pub fn ingest(
    bag: &Bag,
    scenario: &Scenario,
    options: &IngestOptions,
) -> Result<(Vec<Demonstration>, QualityReport), BagError> {
    let mut state = Ingest {
        scenario,
        options,
        map: GridMap::of(scenario),
        robots: Vec::new(),
        report: QualityReport::default(),
        current: None,
        demos: Vec::new(),
        last_seen: Vec::new(),
        pending: None,
    };
    let expected: Vec<Cell> = scenario
        .entities
        .cells
        .iter()
        .map(|c| Cell::new(c[0] as i16, c[1] as i16))
        .collect();
    let wrong = |m: &MessageRef, expected: &str| BagError::WrongType {
        path: m.file.to_path_buf(),
        topic: m.channel.topic.clone(),
        found: m.channel.type_name.clone(),
        expected: expected.into(),
    };
    bag.read(Damage::Refuse, |m: &MessageRef| {
        let topic = m.channel.topic.as_str();
        let t = match options.clock {
            Clock::Publish if m.publish_time_ns != 0 => m.publish_time_ns,
            _ => m.log_time_ns,
        };
        let expect = |type_name: &str| {
            if m.channel.type_name == type_name {
                Ok(())
            } else {
                Err(wrong(m, type_name))
            }
        };
        if topic == EPISODE_TOPIC {
            expect(<UInt32 as RosMessage>::TYPE_NAME)?;
            match decode::<UInt32>(m.data) {
                Ok(marker) => state.marker(t, marker.data),
                Err(_) => state.report.undecodable += 1,
            }
            return Ok(());
        }
        if topic == ENTITIES_TOPIC {
            expect(<PoseArray as RosMessage>::TYPE_NAME)?;
            state.open_pending(t);
            match decode::<PoseArray>(m.data) {
                Ok(array) => {
                    let found: Vec<Option<Cell>> = array
                        .poses
                        .iter()
                        .map(|p| state.map.cell_of(p.position.x, p.position.y))
                        .collect();
                    if found.iter().copied().collect::<Option<Vec<_>>>().as_deref()
                        != Some(&expected[..])
                    {
                        state.report.entities_mismatch = true;
                    }
                }
                Err(_) => state.report.undecodable += 1,
            }
            return Ok(());
        }
        match &options.source {
            PoseSource::PoseTopics(pattern) => {
                if let Some(robot) = match_star(pattern, topic) {
                    expect(<PoseStamped as RosMessage>::TYPE_NAME)?;
                    match decode::<PoseStamped>(m.data) {
                        Ok(p) => state.pose(robot, t, p.pose.position.x, p.pose.position.y),
                        Err(_) => state.report.undecodable += 1,
                    }
                }
            }
            PoseSource::Odometry(pattern) => {
                if let Some(robot) = match_star(pattern, topic) {
                    expect(<Odometry as RosMessage>::TYPE_NAME)?;
                    match decode::<Odometry>(m.data) {
                        Ok(o) => {
                            state.pose(robot, t, o.pose.pose.position.x, o.pose.pose.position.y)
                        }
                        Err(_) => state.report.undecodable += 1,
                    }
                }
            }
            PoseSource::Tf(pattern) => {
                if topic == "/tf" {
                    expect(<TFMessage as RosMessage>::TYPE_NAME)?;
                    match decode::<TFMessage>(m.data) {
                        Ok(tf) => {
                            for tr in &tf.transforms {
                                if let Some(robot) = match_star(pattern, &tr.child_frame_id) {
                                    let v = tr.transform.translation;
                                    state.pose(robot, t, v.x, v.y);
                                }
                            }
                        }
                        Err(_) => state.report.undecodable += 1,
                    }
                }
            }
        }
        Ok(())
    })?;
    if let Some(done) = state.current.take() {
        state.finish(done);
    }
    if let Some(skipped) = state.pending.take() {
        state.report.episodes_found += 1;
        state
            .report
            .missing_robots
            .push((skipped, "every robot (no message)".into()));
    }
    let mut robots = state.robots.clone();
    robots.sort_by_key(|r| robot_key(r));
    state.report.extra_robots = robots.len().saturating_sub(scenario.n_agents());
    state.report.robots = robots;
    Ok((state.demos, state.report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn star_patterns() {
        assert_eq!(match_star("/cf*/pose", "/cf12/pose"), Some("12"));
        assert_eq!(match_star("/cf*/pose", "/cf/pose"), None);
        assert_eq!(match_star("/cf*/pose", "/cf1/odom"), None);
        assert_eq!(match_star("/cf*/pose", "/cf1/x/pose"), None);
        assert_eq!(match_star("cf*", "cf3"), Some("3"));
    }

    #[test]
    fn robots_sort_by_number() {
        let mut names = vec!["10", "2", "1"];
        names.sort_by_key(|n| robot_key(n));
        assert_eq!(names, ["1", "2", "10"]);
    }
}
