//! One robot's poses as a stream of hovers and moves: a robot hovers while its
//! poses stay within the move threshold of its hover position, and a move
//! begins when two poses in a row lie beyond it. Each move's onset is refined
//! from the first poses of the move.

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
    /// A move that ended in a hover: the distance (xy) from the hover it left
    /// to the new one, metres.
    pub moved: Option<f64>,
}

/// How long a robot must stay put before it counts as hovering again, s.
const SETTLE_S: f64 = 0.25;
/// The first poses of a move that refine its onset: those within this many
/// seconds of the first moving pose...
const WINDOW_S: f64 = 0.3;
/// ...or longer, up to this many seconds, until the robot has gone two move
/// thresholds beyond its first moving pose (a slow start under noise, as a
/// polynomial go_to at motion-capture rates makes, moves about one noise
/// width a sample)...
const WINDOW_MAX_S: f64 = 1.5;
/// ...closer to the hover position than this many move thresholds...
const WINDOW_THRESHOLDS: f64 = 20.0;
/// ...and at most this many (memory per robot: a second at 360 Hz).
const WINDOW_MAX_SAMPLES: usize = 512;
/// The constant-speed fit of a move's first poses is chosen over the
/// constant-acceleration one when its squared error is below this share of the
/// other's.
const LINEAR_PREFERENCE: f64 = 0.5;
/// How far before its first moving pose a refined onset may lie, s.
const MAX_LEAD_S: f64 = 1.0;
/// Time constant of the hover position's running mean, s.
const ANCHOR_TAU_S: f64 = 1.0;

/// A move being refined: the hover it left and its first poses.
#[derive(Debug, Clone)]
struct Window {
    anchor: [f64; 2],
    last_still: f64,
    hover_since: f64,
    /// (seconds, distance from the anchor).
    samples: Vec<(f64, f64)>,
}

/// A candidate hover while moving: poses near where it began.
#[derive(Debug, Clone, Copy)]
struct Settle {
    first: [f64; 3],
    since: f64,
    sum: [f64; 3],
    n: u32,
}

/// One robot's state.
#[derive(Debug, Clone, Default)]
pub(super) struct Robot {
    last: Option<Sample>,
    still: bool,
    anchor: [f64; 3],
    anchor_n: u32,
    hover_since: f64,
    last_still: f64,
    suspect: Option<Sample>,
    window: Option<Window>,
    settle: Option<Settle>,
    /// The position of the hover the robot's move left.
    left: Option<[f64; 3]>,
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
        if s.t - last.t > pause_s {
            out.onset = self.close_window(threshold);
            out.hover = self.end_hover(last.t);
            self.settle = None;
            self.suspect = None;
            self.start_hover(s);
            return out;
        }
        out.step = Some((dist_xy(s.p, [last.p[0], last.p[1]]), s.t - last.t));
        out.step_3d = Some(dist_3d(s.p, last.p));
        self.last = Some(s);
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
                out.onset = self.close_window(threshold);
            }
        }
        if self.still {
            if let Some(hover) = self.still_pose(s, threshold) {
                out.hover = Some(hover);
            }
        } else {
            out.moved = self.moving_pose(s, threshold);
        }
        out
    }

    /// Ends the robot's stream: the move being refined and the open hover.
    pub(super) fn finish(&mut self, threshold: f64) -> Observed {
        let mut out = Observed {
            onset: self.close_window(threshold),
            ..Observed::default()
        };
        if let Some(last) = self.last {
            out.hover = self.end_hover(last.t);
        }
        out
    }

    fn start_hover(&mut self, s: Sample) {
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
            self.anchor_n = self.anchor_n.saturating_add(1);
            let dt = (s.t - self.last_still).max(0.0);
            let alpha = (1.0 / f64::from(self.anchor_n)).max(1.0 - (-dt / ANCHOR_TAU_S).exp());
            for (a, v) in self.anchor.iter_mut().zip(s.p) {
                *a += alpha * (v - *a);
            }
            self.last_still = s.t;
            return None;
        }
        let Some(first) = self.suspect.take() else {
            self.suspect = Some(s);
            return None;
        };
        self.window = Some(Window {
            anchor,
            last_still: self.last_still,
            hover_since: self.hover_since,
            samples: vec![(first.t, dist_xy(first.p, anchor)), (s.t, d)],
        });
        let hover = self.end_hover(self.last_still);
        self.settle = None;
        self.left = Some(self.anchor);
        self.moving_pose(s, threshold);
        hover
    }

    /// A pose while moving: the robot settles into a hover once its poses stay
    /// within the threshold of one place for [`SETTLE_S`]; then the distance
    /// (xy) from the hover the move left, if known.
    fn moving_pose(&mut self, s: Sample, threshold: f64) -> Option<f64> {
        match self.settle {
            Some(mut c) if dist_xy(s.p, [c.first[0], c.first[1]]) <= threshold => {
                c.n += 1;
                for (a, v) in c.sum.iter_mut().zip(s.p) {
                    *a += v;
                }
                self.settle = Some(c);
                if c.n >= 2 && s.t - c.since >= SETTLE_S && self.window.is_none() {
                    let n = f64::from(c.n);
                    self.settle = None;
                    self.still = true;
                    self.anchor = c.sum.map(|v| v / n);
                    self.anchor_n = c.n;
                    self.hover_since = c.since;
                    self.last_still = s.t;
                    let left = self.left.take()?;
                    return Some(dist_xy(self.anchor, [left[0], left[1]]));
                }
            }
            _ => {
                self.settle = Some(Settle {
                    first: s.p,
                    since: s.t,
                    sum: s.p,
                    n: 1,
                });
            }
        }
        None
    }

    /// Closes the move being refined: its onset, or `None` for a pose that
    /// jumped and stayed (a reset or a glitch, not a move).
    fn close_window(&mut self, threshold: f64) -> Option<f64> {
        let w = self.window.take()?;
        onset_time(&w, threshold)
    }
}

/// The onset of a move from its first poses: where `d = a (t - t0)^p` reaches
/// 0 (p = 2, constant acceleration, unless p = 1, constant speed, or p = 3 or
/// 4, a smoother start, fits clearly better: [`LINEAR_PREFERENCE`]), kept between the hover's start (or [`MAX_LEAD_S`] before the
/// first moving pose) and the first moving pose; the midpoint between the last
/// hovering and the first moving pose when too few poses tell.
fn onset_time(w: &Window, threshold: f64) -> Option<f64> {
    let (t1, d1) = *w.samples.first()?;
    let growing: Vec<(f64, f64)> = w
        .samples
        .iter()
        .copied()
        .scan(f64::NEG_INFINITY, |top, (t, d)| {
            (d >= *top - threshold).then(|| {
                *top = top.max(d);
                (t, d)
            })
        })
        .collect();
    let grown = growing.iter().map(|p| p.1).fold(d1, f64::max) - d1;
    if w.samples.len() >= 2 && grown < threshold {
        return None;
    }
    let midpoint = 0.5 * (w.last_still + t1);
    if growing.len() < 3 {
        return Some(midpoint);
    }
    // A robot starting from rest speeds up smoothly (d grows as t^2): the
    // constant-speed fit must explain the poses clearly better to be chosen,
    // and so must a start smoother still (t^3, t^4: minimum jerk, or the
    // polynomial go_to of Crazyswarm2's high-level commander).
    let best = match (power_fit(&growing, 1.0), power_fit(&growing, 2.0)) {
        (Some(linear), Some(square)) if linear.1 < LINEAR_PREFERENCE * square.1 => Some(linear),
        (_, Some(square)) => {
            let smoother = [3.0, 4.0]
                .into_iter()
                .filter_map(|p| power_fit(&growing, p));
            Some(smoother.fold(square, |best, f| {
                if f.1 < LINEAR_PREFERENCE * best.1 {
                    f
                } else {
                    best
                }
            }))
        }
        (linear, None) => linear,
    }
    .map(|f| f.0);
    let lower = w.hover_since.max(t1 - MAX_LEAD_S);
    Some(best.map_or(midpoint, |t0| t0.clamp(lower.min(t1), t1)))
}

/// Fits `d = (alpha + beta t)^p` by least squares of `d^(1/p)` on `t`: the
/// time where it reaches 0 and the squared error in `d`; `None` when the fit
/// does not rise.
fn power_fit(samples: &[(f64, f64)], p: f64) -> Option<(f64, f64)> {
    let n = samples.len() as f64;
    let t0 = samples[0].0;
    let ys: Vec<(f64, f64)> = samples
        .iter()
        .map(|&(t, d)| (t - t0, d.max(0.0).powf(1.0 / p)))
        .collect();
    let mt = ys.iter().map(|v| v.0).sum::<f64>() / n;
    let my = ys.iter().map(|v| v.1).sum::<f64>() / n;
    let sxx: f64 = ys.iter().map(|v| (v.0 - mt).powi(2)).sum();
    let sxy: f64 = ys.iter().map(|v| (v.0 - mt) * (v.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let beta = sxy / sxx;
    if beta.is_nan() || beta <= 0.0 {
        return None;
    }
    let alpha = my - beta * mt;
    let sse = ys
        .iter()
        .zip(samples)
        .map(|(v, s)| (s.1 - (alpha + beta * v.0).max(0.0).powf(p)).powi(2))
        .sum();
    Some((t0 - alpha / beta, sse))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(samples: Vec<(f64, f64)>) -> Window {
        Window {
            anchor: [0.0, 0.0],
            last_still: samples[0].0 - 0.1,
            hover_since: -10.0,
            samples,
        }
    }

    #[test]
    fn onsets_of_both_profiles_are_found() {
        // Constant acceleration from t = 1.0.
        let accel: Vec<_> = (2..6)
            .map(|k| (1.0 + 0.05 * f64::from(k), (0.05 * f64::from(k)).powi(2)))
            .collect();
        let t = onset_time(&window(accel), 0.002).unwrap();
        assert!((t - 1.0).abs() < 0.01, "{t}");
        // Constant speed from t = 2.0.
        let speed: Vec<_> = (1..5)
            .map(|k| {
                (
                    2.0 + 0.1 * f64::from(k) - 0.03,
                    0.15 * (0.1 * f64::from(k) - 0.03),
                )
            })
            .collect();
        let t = onset_time(&window(speed), 0.002).unwrap();
        assert!((t - 2.0).abs() < 0.01, "{t}");
    }

    #[test]
    fn a_jump_that_stays_is_no_move() {
        let jump = vec![(1.0, 0.6), (1.05, 0.6), (1.1, 0.601)];
        assert_eq!(onset_time(&window(jump), 0.002), None);
    }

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
        assert!((moved[0] - 0.3).abs() < 1e-6, "{moved:?}");
    }
}
