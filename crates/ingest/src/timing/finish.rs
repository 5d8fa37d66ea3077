//! The end of the stream: the episodes (markers, or silences and resets), the
//! grid of goals fitted to the move events, and what the hovers tell.

use super::between::{Split, Transition, transitions};
use super::fit::{Grid, base_period, common_steps, fit_grid, phase};
use super::lattice::{Lattice, infer_lattice};
use super::shape::{max_rms_m, swarm_profile};
use super::{InferredTiming, Jump, Span, TimingEstimator};

/// Events kept on the grid needed for an inference, at least...
const MIN_KEPT_EVENTS: usize = 4;
/// ...and at least this share of all events.
const MIN_KEPT_SHARE: f64 = 0.5;
/// A reset is a jump this many times faster than the 99th percentile of moves.
const JUMP_SPEED_FACTOR: f64 = 4.0;
/// After a silence of at most a period a robot counts as displaced beyond this
/// many typical moves (it may have made one move unseen)...
const DISPLACED_MOVES: f64 = 1.5;
/// ...and after a longer one beyond this many (it left its cell).
const DISPLACED_MOVES_LONG: f64 = 0.5;
/// Without any move seen, a robot counts as displaced beyond this, metres.
const DISPLACED_FALLBACK_M: f64 = 0.1;
/// Move lengths needed for their median to stand for a typical move.
const MIN_MOVE_LENGTHS: u64 = 3;

/// What a stream of poses told about its timing, its episodes and its hovers.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingEstimate {
    /// The control period, phase and steps, when enough moves told them.
    pub inferred: Option<InferredTiming>,
    /// Whether episodes came from `/arena/episode` markers.
    pub used_markers: bool,
    /// Episodes: marked, or split at silences and resets (at least 1 with poses).
    pub episodes: usize,
    /// Without markers: the start of every episode after the first, ns (a
    /// silence of the whole swarm after which the robots reappeared elsewhere,
    /// a reset, a flight to the next starts or a landing).
    pub boundaries_ns: Vec<u64>,
    /// What ended the episode before each of [`Self::boundaries_ns`].
    pub splits: Vec<Split>,
    /// Without markers, where the first episode starts when that is not the
    /// first pose (the robots took off and flew to the first run's starts
    /// first), ns.
    pub first_start_ns: Option<u64>,
    /// The move threshold the noise of the poses called for, metres.
    pub move_threshold_m: f64,
    /// Poses per second of a robot (the median interval), when known.
    pub pose_rate_hz: Option<f64>,
    /// Where robots hovered: mean position (x, y, z) and seconds.
    pub hovers: Vec<([f64; 3], f64)>,
    /// Per episode: seconds from its start to its last pose.
    durations_s: Vec<f64>,
    /// Per episode: when the swarm's move events came, seconds from its
    /// start (the moves of flights and landings between runs left out).
    pub episode_events_s: Vec<Vec<f64>>,
    /// The same move events, ns, sorted.
    pub events_ns: Vec<u64>,
    /// Moves seen (onsets), whether or not a grid of goals explained them.
    pub moves: usize,
    /// Min x, max x, min y, max y of every pose but those of a jump, metres.
    extent: Option<[f64; 4]>,
    /// Robots times the episodes' seconds: how long robots were recorded.
    robot_seconds: f64,
    /// The robots' speeds and spacings, when any were measured.
    pub flow: Option<super::FlowSummary>,
}

/// A swarm whose robots hover less than this share of the time recorded does
/// not move cell to cell.
pub const MIN_HOVER_SHARE: f64 = 0.1;

/// What a swarm that does not hover between moves means for swarmtwin.
pub const CONTINUOUS: &str = "they do not hover between moves, as a flock or a formation flying in continuous space does, and swarmtwin learns swarms on a grid of cells";

impl TimingEstimate {
    /// Control steps per episode with this period and phase: the most common
    /// over the episodes; `None` when the episodes could not be told apart.
    pub fn steps_for(&self, period_s: f64, phase_s: f64) -> Option<u32> {
        if !self.used_markers && self.boundaries_ns.is_empty() {
            return None;
        }
        common_steps(&self.durations_s, period_s, phase_s)
    }

    /// The median of the episodes' seconds from their start to their last pose.
    pub fn median_duration_s(&self) -> Option<f64> {
        let mut sorted = self.durations_s.clone();
        sorted.sort_by(f64::total_cmp);
        (!sorted.is_empty()).then(|| swarm_sim::stats::percentile(&sorted, 0.5))
    }

    /// The robots' median height while hovering (weighted by time).
    pub fn hover_height_m(&self) -> Option<f64> {
        let mut zs: Vec<(f64, f64)> = self.hovers.iter().map(|(p, w)| (p[2], *w)).collect();
        zs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total: f64 = zs.iter().map(|z| z.1).sum();
        let mut below = 0.0;
        zs.iter().find_map(|&(z, w)| {
            below += w;
            (below >= 0.5 * total).then_some(z)
        })
    }

    /// Min x, max x, min y, max y of where the robots were, metres: every
    /// pose (each episode's first ones, hovers and moves) but those of a jump
    /// far faster than any move (a glitch or a reset's first pose), and every
    /// hover position; zeros without any.
    pub fn extent_m(&self) -> [f64; 4] {
        let hovers = self.hovers.iter().map(|(p, _)| [p[0], p[0], p[1], p[1]]);
        self.extent
            .into_iter()
            .chain(hovers)
            .reduce(|e, p| {
                [
                    e[0].min(p[0]),
                    e[1].max(p[1]),
                    e[2].min(p[2]),
                    e[3].max(p[3]),
                ]
            })
            .unwrap_or([0.0; 4])
    }

    /// The share of the time recorded (robots times episode seconds) that the
    /// robots spent hovering; `None` without poses.
    pub fn hover_share(&self) -> Option<f64> {
        let hovered: f64 = self.hovers.iter().map(|h| h.1).sum();
        (self.robot_seconds > 0.0).then(|| (hovered / self.robot_seconds).min(1.0))
    }

    /// The grid of cells the robots hovered on (its cell size from the
    /// hovers, its width and height covering [`Self::extent_m`]), or why none
    /// was found.
    pub fn lattice(&self) -> Result<Lattice, String> {
        if let Some(share) = self.hover_share().filter(|&s| s < MIN_HOVER_SHARE) {
            return Err(format!(
                "the robots hovered {:.1}% of the time recorded: {CONTINUOUS}",
                100.0 * share
            ));
        }
        infer_lattice(&self.hovers).map(|l| l.covering(self.extent_m()))
    }
}

/// An episode boundary: the next episode's first pose, the last pose before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Boundary {
    start_ns: u64,
    last_before_ns: u64,
    split: Split,
    /// After a flight or a landing: the next episode's start is where the
    /// robots had settled, to be set from its grid.
    settled: bool,
}

impl TimingEstimator {
    /// Seconds from the origin.
    fn secs(&self, ns: u64) -> f64 {
        let origin = self.origin_ns.unwrap_or(0);
        (i128::from(ns) - i128::from(origin)) as f64 / 1e9
    }

    /// Nanoseconds of `secs` seconds from the origin.
    fn ns_at(&self, secs: f64) -> u64 {
        let origin = self.origin_ns.unwrap_or(0) as f64;
        (origin + secs * 1e9).round().max(0.0) as u64
    }

    /// Ends the stream and fits the grid. `fallback_period_s` stands for the
    /// period where too few moves tell it (the scenario's, if any): in telling
    /// long silences from short ones, and poses before the first marker from
    /// an episode of their own.
    pub fn finish(mut self, fallback_period_s: Option<f64>) -> TimingEstimate {
        self.close_watch();
        self.update_threshold();
        let threshold = self.threshold;
        for k in 0..self.robots.len() {
            let seen = self.robots[k].finish(threshold);
            if let Some(t) = seen.onset {
                self.add_onset(t);
            }
            if let Some(hover) = seen.hover {
                self.add_hover(hover);
            }
            if let Some(l) = seen.landing {
                self.landings.push((k, l));
            }
        }
        // Every settled move's onset, by the profile that fits the swarm's
        // moves best.
        let fits: Vec<_> = self.settled.iter().filter_map(|m| m.fit).collect();
        let max_rms = max_rms_m(threshold);
        let profile = swarm_profile(&fits, max_rms);
        for m in std::mem::take(&mut self.settled) {
            self.add_onset(m.onset(profile, max_rms));
        }
        let mut events: Vec<f64> = self.events.iter().map(|e| median(&e.times)).collect();
        events.sort_by(f64::total_cmp);
        let used_markers = self.markers > 0;
        let min_period = (3.0 * self.merge_s()).max(0.5);
        let marked_starts: Vec<f64> = self.spans.iter().map(|s| self.secs(s.start_ns)).collect();
        let gaps_of = |events: &[f64]| -> Vec<f64> {
            events
                .windows(2)
                .filter(|w| {
                    !used_markers
                        || segment_of(&marked_starts, w[0]) == segment_of(&marked_starts, w[1])
                })
                .map(|w| w[1] - w[0])
                .collect()
        };
        let mut base = base_period(&gaps_of(&events), min_period);
        let transitions = if used_markers {
            Vec::new()
        } else {
            let join_s = base.or(fallback_period_s).map_or(2.0, |p| p.max(2.0));
            transitions(
                &self.moves,
                &self.landings,
                self.move_length_m(),
                self.robots.len(),
                join_s,
            )
        };
        if !transitions.is_empty() {
            // The moves of a flight between runs are on no grid of goals.
            let merge = self.merge_s();
            events.retain(|&t| {
                !transitions
                    .iter()
                    .any(|tr| t >= tr.depart - merge && tr.arrive.is_none_or(|a| t <= a + merge))
            });
            base = base_period(&gaps_of(&events), min_period).or(base);
        }
        let mut spans = if used_markers {
            self.marked_spans(base.or(fallback_period_s))
        } else {
            self.split_spans(base.or(fallback_period_s), &transitions, &events)
        };
        let starts: Vec<f64> = spans.iter().map(|s| self.secs(s.start_ns)).collect();
        let fitted = base.and_then(|base| {
            let tagged: Vec<(f64, usize)> = events
                .iter()
                .map(|&t| (t, segment_of(&starts, t)))
                .collect();
            let grid = fit_grid(&tagged, starts.len(), base);
            let kept = grid.kept_total();
            if kept < MIN_KEPT_EVENTS || (kept as f64) < MIN_KEPT_SHARE * events.len() as f64 {
                return None;
            }
            let phase_s = self.episode_phase(&grid, &spans, &starts)?;
            Some((grid, phase_s))
        });
        if let Some((grid, phase_s)) = &fitted {
            self.align_settled(&mut spans, grid, *phase_s);
        }
        let aligned: Vec<f64> = spans.iter().map(|s| self.secs(s.start_ns)).collect();
        let mut episode_events_s = vec![Vec::new(); spans.len()];
        for &t in &events {
            let k = segment_of(&aligned, t);
            if let (Some(list), Some(&start)) = (episode_events_s.get_mut(k), aligned.get(k)) {
                list.push(t - start);
            }
        }
        let durations_s: Vec<f64> = spans
            .iter()
            .filter_map(|s| s.last_ns.map(|l| l.saturating_sub(s.start_ns) as f64 / 1e9))
            .collect();
        let (boundaries_ns, splits) = if used_markers {
            (Vec::new(), Vec::new())
        } else {
            spans
                .iter()
                .skip(1)
                .map(|s| (s.start_ns, s.split.unwrap_or(Split::Silence)))
                .unzip()
        };
        let first_start_ns = spans
            .first()
            .filter(|s| !used_markers && s.start_ns != self.first_ns)
            .map(|s| s.start_ns);
        let mut estimate = TimingEstimate {
            inferred: None,
            used_markers,
            episodes: spans.len(),
            boundaries_ns,
            splits,
            first_start_ns,
            move_threshold_m: threshold,
            pose_rate_hz: self.interval_s().map(|i| 1.0 / i),
            hovers: std::mem::take(&mut self.hovers),
            robot_seconds: durations_s.iter().sum::<f64>() * self.robots.len() as f64,
            durations_s,
            episode_events_s,
            events_ns: events.iter().map(|&t| self.ns_at(t)).collect(),
            moves: self.onsets,
            extent: self.extent,
            flow: self.flow.summary(),
        };
        if let Some((grid, phase_s)) = fitted {
            estimate.inferred = Some(InferredTiming {
                control_period_s: grid.period,
                phase_s,
                steps: estimate.steps_for(grid.period, phase_s),
                moves: self.onsets,
                events: events.len(),
                explained: grid.kept_total(),
                residual_s: grid.residual_s,
            });
        }
        estimate
    }

    /// The phase: from the episodes whose start the poses tell (the first
    /// pose, a marker, the end of a silence or a reset); where every episode
    /// began after a flight or a landing, from when the robots had settled
    /// at their starts.
    fn episode_phase(&self, grid: &Grid, spans: &[Span], starts: &[f64]) -> Option<f64> {
        let told: Vec<f64> = spans
            .iter()
            .zip(starts)
            .map(|(s, &t)| if s.settled_ns.is_some() { f64::NAN } else { t })
            .collect();
        phase(grid, &told).or_else(|| {
            let settled: Vec<f64> = spans
                .iter()
                .map(|s| s.settled_ns.map_or(f64::NAN, |ns| self.secs(ns)))
                .collect();
            phase(grid, &settled)
        })
    }

    /// Starts every episode that followed a flight or a landing `phase_s`
    /// before its first goal: the first of its grid no earlier than a quarter
    /// period before the robots had settled at their starts.
    fn align_settled(&self, spans: &mut [Span], grid: &Grid, phase_s: f64) {
        let c = grid.period;
        for (span, offset) in spans.iter_mut().zip(&grid.offsets) {
            let (Some(settled), Some(offset)) = (span.settled_ns, offset) else {
                continue;
            };
            let n = ((self.secs(settled) - offset) / c - 0.25).ceil();
            span.start_ns = self.ns_at(offset + n * c - phase_s);
        }
    }

    /// The marked episodes; poses before the first marker spanning less than
    /// a period are the start of the first marked episode.
    fn marked_spans(&self, period: Option<f64>) -> Vec<Span> {
        let mut spans = self.spans.clone();
        if spans.len() >= 2 && !spans[0].marked {
            let first = spans[0];
            let span_s = first
                .last_ns
                .map_or(0.0, |l| l.saturating_sub(first.start_ns) as f64 / 1e9);
            if period.is_some_and(|p| span_s < p) {
                spans[1].start_ns = first.start_ns;
                spans[1].last_ns = spans[1].last_ns.max(first.last_ns);
                spans.remove(0);
            }
        }
        spans
    }

    /// The typical distance of one move (from hover to hover), once a few
    /// were seen, metres.
    fn move_length_m(&self) -> Option<f64> {
        (self.move_lengths.count() >= MIN_MOVE_LENGTHS)
            .then(|| self.move_lengths.quantile(0.5))
            .flatten()
            .filter(|&d| d > 0.0)
    }

    /// How far a robot must reappear from where it was after a silence of
    /// `seconds` to count as displaced: one and a half typical moves after
    /// a silence of at most a `period` (or of unknown period), half a move
    /// after a longer one; never within ten move thresholds or 2 cm.
    fn displaced_beyond_m(&self, seconds: f64, period: Option<f64>) -> f64 {
        let moves = if period.is_none_or(|p| seconds <= p) {
            DISPLACED_MOVES
        } else {
            DISPLACED_MOVES_LONG
        };
        let reach = self
            .move_length_m()
            .map_or(DISPLACED_FALLBACK_M, |d| moves * d);
        reach.max(10.0 * self.threshold).max(0.02)
    }

    /// Silences that end an episode: longer than a few pose intervals
    /// ([`Self::pause_s`]), after which at least two robots (and half the
    /// swarm) reappeared displaced ([`Self::displaced_beyond_m`]); one after
    /// which the robots are where they were is a dropout. With no robot to
    /// compare, a silence longer than `period` ends one.
    fn silence_boundaries(&self, period: Option<f64>) -> impl Iterator<Item = Boundary> + '_ {
        let shortest = self.pause_s();
        self.silences
            .iter()
            .filter(move |s| s.seconds() > shortest)
            .filter(move |s| match s.displaced_m {
                Some(d) => d > self.displaced_beyond_m(s.seconds(), period),
                None => period.is_some_and(|p| s.seconds() > p),
            })
            .map(|s| Boundary {
                start_ns: s.after_ns,
                last_before_ns: s.before_ns,
                split: Split::Silence,
                settled: false,
            })
    }

    /// Episodes without markers: split at silences after which the swarm is
    /// elsewhere, at resets, and at flights and landings between runs. A
    /// stretch before a flight or a landing in which no move `events` fell
    /// (a take-off and a flight to the first run's starts) is no episode.
    fn split_spans(
        &self,
        period: Option<f64>,
        between: &[Transition],
        events: &[f64],
    ) -> Vec<Span> {
        if self.first_ns > self.last_ns {
            return Vec::new();
        }
        let mut boundaries: Vec<Boundary> = self.silence_boundaries(period).collect();
        boundaries.extend(self.resets());
        let mut last_ns = self.last_ns;
        for t in between {
            match t.arrive {
                Some(arrive) => boundaries.push(Boundary {
                    start_ns: self.ns_at(arrive),
                    last_before_ns: self.ns_at(t.depart),
                    split: t.kind,
                    settled: true,
                }),
                // Landed for good: the recording's last episode ends there.
                None => last_ns = last_ns.min(self.ns_at(t.depart)),
            }
        }
        boundaries.sort_by_key(|b| b.start_ns);
        let min_gap_ns = (period.unwrap_or(1.0) * 1e9) as u64;
        let mut kept: Vec<Boundary> = Vec::new();
        for b in boundaries {
            match kept.last() {
                Some(k) if b.start_ns < k.start_ns.saturating_add(min_gap_ns) => {}
                _ if b.start_ns <= self.first_ns || b.start_ns > last_ns => {}
                _ => kept.push(b),
            }
        }
        let mut spans: Vec<Span> = Vec::with_capacity(kept.len() + 1);
        let mut open = Span {
            start_ns: self.first_ns,
            last_ns: None,
            marked: false,
            split: None,
            settled_ns: None,
        };
        for b in &kept {
            let (from, until) = (self.secs(open.start_ns), self.secs(b.last_before_ns));
            let idle = b.settled && !events.iter().any(|&t| t >= from && t <= until);
            if !idle {
                open.last_ns = Some(b.last_before_ns.max(open.start_ns));
                spans.push(open);
            }
            open = Span {
                start_ns: b.start_ns,
                last_ns: None,
                marked: false,
                split: if spans.is_empty() {
                    None
                } else {
                    Some(b.split)
                },
                settled_ns: b.settled.then_some(b.start_ns),
            };
        }
        open.last_ns = Some(last_ns.max(open.start_ns));
        spans.push(open);
        spans
    }

    /// Resets: several robots jumping within a few poses of each other, far
    /// faster than the swarm ever moves.
    fn resets(&self) -> Vec<Boundary> {
        let Some(q99) = self.speeds.quantile(0.99) else {
            return Vec::new();
        };
        let mut jumps: Vec<Jump> = self
            .jumps
            .iter()
            .copied()
            .filter(|j| j.speed > JUMP_SPEED_FACTOR * q99)
            .collect();
        jumps.sort_by_key(|j| j.ns);
        let robots = self.robots.len();
        let need = robots
            .min(2)
            .max((0.3 * robots as f64).ceil() as usize)
            .max(1);
        let window_ns = (2.5 * self.interval_s().unwrap_or(0.05) * 1e9) as u64;
        let mut out = Vec::new();
        let mut k = 0;
        while k < jumps.len() {
            let first = jumps[k];
            let mut members: Vec<Jump> = vec![first];
            let mut j = k + 1;
            while j < jumps.len() && jumps[j].ns <= first.ns.saturating_add(window_ns) {
                members.push(jumps[j]);
                j += 1;
            }
            let mut who: Vec<usize> = members.iter().map(|m| m.robot).collect();
            who.sort_unstable();
            who.dedup();
            if who.len() >= need {
                out.push(Boundary {
                    start_ns: first.ns,
                    last_before_ns: members.iter().map(|m| m.prev_ns).max().unwrap_or(first.ns),
                    split: Split::Reset,
                    settled: false,
                });
            }
            k = j;
        }
        out
    }
}

/// The segment `t` falls into: the last start at or before it (0 before all).
fn segment_of(starts: &[f64], t: f64) -> usize {
    starts.partition_point(|&s| s <= t).saturating_sub(1)
}

/// The median of `values` (0 when empty).
fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}
