//! Splitting the stream of poses into episodes: at `/arena/episode` markers,
//! or without markers at the plan's boundaries (silences and resets) or by fixed
//! length.

use swarm_msgs::geometry_msgs::PoseArray;
use swarm_sim::{Cell, GridMap, Scenario};

use super::messages::Seen;
use super::plan::Plan;
use super::{Clock, Demonstration, EpisodeBuffer, Ingest, IngestOptions, QualityReport, robot_key};

impl EpisodeBuffer {
    /// An episode without poses yet, starting at `start_ns`.
    fn new(episode: u32, start_ns: u64) -> Self {
        Self {
            episode,
            start_ns,
            poses: Vec::new(),
        }
    }
}

impl<'a> Ingest<'a> {
    /// Nothing read yet.
    pub(super) fn new(scenario: &'a Scenario, options: &'a IngestOptions, plan: Plan) -> Self {
        Self {
            scenario,
            options,
            map: GridMap::of(scenario),
            entities: scenario.entity_cells().collect(),
            robots: Vec::new(),
            report: QualityReport::default(),
            current: None,
            demos: Vec::new(),
            last_seen: Vec::new(),
            pending: None,
            plan,
            next_boundary: 0,
            rows: 0,
            hovered_rows: 0,
        }
    }

    /// Takes in what one message held, at `t`.
    pub(super) fn seen(&mut self, t: u64, s: Seen<'_>) {
        match s {
            Seen::Marker(episode) => self.marker(t, episode),
            Seen::Entities(array) => {
                self.open_pending(t);
                self.entities(array);
            }
            Seen::Pose { robot, position } => self.pose(robot, t, position[0], position[1]),
            Seen::Unusable { robot } => {
                self.robot_index(robot);
                self.report
                    .poses_per_robot
                    .entry(robot.to_string())
                    .or_default();
            }
        }
    }

    /// Compares `/arena/entities` with the scenario's fixed cells.
    fn entities(&mut self, array: &PoseArray) {
        let found: Vec<Option<Cell>> = array
            .poses
            .iter()
            .map(|p| self.map.cell_of(p.position.x, p.position.y))
            .collect();
        if found.iter().copied().collect::<Option<Vec<_>>>().as_deref() != Some(&self.entities[..])
        {
            self.report.entities_mismatch = true;
        }
    }

    fn robot_index(&mut self, name: &str) -> usize {
        if let Some(i) = self.robots.iter().position(|r| r == name) {
            return i;
        }
        self.robots.push(name.to_string());
        self.last_seen.push(0);
        self.robots.len() - 1
    }

    /// The robots met so far with their index, in agent order (by the number in
    /// their name).
    pub(super) fn robots_in_order(&self) -> Vec<(usize, String)> {
        let mut robots: Vec<(usize, String)> = self.robots.iter().cloned().enumerate().collect();
        robots.sort_by_key(|(_, name)| robot_key(name));
        robots
    }

    /// Opens the episode a marker announced, at `t` (publish clock).
    pub(super) fn open_pending(&mut self, t: u64) {
        if let Some(episode) = self.pending.take() {
            self.current = Some(EpisodeBuffer::new(episode, t));
        }
    }

    /// One pose of `robot` at `t`, metres.
    pub(super) fn pose(&mut self, robot: &str, t: u64, x: f64, y: f64) {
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
        let [x0, x1, y0, y1] = self.scenario.motion.arena_bounds();
        if !(x0..=x1).contains(&x) || !(y0..=y1).contains(&y) {
            self.report.off_arena += 1;
            return;
        }
        if t < self.last_seen[i] {
            self.report.out_of_order += 1;
        }
        self.last_seen[i] = self.last_seen[i].max(t);
        if self.current.is_none() && self.plan.first_start_ns.is_some_and(|s| t < s) {
            // Before the first run: a take-off and the flight to its starts.
            return;
        }
        let episode_len = self.episode_len_ns();
        let boundaries = &self.plan.boundaries_ns;
        let mut passed = false;
        while self.next_boundary < boundaries.len() && boundaries[self.next_boundary] <= t {
            self.next_boundary += 1;
            passed = true;
        }
        let current = self.current.get_or_insert_with(|| EpisodeBuffer::new(0, t));
        let split = if boundaries.is_empty() {
            // Fixed-length episodes: this pose opens the next one (so the spacing
            // between episodes never accumulates into drift).
            t >= current.start_ns.saturating_add(episode_len)
        } else {
            passed && current.start_ns < t
        };
        if !self.report.used_markers && split {
            let next = EpisodeBuffer::new(current.episode + 1, t);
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

    /// The length of a fixed-length episode: the phase and every step, ns.
    fn episode_len_ns(&self) -> u64 {
        let t = &self.plan.timing;
        let s = t.phase_s + f64::from(t.steps) * t.control_period_s;
        (s.max(t.control_period_s) * 1e9).round() as u64
    }

    /// An `/arena/episode` marker announcing `episode` at `t`.
    pub(super) fn marker(&mut self, t: u64, episode: u32) {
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
            if (span as f64) < self.plan.timing.control_period_s * 1e9 {
                current.episode = episode;
                return;
            }
        }
        if let Some(done) = self.current.take() {
            self.finish(done);
        }
        if let Some(skipped) = self.pending.replace(episode) {
            // Two markers with nothing between them: the first episode is empty.
            self.empty_episode(skipped);
        }
        if self.options.clock == Clock::Publish {
            return;
        }
        self.pending = None;
        self.current = Some(EpisodeBuffer::new(episode, t));
    }

    /// Counts an episode that a marker announced but no message followed.
    fn empty_episode(&mut self, episode: u32) {
        self.report.episodes_found += 1;
        self.report
            .missing_robots
            .push((episode, "every robot (no message)".into()));
    }

    /// Closes the last episode and hands out what was found.
    pub(super) fn into_results(mut self) -> (Vec<Demonstration>, QualityReport) {
        if let Some(done) = self.current.take() {
            self.finish(done);
        }
        if let Some(skipped) = self.pending.take() {
            self.empty_episode(skipped);
        }
        let robots: Vec<String> = self
            .robots_in_order()
            .into_iter()
            .map(|(_, name)| name)
            .collect();
        self.report.extra_robots = robots.len().saturating_sub(self.scenario.n_agents());
        self.report.robots = robots;
        self.plan.timing.hover_share =
            (self.rows > 0).then(|| self.hovered_rows as f64 / self.rows as f64);
        self.report.timing = self.plan.timing;
        self.report.splits = self.plan.splits;
        self.report.warnings = self.plan.warnings;
        self.report.doubts = self.plan.doubts;
        (self.demos, self.report)
    }
}
