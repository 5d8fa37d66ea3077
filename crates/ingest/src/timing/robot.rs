//! One robot's poses as a stream of hovers and moves: a robot hovers while its
//! poses stay within the move threshold of its hover position, and a move
//! begins when two poses in a row lie beyond it. A move that settles in a new
//! hover is kept (decimated) until half a second into that hover and fitted
//! whole (`shape`); its onset is chosen once the swarm's profile is known.
//! Other moves take their onset from their first poses (`onset`). A robot whose height
//! falls below 30% of its hover height and rises again has landed between
//! runs.

use super::THRESHOLD_FLOOR_M;
use super::ends::{HoverStart, MoveTrack};
use super::onset::{
    WINDOW_MAX_S, WINDOW_MAX_SAMPLES, WINDOW_S, WINDOW_THRESHOLDS, Window, onset_time,
};
use super::shape::{MoveFit, fit_move};

/// One pose: seconds from the estimator's origin, its nanoseconds, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Sample {
    /// Seconds from the estimator's origin.
    pub t: f64,
    /// The pose's time, ns.
    pub ns: u64,
    /// Position, metres.
    pub p: [f64; 3],
}

/// What one pose told the estimator.
#[derive(Debug, Default)]
pub(super) struct Observed {
    /// A move's onset (seconds from the origin), once refined.
    pub onset: Option<f64>,
    /// A hover that ended: its mean position and how long it lasted (s).
    pub hover: Option<([f64; 3], f64)>,
    /// Distance from the previous pose (xy) and the seconds between them,
    /// when both belong to one stretch of poses (no pause between them).
    pub step: Option<(f64, f64)>,
    /// Distance from the previous pose (xyz), when one stretch.
    pub step_3d: Option<f64>,
    /// A move that ended in a hover.
    pub moved: Option<Moved>,
    /// A landing that ended (the robot is up again), or, at the end of the
    /// stream, one that never did.
    pub landing: Option<Landing>,
    /// A move that settled, whose onset is chosen once the swarm's motion
    /// profile is known (instead of [`Self::onset`]).
    pub settled: Option<SettledMove>,
}

/// A move that settled at a new hover, and what tells its onset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SettledMove {
    /// The onset from the move's first poses.
    pub first_poses: f64,
    /// How the motion profiles fit the whole move.
    pub fit: Option<MoveFit>,
    /// The onset lies between these (the start of the hover it left, its
    /// first moving pose), seconds.
    pub bounds: (f64, f64),
}

impl SettledMove {
    /// Its onset with the swarm's `profile`, or from its first poses where
    /// that profile does not fit it within `max_rms_m`.
    pub(super) fn onset(&self, profile: usize, max_rms_m: f64) -> f64 {
        self.fit
            .and_then(|f| f.onset(profile, max_rms_m))
            .map_or(self.first_poses, |t| t.clamp(self.bounds.0, self.bounds.1))
    }
}

/// A move from one hover to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Moved {
    /// The distance (xy) from the hover it left to the new one, metres.
    pub length_m: f64,
    /// When the robot left its hover, seconds from the estimator's origin.
    pub left: f64,
    /// When it settled into the new one.
    pub arrived: f64,
}

/// A stretch on the ground between two flights at hover height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Landing {
    /// The robot's last pose at hover height before it, seconds from the
    /// estimator's origin.
    pub down: f64,
    /// Its first pose back at hover height; `None` for a robot that landed
    /// and never took off again.
    pub up: Option<f64>,
}

/// A settled move's fit waits this long into the new hover, s, at least...
const HOVER_TAIL_S: f64 = 0.5;
/// ...and this share of the move's time until it settled: a slow profile
/// (a go_to of 5 s) creeps on for a second and more within the move threshold
/// of its end, and a fit without that tail cannot tell its shape. The hover
/// position it ended at is the mean of the tail's second half (the mean of
/// the first poses of a hover lies short of it by the last of the approach).
const HOVER_TAIL_SHARE: f64 = 0.75;
/// How long a robot must stay put before it counts as hovering again, s...
const SETTLE_S: f64 = 0.25;
/// ...with its poses' line drifting less than this many move thresholds over
/// that time (at 0.1 m/s under 5 mm of noise a robot stays within the
/// threshold, six noise widths, of one place for 0.3 s while it flies)...
const SETTLE_DRIFT: f64 = 0.25;
/// ...or, over few poses, less than the noise makes a hovering robot's line
/// drift over n poses (`sqrt(12 / n)` noise widths, a noise width a sixth of
/// the threshold): this many thresholds over `sqrt(n)`.
const SETTLE_NOISE_DRIFT: f64 = 3.464_101_615_137_754_6 / 6.0;
/// Time constant of the hover position's running mean, s.
const ANCHOR_TAU_S: f64 = 1.0;
/// A robot is on the ground below this share of its hover height...
const GROUND_SHARE: f64 = 0.3;
/// ...and at hover height above this share of it.
const AIRBORNE_SHARE: f64 = 0.8;
/// A robot that never hovered this high (m) is a ground robot: it never lands.
const MIN_FLIGHT_M: f64 = 0.15;

/// A candidate hover while moving: poses near where it began, with the sums
/// of a least-squares line through them (time from `since`).
#[derive(Debug, Clone, Copy)]
struct Settle {
    first: [f64; 3],
    since: f64,
    sum: [f64; 3],
    n: u32,
    /// Sums of t, t^2 and t * x, t * y.
    sum_t: f64,
    sum_tt: f64,
    sum_tp: [f64; 2],
}

impl Settle {
    fn new(s: Sample) -> Self {
        Self {
            first: s.p,
            since: s.t,
            sum: s.p,
            n: 1,
            sum_t: 0.0,
            sum_tt: 0.0,
            sum_tp: [0.0; 2],
        }
    }

    fn add(&mut self, s: Sample) {
        let t = s.t - self.since;
        self.n += 1;
        for (a, v) in self.sum.iter_mut().zip(s.p) {
            *a += v;
        }
        self.sum_t += t;
        self.sum_tt += t * t;
        self.sum_tp[0] += t * s.p[0];
        self.sum_tp[1] += t * s.p[1];
    }

    /// How far the least-squares line through the poses moves over their
    /// span (xy), metres: a robot still flying slowly drifts, one that
    /// hovers does not beyond what the noise makes.
    fn drift(&self, until: f64) -> f64 {
        let n = f64::from(self.n);
        let var_t = self.sum_tt - self.sum_t * self.sum_t / n;
        if var_t <= 0.0 {
            return 0.0;
        }
        let slope = |k: usize| (self.sum_tp[k] - self.sum_t * self.sum[k] / n) / var_t;
        (until - self.since) * slope(0).hypot(slope(1))
    }
}

/// One robot's state.
#[derive(Debug, Clone, Default)]
pub(super) struct Robot {
    /// Where the next move begins from: the hover's poses before a slow
    /// start crept away.
    start: HoverStart,
    last: Option<Sample>,
    still: bool,
    anchor: [f64; 3],
    anchor_n: u32,
    hover_since: f64,
    last_still: f64,
    suspect: Option<Sample>,
    window: Option<Window>,
    settle: Option<Settle>,
    /// The position of the hover the robot's move left, and when it left.
    left: Option<([f64; 3], f64)>,
    /// The highest the robot's hover position (a running mean) ever was, m.
    high_z: f64,
    /// The robot's last pose at hover height, seconds.
    last_high: Option<f64>,
    /// On the ground since its last pose at hover height (seconds).
    landed: Option<f64>,
    /// The move under way, for its whole-move onset.
    track: Option<MoveTrack>,
    /// The move that just settled, to be handed out.
    settled_move: Option<SettledMove>,
    /// A move that settled, when it settled and until when its track takes
    /// in the new hover's poses, seconds.
    pending: Option<(MoveTrack, f64, f64)>,
}

fn dist_xy(a: [f64; 3], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn dist_3d(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Robot {
    /// The time of the robot's last pose, ns.
    pub(super) fn last_ns(&self) -> Option<u64> {
        self.last.map(|s| s.ns)
    }

    /// The robot's last pose.
    pub(super) fn last(&self) -> Option<Sample> {
        self.last
    }

    /// Reads one pose. `threshold` is the move threshold (m), `pause_s` the
    /// gap after which poses start a new stretch. Poses older than the robot's
    /// last are ignored.
    pub(super) fn observe(&mut self, s: Sample, threshold: f64, pause_s: f64) -> Observed {
        let mut out = Observed::default();
        let Some(last) = self.last else {
            self.start_hover(s);
            return out;
        };
        if s.t < last.t {
            return out;
        }
        out.landing = self.altitude(s);
        if s.t - last.t > pause_s {
            out.settled = self.fit_pending(threshold);
            out.onset = self.close_move(threshold);
            out.hover = self.end_hover(last.t);
            self.settle = None;
            self.suspect = None;
            self.start_hover(s);
            return out;
        }
        out.step = Some((dist_xy(s.p, [last.p[0], last.p[1]]), s.t - last.t));
        out.step_3d = Some(dist_3d(s.p, last.p));
        self.last = Some(s);
        if !self.still
            && let Some(track) = self.track.as_mut()
        {
            track.push(s.t, s.p);
        }
        if let Some(w) = self.window.as_mut() {
            let d = dist_xy(s.p, w.anchor);
            w.samples.push((s.t, d));
            let (first, d1) = w.samples[0];
            let long = s.t - first;
            if (long >= WINDOW_S && d - d1 >= 2.0 * threshold)
                || long >= WINDOW_MAX_S
                || w.samples.len() >= WINDOW_MAX_SAMPLES
                || d >= WINDOW_THRESHOLDS * threshold
            {
                let onset = self.close_window(threshold);
                match self.track.as_mut() {
                    Some(track) => track.first_poses = Some(onset),
                    None => out.onset = onset,
                }
            }
        }
        if self.still
            && dist_xy(s.p, [self.anchor[0], self.anchor[1]]) <= threshold
            && let Some((track, _, until)) = self.pending.as_mut()
        {
            track.push(s.t, s.p);
            if s.t >= *until {
                self.settled_move = self.fit_pending(threshold);
            }
        }
        if self.still {
            if let Some(hover) = self.still_pose(s, threshold) {
                out.hover = Some(hover);
            }
        } else {
            out.moved = self.moving_pose(s, threshold);
        }
        out.settled = self.settled_move.take();
        out
    }

    /// Ends the robot's stream: the move being refined, the open hover and a
    /// landing it never rose from.
    pub(super) fn finish(&mut self, threshold: f64) -> Observed {
        let mut out = Observed {
            onset: self.close_move(threshold),
            landing: self.landed.take().map(|down| Landing { down, up: None }),
            settled: self.fit_pending(threshold),
            ..Observed::default()
        };
        if let Some(last) = self.last {
            out.hover = self.end_hover(last.t);
        }
        out
    }

    /// Follows the robot's height: a landing begins when it drops below
    /// [`GROUND_SHARE`] of its hover height and ends when it is back above
    /// [`AIRBORNE_SHARE`] of it.
    fn altitude(&mut self, s: Sample) -> Option<Landing> {
        if self.high_z < MIN_FLIGHT_M {
            return None;
        }
        let z = s.p[2];
        if z >= AIRBORNE_SHARE * self.high_z {
            self.last_high = Some(s.t);
            return self.landed.take().map(|down| Landing {
                down,
                up: Some(s.t),
            });
        }
        if z < GROUND_SHARE * self.high_z && self.landed.is_none() {
            self.landed = Some(self.last_high.unwrap_or(s.t));
        }
        None
    }

    fn start_hover(&mut self, s: Sample) {
        self.start = HoverStart::default();
        self.last = Some(s);
        self.still = true;
        self.anchor = s.p;
        self.anchor_n = 1;
        self.hover_since = s.t;
        self.last_still = s.t;
        self.suspect = None;
        self.left = None;
    }

    /// The hover that ends at `t`, if the robot was hovering.
    fn end_hover(&mut self, t: f64) -> Option<([f64; 3], f64)> {
        let was = std::mem::replace(&mut self.still, false);
        was.then_some((self.anchor, (t - self.hover_since).max(0.0)))
    }

    /// A pose while hovering: the hover goes on, or (on the second pose in a
    /// row beyond the threshold) a move begins and the hover ends.
    fn still_pose(&mut self, s: Sample, threshold: f64) -> Option<([f64; 3], f64)> {
        let anchor = [self.anchor[0], self.anchor[1]];
        let d = dist_xy(s.p, anchor);
        if d <= threshold {
            self.suspect = None;
            self.start.keep(s.t, [s.p[0], s.p[1]]);
            self.anchor_n = self.anchor_n.saturating_add(1);
            let dt = (s.t - self.last_still).max(0.0);
            let alpha = (1.0 / f64::from(self.anchor_n)).max(1.0 - (-dt / ANCHOR_TAU_S).exp());
            for (a, v) in self.anchor.iter_mut().zip(s.p) {
                *a += alpha * (v - *a);
            }
            if self.anchor_n >= 8 {
                self.high_z = self.high_z.max(self.anchor[2]);
            }
            self.last_still = s.t;
            return None;
        }
        let Some(first) = self.suspect.take() else {
            self.suspect = Some(s);
            return None;
        };
        // Leaving before the fit's tail was full: the last half of the hover
        // may hold the next move's slow start.
        if let Some((track, settled, until)) = self.pending.as_mut() {
            let cut = 0.5 * (*settled + first.t);
            if cut < *until {
                track.samples.retain(|p| p.0 <= cut);
                *until = cut;
            }
        }
        self.settled_move = self.fit_pending(threshold);
        self.window = Some(Window {
            anchor,
            last_still: self.last_still,
            hover_since: self.hover_since,
            samples: vec![(first.t, dist_xy(first.p, anchor)), (s.t, d)],
        });
        let from = self.start.departure().unwrap_or(anchor);
        self.start = HoverStart::default();
        let mut track = MoveTrack::new(from, self.hover_since);
        track.push(first.t, first.p);
        track.push(s.t, s.p);
        self.track = Some(track);
        let hover = self.end_hover(self.last_still);
        self.settle = None;
        self.left = Some((self.anchor, self.last_still));
        self.moving_pose(s, threshold);
        hover
    }

    /// A pose while moving: the robot settles into a hover once its poses stay
    /// within the threshold of one place for [`SETTLE_S`] without drifting
    /// ([`SETTLE_DRIFT`]; a candidate that still drifts after twice that
    /// begins again); then the move from the hover it left, if known.
    fn moving_pose(&mut self, s: Sample, threshold: f64) -> Option<Moved> {
        match self.settle {
            Some(mut c) if dist_xy(s.p, [c.first[0], c.first[1]]) <= threshold => {
                c.add(s);
                self.settle = Some(c);
                // A threshold at its floor (the noise not known yet, or far
                // below it) leaves a flying robot's poses within it too
                // briefly to need the test.
                let allowed = SETTLE_DRIFT.max(SETTLE_NOISE_DRIFT / f64::from(c.n).sqrt());
                let drifting = threshold > THRESHOLD_FLOOR_M && c.drift(s.t) > allowed * threshold;
                if drifting && s.t - c.since >= 2.0 * SETTLE_S {
                    // The slow end of an approach: begin again from here.
                    self.settle = Some(Settle::new(s));
                } else if c.n >= 2
                    && s.t - c.since >= SETTLE_S
                    && !drifting
                    && self.window.is_none()
                {
                    let n = f64::from(c.n);
                    self.settle = None;
                    self.still = true;
                    self.anchor = c.sum.map(|v| v / n);
                    self.anchor_n = c.n;
                    self.start = HoverStart::default();
                    self.hover_since = c.since;
                    self.last_still = s.t;
                    if let Some(track) = self.track.take() {
                        let began = track.samples.first().map_or(s.t, |p| p.0);
                        let tail = HOVER_TAIL_S.max(HOVER_TAIL_SHARE * (s.t - began));
                        self.pending = Some((track, s.t, s.t + tail));
                    }
                    let (from, left) = self.left.take()?;
                    return Some(Moved {
                        length_m: dist_xy(self.anchor, [from[0], from[1]]),
                        left,
                        arrived: c.since,
                    });
                }
            }
            _ => self.settle = Some(Settle::new(s)),
        }
        None
    }

    /// The move that settled at the robot's hover: its onset from its first
    /// poses and the profiles' fits of the whole move, ending at the hover's
    /// position now.
    fn fit_pending(&mut self, threshold: f64) -> Option<SettledMove> {
        let (track, settled, until) = self.pending.take()?;
        let first = match track.first_poses {
            Some(onset) => onset?,
            None => onset_time(self.window.as_ref()?, threshold)?,
        };
        let to = track
            .end_after(0.5 * (settled + until))
            .unwrap_or([self.anchor[0], self.anchor[1]]);
        let first_sample = track.samples.first().map_or(first, |s| s.0);
        Some(SettledMove {
            first_poses: first,
            fit: fit_move(&track.samples, track.from, to, threshold),
            bounds: (track.earliest.min(first), first_sample.max(first)),
        })
    }

    /// Ends a move that never settled (a pause, or the end of the stream):
    /// its onset from its first poses.
    fn close_move(&mut self, threshold: f64) -> Option<f64> {
        let track = self.track.take();
        let onset = self.close_window(threshold);
        match track.and_then(|t| t.first_poses) {
            Some(first) => first,
            None => onset,
        }
    }

    /// Closes the move being refined: its onset, or `None` for a pose that
    /// jumped and stayed (a reset or a glitch, not a move).
    fn close_window(&mut self, threshold: f64) -> Option<f64> {
        let w = self.window.take()?;
        onset_time(&w, threshold)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_hovers_moves_and_hovers() {
        let mut r = Robot::default();
        let mut onsets = Vec::new();
        let mut hovers = Vec::new();
        let mut moved = Vec::new();
        for k in 0..200 {
            let t = f64::from(k) * 0.05;
            // Hover at x = 0.15 until 3 s, then move at 0.2 m/s to x = 0.45.
            let x = 0.15 + (0.2 * (t - 3.0)).clamp(0.0, 0.3);
            let s = Sample {
                t,
                ns: (t * 1e9) as u64,
                p: [x, 0.45, 0.5],
            };
            let o = r.observe(s, 0.002, 1.0);
            onsets.extend(o.onset);
            onsets.extend(o.settled.map(|m| m.onset(0, 0.002)));
            hovers.extend(o.hover);
            moved.extend(o.moved);
        }
        hovers.extend(r.finish(0.002).hover);
        assert_eq!(onsets.len(), 1, "{onsets:?}");
        assert!((onsets[0] - 3.0).abs() < 0.03, "{onsets:?}");
        assert_eq!(hovers.len(), 2, "{hovers:?}");
        assert!((hovers[0].0[0] - 0.15).abs() < 1e-9);
        assert!((hovers[1].0[0] - 0.45).abs() < 1e-9);
        // The move's length, from hover to hover.
        assert_eq!(moved.len(), 1, "{moved:?}");
        assert!((moved[0].length_m - 0.3).abs() < 1e-6, "{moved:?}");
        // It left its hover at about 3 s and settled at about 4.5 s.
        assert!((moved[0].left - 3.0).abs() < 0.06, "{moved:?}");
        assert!((moved[0].arrived - 4.5).abs() < 0.06, "{moved:?}");
    }
}
