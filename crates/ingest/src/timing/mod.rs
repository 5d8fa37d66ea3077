//! Timing inference: a recording's control period, the phase of its goals in
//! each episode and the episode length, from the poses alone.
//!
//! A swarm's controller issues goals on a grid `start + phase + k * period`;
//! the robots move between cells right after each goal and hover otherwise.
//! [`TimingEstimator`] reads poses as a stream, in bounded memory (per robot its
//! last pose and whether it hovers; a list of move events; per episode its
//! start and last pose; the hover positions; the swarm's silences; the extent
//! of the poses), and [`TimingEstimator::finish`] fits the grid:
//!
//! - a move begins when two poses in a row leave the robot's hover position by
//!   more than a threshold that adapts to the pose noise (six times its
//!   standard deviation, at least 2 mm). A move that settles in a new hover is
//!   fitted whole (`shape`: constant speed, smoothstep, minimum jerk and
//!   Crazyswarm2's septic go_to, each by its duration and midpoint), and its
//!   onset comes from the profile that fits the swarm's moves best, once all
//!   are seen: every pose of the move tells, where at 100 Hz a go_to's first
//!   poses move about one noise width a sample. A move that fits no profile,
//!   or never settles, takes its onset from its first poses (those of its
//!   first 0.3 s, or up to 1.5 s for a slow start: constant acceleration from
//!   rest, constant speed or a smoother start);
//! - onsets of the swarm within a fraction of a second are one event; the gaps
//!   between events are whole multiples of the period: the largest candidate
//!   that explains nearly as many gaps as the best one, then a least-squares
//!   fit of the events to whole grid indices (one offset per episode: each
//!   episode's goals lie on a grid of its own, however long the pause before
//!   it);
//! - the phase is the offset from each episode's start, in `[-period / 4,
//!   3 period / 4)`: a take-off longer than three quarters of a period reads as
//!   whole extra steps;
//! - the steps are `round((duration - phase) / period)` for each episode (start
//!   to last pose), the most common value: an episode whose last pose is up to
//!   half a period short of its nominal end is complete;
//! - without `/arena/episode` markers, episodes split at a silence of every
//!   robot's poses longer than five pose intervals (and 0.5 s) after which at
//!   least two robots (and half the swarm) reappear farther from where they
//!   were than one and a half typical moves (hover to hover), half a move
//!   after a silence longer than a period (`silence`); a silence after which
//!   the robots are where they were is a dropout. They split where several
//!   robots jump at once between two poses far faster than any move (a
//!   reset); and, with the motion capture running between runs (`between`),
//!   at a flight to the next starts (moves of 1.75 typical moves or more at
//!   once, one of them 2.5 or more, which no control step covers) and at a
//!   landing (at least two robots and half the swarm below 30% of the hover
//!   height, and up again). The moves of a flight or a landing are on no grid
//!   of goals and are left out of the fit; the next episode starts one phase
//!   before the first goal of its grid after the robots had settled.
//!
//! `lattice` infers the grid of cells from the hover positions, its width and
//! height covering every pose but those of a jump. `flow` measures what a
//! swarm that does not hover does instead: its speed and its spacing.

mod between;
mod ends;
mod finish;
mod fit;
mod flow;
mod histogram;
mod lattice;
mod onset;
mod robot;
mod shape;
mod silence;

use serde::Serialize;

pub use between::Split;
pub use finish::{CONTINUOUS, MIN_HOVER_SHARE, TimingEstimate};
pub use flow::FlowSummary;
pub use lattice::{Lattice, infer_lattice};

use histogram::LogHistogram;
use robot::{Landing, Moved, Observed, Robot, Sample, SettledMove};
use silence::{Silence, Watch};

/// The timing a recording was resampled with.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RecordingTiming {
    /// Seconds between goals.
    pub control_period_s: f64,
    /// Seconds from an episode's start to its first goal.
    pub phase_s: f64,
    /// Control steps per episode (demonstrations have `steps + 1` rows).
    pub steps: u32,
    /// Where these numbers came from.
    pub origin: TimingOrigin,
    /// What the poses told, when they were asked.
    pub inferred: Option<InferredTiming>,
    /// The share of the demonstrations' sample times at which every robot
    /// hovered; `None` without demonstrations.
    pub hover_share: Option<f64>,
}

/// Where a [`RecordingTiming`] came from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TimingOrigin {
    /// The scenario's `timing = "pinned"`: its `[motion] control_period_s`,
    /// `takeoff_s` and `[episode] steps` as written.
    #[default]
    Pinned,
    /// Inferred from the poses, and the scenario's own numbers fit the inferred
    /// ones (period within 1 %, take-off within 0.1 s of the phase; or a whole
    /// multiple of the scenario's period, for a swarm that moved only on every
    /// second or third goal, with episodes exactly the scenario's steps long):
    /// the scenario's are used, the steps as the episodes' lengths tell.
    ScenarioFits,
    /// Inferred from the poses; the scenario's numbers do not fit.
    Inferred,
    /// Too few moves to infer anything: the scenario's numbers.
    ScenarioFallback,
    /// The scenario's `timing = "sampled"`: a swarm that does not hover,
    /// read as the nearest cell every `control_period_s` from `takeoff_s`.
    Sampled,
}

/// What the poses told about a recording's timing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InferredTiming {
    /// Seconds between goals.
    pub control_period_s: f64,
    /// Seconds from an episode's start to its first goal, in `[-period / 4,
    /// 3 period / 4)`.
    pub phase_s: f64,
    /// Control steps per episode, the most common over the episodes; `None`
    /// when the episodes could not be told apart (no markers, no pause, no
    /// reset).
    pub steps: Option<u32>,
    /// Move onsets detected.
    pub moves: usize,
    /// The swarm's move events (onsets within a fraction of a second merged)
    /// the grid was fitted to.
    pub events: usize,
    /// Events the fitted grid explains (within a tolerance of a goal).
    pub explained: usize,
    /// The root mean square of the explained events' distances from their
    /// goals, seconds: how well the grid fits.
    pub residual_s: f64,
}

/// The move threshold is never below this, metres.
pub(super) const THRESHOLD_FLOOR_M: f64 = 0.002;
/// The move threshold in standard deviations of the pose noise.
const NOISE_SIGMAS: f64 = 6.0;
/// The 25th percentile of the distance between consecutive hovering poses, in
/// standard deviations of the noise of each coordinate.
const Q25_PER_SIGMA: f64 = 1.0727;
/// Robots beyond this index are ignored.
const MAX_ROBOTS: usize = 1 << 16;
/// Caps on what is kept: hovers, silences, jump candidates, events, and the
/// onsets kept per event for its median.
const MAX_HOVERS: usize = 1 << 18;
const MAX_SILENCES: usize = 1 << 16;
const MAX_JUMPS: usize = 1 << 16;
const MAX_EVENTS: usize = 1 << 20;
const MAX_ONSETS_PER_EVENT: usize = 32;
const MAX_MOVES: usize = 1 << 20;
const MAX_LANDINGS: usize = 1 << 16;

/// Onsets of the swarm merged into one event.
#[derive(Debug, Clone)]
struct Event {
    sum: f64,
    n: u32,
    times: Vec<f64>,
}

impl Event {
    fn centre(&self) -> f64 {
        self.sum / f64::from(self.n.max(1))
    }
}

/// An episode as the poses cover it.
#[derive(Debug, Clone, Copy)]
struct Span {
    start_ns: u64,
    last_ns: Option<u64>,
    marked: bool,
    /// Without markers: what ended the episode before this one.
    split: Option<Split>,
    /// After a flight or a landing: when the robots had settled at their
    /// starts, ns; the episode's start is then set from its grid of goals.
    settled_ns: Option<u64>,
}

/// A pose far from the robot's previous one.
#[derive(Debug, Clone, Copy)]
struct Jump {
    ns: u64,
    prev_ns: u64,
    robot: usize,
    speed: f64,
}

/// Reads poses as a stream and infers the timing; see the module docs.
#[derive(Debug, Clone)]
pub struct TimingEstimator {
    origin_ns: Option<u64>,
    first_ns: u64,
    last_ns: u64,
    robots: Vec<Robot>,
    noise: LogHistogram,
    intervals: LogHistogram,
    speeds: LogHistogram,
    threshold: f64,
    /// The median interval and the 99th percentile of moving speeds, as of the
    /// last update (every 256 poses).
    interval: Option<f64>,
    speed_q99: Option<f64>,
    since_update: u32,
    /// Distances (xy) from the hover a move left to the one it ended in.
    move_lengths: LogHistogram,
    events: Vec<Event>,
    onsets: usize,
    hovers: Vec<([f64; 3], f64)>,
    /// Min x, max x, min y, max y of every pose but those of a jump.
    extent: Option<[f64; 4]>,
    spans: Vec<Span>,
    markers: usize,
    silences: Vec<Silence>,
    /// The last silence, while the robots' first poses after it come in.
    watch: Option<Watch>,
    pause_record_s: f64,
    jumps: Vec<Jump>,
    /// Every move from hover to hover, with its robot.
    moves: Vec<(usize, Moved)>,
    /// Every landing, with its robot.
    landings: Vec<(usize, Landing)>,
    /// Moves that settled, whose onsets wait for the swarm's motion profile.
    settled: Vec<SettledMove>,
    /// Speeds and spacings, for a swarm that does not hover.
    flow: flow::Flow,
}

impl Default for TimingEstimator {
    fn default() -> Self {
        Self::new()
    }
}

impl TimingEstimator {
    /// Nothing read yet.
    pub fn new() -> Self {
        Self {
            origin_ns: None,
            first_ns: u64::MAX,
            last_ns: 0,
            robots: Vec::new(),
            noise: LogHistogram::new(1e-6, 100.0, 20),
            intervals: LogHistogram::new(1e-4, 1e4, 200),
            speeds: LogHistogram::new(1e-4, 1e4, 20),
            move_lengths: LogHistogram::new(1e-4, 1e4, 100),
            threshold: THRESHOLD_FLOOR_M,
            interval: None,
            speed_q99: None,
            since_update: 0,
            events: Vec::new(),
            onsets: 0,
            hovers: Vec::new(),
            extent: None,
            spans: Vec::new(),
            markers: 0,
            silences: Vec::new(),
            watch: None,
            pause_record_s: 0.3,
            jumps: Vec::new(),
            moves: Vec::new(),
            landings: Vec::new(),
            settled: Vec::new(),
            flow: flow::Flow::default(),
        }
    }

    /// An episode starts at `t_ns` (an `/arena/episode` marker).
    pub fn episode_start(&mut self, t_ns: u64) {
        self.markers += 1;
        self.origin_ns.get_or_insert(t_ns);
        self.spans.push(Span {
            start_ns: t_ns,
            last_ns: None,
            marked: true,
            split: None,
            settled_ns: None,
        });
    }

    /// The median seconds between a robot's consecutive poses, once known.
    fn interval_s(&self) -> Option<f64> {
        self.interval
    }

    /// Seconds without a robot's pose after which its poses start a new
    /// stretch; a silence of the whole swarm must be longer to end an episode.
    fn pause_s(&self) -> f64 {
        self.interval_s().map_or(1.0, |i| (5.0 * i).max(0.5))
    }

    /// Seconds within which onsets are one event.
    fn merge_s(&self) -> f64 {
        0.3 + 1.5 * self.interval_s().unwrap_or(0.05)
    }

    /// One pose of robot number `robot` (a small index the caller keeps per
    /// name) at `t_ns`, metres. Poses with a NaN or infinite coordinate are
    /// ignored.
    pub fn pose(&mut self, robot: usize, t_ns: u64, position: [f64; 3]) {
        if robot >= MAX_ROBOTS || !position.iter().all(|v| v.is_finite()) {
            return;
        }
        let origin = *self.origin_ns.get_or_insert(t_ns);
        if self.spans.is_empty() {
            self.spans.push(Span {
                start_ns: t_ns,
                last_ns: None,
                marked: false,
                split: None,
                settled_ns: None,
            });
        }
        if let Some(span) = self.spans.last_mut() {
            span.last_ns = Some(span.last_ns.map_or(t_ns, |l| l.max(t_ns)));
        }
        self.swarm_pause(t_ns);
        self.first_ns = self.first_ns.min(t_ns);
        self.last_ns = self.last_ns.max(t_ns);
        if self.robots.len() <= robot {
            self.robots.resize_with(robot + 1, Robot::default);
        }
        let sample = Sample {
            t: (i128::from(t_ns) - i128::from(origin)) as f64 / 1e9,
            ns: t_ns,
            p: position,
        };
        if let Some(w) = self.watch.as_mut() {
            w.pose(robot, t_ns, position);
        }
        self.flow.pose(robot, t_ns, position);
        let prev_ns = self.robots[robot].last_ns();
        let (threshold, pause) = (self.threshold, self.pause_s());
        let seen = self.robots[robot].observe(sample, threshold, pause);
        if !self.take(seen, robot, t_ns, prev_ns) {
            self.widen_extent(position);
        }
        self.since_update += 1;
        if self.since_update >= 256 || (self.interval.is_none() && self.since_update >= 16) {
            self.since_update = 0;
            self.update_threshold();
        }
    }

    /// Widens the extent of the poses to hold `p`.
    fn widen_extent(&mut self, p: [f64; 3]) {
        let e = self.extent.get_or_insert([p[0], p[0], p[1], p[1]]);
        *e = [
            e[0].min(p[0]),
            e[1].max(p[0]),
            e[2].min(p[1]),
            e[3].max(p[1]),
        ];
    }

    /// Records a silence of the whole swarm before a pose at `t_ns`, and
    /// watches where the robots reappear after it.
    fn swarm_pause(&mut self, t_ns: u64) {
        if self.last_ns == 0 && self.first_ns == u64::MAX {
            return;
        }
        let before = self.last_ns;
        if t_ns <= before || (t_ns - before) as f64 / 1e9 <= self.pause_record_s {
            return;
        }
        let record = self.interval_s().map_or(0.3, |i| (4.0 * i).max(0.3));
        self.pause_record_s = self.pause_record_s.max(record);
        self.close_watch();
        // Robots seen within a window before the silence, and their first poses
        // within as long after it.
        let window_ns = (self.pause_s() * 1e9) as u64;
        let positions = self
            .robots
            .iter()
            .map(|r| {
                r.last()
                    .filter(|s| s.ns.saturating_add(window_ns) >= before)
                    .map(|s| s.p)
            })
            .collect();
        let until = t_ns.saturating_add(window_ns);
        self.watch = Some(Watch::new(before, t_ns, until, positions));
    }

    /// Ends the watch of the last silence and keeps it.
    fn close_watch(&mut self) {
        let Some(w) = self.watch.take() else {
            return;
        };
        self.silences.push(w.close());
        if self.silences.len() >= MAX_SILENCES {
            // Keep the longer half.
            self.silences
                .sort_by_key(|p| std::cmp::Reverse(p.after_ns - p.before_ns));
            self.silences.truncate(MAX_SILENCES / 2);
            if let Some(p) = self.silences.last() {
                self.pause_record_s = (p.after_ns - p.before_ns) as f64 / 1e9;
            }
            self.silences.sort_by_key(|p| p.after_ns);
        }
    }

    /// Takes in what a robot's pose told; whether the pose was a jump.
    fn take(&mut self, seen: Observed, robot: usize, t_ns: u64, prev_ns: Option<u64>) -> bool {
        if let Some(t) = seen.onset {
            self.add_onset(t);
        }
        if let Some(hover) = seen.hover {
            self.add_hover(hover);
        }
        if let Some(m) = seen.moved {
            self.move_lengths.add(m.length_m);
            if self.moves.len() < MAX_MOVES {
                self.moves.push((robot, m));
            }
        }
        if let Some(l) = seen.landing
            && self.landings.len() < MAX_LANDINGS
        {
            self.landings.push((robot, l));
        }
        if let Some(m) = seen.settled {
            if self.settled.len() < MAX_MOVES {
                self.settled.push(m);
            } else {
                self.add_onset(m.first_poses);
            }
        }
        let mut jump = false;
        if let Some((step, dt)) = seen.step {
            self.noise.add(step);
            if dt > 0.0 {
                self.intervals.add(dt);
            }
            let step_3d = seen.step_3d.unwrap_or(step);
            if dt > 0.0 && step > self.threshold {
                let speed = step_3d / dt;
                let fast =
                    self.speeds.count() < 200 || self.speed_q99.is_none_or(|q99| speed > 3.0 * q99);
                self.speeds.add(speed);
                jump = step_3d > (10.0 * self.threshold).max(0.02) && fast;
                if jump && self.jumps.len() < MAX_JUMPS {
                    self.jumps.push(Jump {
                        ns: t_ns,
                        prev_ns: prev_ns.unwrap_or(t_ns),
                        robot,
                        speed,
                    });
                }
            }
        }
        jump
    }

    fn add_hover(&mut self, hover: ([f64; 3], f64)) {
        if self.hovers.len() < MAX_HOVERS && hover.1 > 0.0 {
            self.hovers.push(hover);
        }
    }

    /// Merges an onset into the event of the swarm within [`Self::merge_s`], or
    /// starts one.
    fn add_onset(&mut self, t: f64) {
        self.onsets += 1;
        let window = self.merge_s();
        let at = self.events.partition_point(|e| e.centre() < t);
        let nearest = [at.checked_sub(1), Some(at)]
            .into_iter()
            .flatten()
            .filter(|&k| k < self.events.len())
            .min_by(|&a, &b| {
                let da = (self.events[a].centre() - t).abs();
                let db = (self.events[b].centre() - t).abs();
                da.total_cmp(&db)
            })
            .filter(|&k| (self.events[k].centre() - t).abs() <= window);
        match nearest {
            Some(k) => {
                let e = &mut self.events[k];
                e.sum += t;
                e.n = e.n.saturating_add(1);
                if e.times.len() < MAX_ONSETS_PER_EVENT {
                    e.times.push(t);
                }
            }
            None if self.events.len() < MAX_EVENTS => self.events.insert(
                at,
                Event {
                    sum: t,
                    n: 1,
                    times: vec![t],
                },
            ),
            None => {}
        }
    }

    /// The median interval, the speeds' 99th percentile and the move threshold
    /// from the poses seen so far.
    fn update_threshold(&mut self) {
        self.interval = (self.intervals.count() >= 8)
            .then(|| self.intervals.quantile(0.5))
            .flatten()
            .filter(|&v| v > 0.0);
        self.speed_q99 = self.speeds.quantile(0.99);
        if self.noise.count() < 64 {
            return;
        }
        if let Some(q25) = self.noise.quantile(0.25) {
            self.threshold = (NOISE_SIGMAS * q25 / Q25_PER_SIGMA).max(THRESHOLD_FLOOR_M);
        }
    }
}

#[cfg(test)]
mod tests;
