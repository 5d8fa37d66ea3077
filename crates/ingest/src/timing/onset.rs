//! A move's onset from its first poses alone, for the moves that the
//! whole-move fit (`shape`) cannot take: those that never settle, or that fit
//! no profile. The distance from the hover it left is fitted as `a (t -
//! t0)^p` for p = 1 to 4.

/// The first poses of a move that refine its onset: those within this many
/// seconds of the first moving pose...
pub(super) const WINDOW_S: f64 = 0.3;
/// ...or longer, up to this many seconds, until the robot has gone two move
/// thresholds beyond its first moving pose (a slow start under noise, as a
/// polynomial go_to at motion-capture rates makes, moves about one noise
/// width a sample)...
pub(super) const WINDOW_MAX_S: f64 = 1.5;
/// ...closer to the hover position than this many move thresholds...
pub(super) const WINDOW_THRESHOLDS: f64 = 20.0;
/// ...and at most this many (memory per robot: a second at 360 Hz).
pub(super) const WINDOW_MAX_SAMPLES: usize = 512;
/// The constant-speed fit of a move's first poses is chosen over the
/// constant-acceleration one when its squared error is below this share of the
/// other's.
const LINEAR_PREFERENCE: f64 = 0.5;
/// How far before its first moving pose a refined onset may lie, s.
const MAX_LEAD_S: f64 = 1.0;
/// A move being refined: the hover it left and its first poses.
#[derive(Debug, Clone)]
pub(super) struct Window {
    pub anchor: [f64; 2],
    pub last_still: f64,
    pub hover_since: f64,
    /// (seconds, distance from the anchor).
    pub samples: Vec<(f64, f64)>,
}

/// The onset of a move from its first poses: where `d = a (t - t0)^p` reaches
/// 0 (p = 2, constant acceleration, unless p = 1, constant speed, or p = 3 or
/// 4, a smoother start, fits clearly better: [`LINEAR_PREFERENCE`]), kept between the hover's start (or [`MAX_LEAD_S`] before the
/// first moving pose) and the first moving pose; the midpoint between the last
/// hovering and the first moving pose when too few poses tell.
pub(super) fn onset_time(w: &Window, threshold: f64) -> Option<f64> {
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
}
