//! A move's onset from the whole move: the poses from the hover it left to
//! the one it settled in, fitted by the motion profiles robots fly from rest
//! to rest (constant speed, smoothstep, minimum jerk, and the septic
//! polynomial of Crazyswarm2's high-level commander's go_to). Each is
//! symmetric in time, so the move's midpoint is where it has covered half the
//! way, and its onset lies half its duration before. Every pose of the move
//! tells, where the first poses alone (those the noise hides, in a slow
//! start) do not.

/// The profiles: how far along a move is, 0 to 1, at `s` of its duration.
const PROFILES: [fn(f64) -> f64; 4] = [
    |s| s,
    |s| s * s * (3.0 - 2.0 * s),
    |s| s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
    |s| s.powi(4) * (35.0 - 84.0 * s + 70.0 * s * s - 20.0 * s * s * s),
];
/// Durations tried for each profile before refining the best.
const COARSE: usize = 32;
/// Refinement steps (golden section) of the duration and the midpoint.
const FINE: usize = 24;
/// A fit is trusted when its RMS distance from the poses is below this share
/// of the move threshold...
const MAX_RMS_THRESHOLDS: f64 = 1.0;
/// ...and the move is at least this many thresholds long.
const MIN_LENGTH_THRESHOLDS: f64 = 4.0;

/// One move's poses: seconds and position (x, y).
pub(super) type Track = [(f64, [f64; 2])];

fn progress(profile: fn(f64) -> f64, t: f64, t0: f64, duration: f64) -> f64 {
    profile(((t - t0) / duration).clamp(0.0, 1.0))
}

/// How each profile fits one move: per profile of [`PROFILES`] the onset of
/// the midpoint and duration that fit best, and the RMS distance of the poses
/// from it, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct MoveFit {
    /// Per profile: (onset seconds, RMS metres).
    pub fits: [(f64, f64); 4],
}

impl MoveFit {
    /// The onset by `profile`, when it fits within `max_rms_m`.
    pub(super) fn onset(&self, profile: usize, max_rms_m: f64) -> Option<f64> {
        let (onset, rms) = *self.fits.get(profile)?;
        (rms <= max_rms_m).then_some(onset)
    }
}

/// The minimum of `f` over `[lo, hi]` by golden-section search.
fn golden((mut lo, mut hi): (f64, f64), f: impl Fn(f64) -> f64) -> f64 {
    const G: f64 = 0.618_033_988_749_895;
    for _ in 0..FINE {
        let (a, b) = (hi - G * (hi - lo), lo + G * (hi - lo));
        if f(a) < f(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    0.5 * (lo + hi)
}

/// Fits every profile to the move `track` made from `from` to `to` (xy,
/// metres); `None` for a move shorter than [`MIN_LENGTH_THRESHOLDS`] move
/// thresholds or whose poses never crossed half the way.
pub(super) fn fit_move(
    track: &Track,
    from: [f64; 2],
    to: [f64; 2],
    threshold: f64,
) -> Option<MoveFit> {
    let length = (to[0] - from[0]).hypot(to[1] - from[1]);
    if track.len() < 4 || length < MIN_LENGTH_THRESHOLDS * threshold {
        return None;
    }
    let u = [(to[0] - from[0]) / length, (to[1] - from[1]) / length];
    let along: Vec<(f64, f64)> = track
        .iter()
        .map(|&(t, p)| {
            (
                t,
                ((p[0] - from[0]) * u[0] + (p[1] - from[1]) * u[1]) / length,
            )
        })
        .collect();
    // The midpoint: the mean time of the poses in the middle half of the
    // way (the profiles are symmetric about it), then refined with each
    // profile's duration.
    let middle: Vec<f64> = along
        .iter()
        .filter(|v| (0.25..=0.75).contains(&v.1))
        .map(|v| v.0)
        .collect();
    if middle.len() < 2 {
        return None;
    }
    let mid0 = middle.iter().sum::<f64>() / middle.len() as f64;
    let first = along[0].0;
    let last = along[along.len() - 1].0;
    // The move began at or before its first moving pose: it lasts at least
    // twice the time from there to the midpoint, and at most twice the time
    // from the midpoint to where it settled, plus slack.
    let shortest = 2.0 * (mid0 - first).max(1e-3);
    let longest = (2.0 * (last - mid0) + shortest).max(shortest * 1.01);
    let sse = |profile: fn(f64) -> f64, mid: f64, duration: f64| -> f64 {
        let t0 = mid - 0.5 * duration;
        along
            .iter()
            .map(|&(t, p)| (p - progress(profile, t, t0, duration)).powi(2))
            .sum()
    };
    let n = along.len() as f64;
    let mut fits = [(0.0, 0.0, f64::INFINITY); 4];
    for (fit, profile) in fits.iter_mut().zip(PROFILES) {
        let ratio = (longest / shortest).powf(1.0 / (COARSE - 1) as f64);
        let (mut at, mut err) = (shortest, f64::INFINITY);
        for k in 0..COARSE {
            let d = shortest * ratio.powi(k as i32);
            let e = sse(profile, mid0, d);
            if e < err {
                (at, err) = (d, e);
            }
        }
        let mut mid = mid0;
        let mut span = ((at / ratio).max(shortest * 0.5), (at * ratio).min(longest));
        for _ in 0..2 {
            let d = golden(span, |d| sse(profile, mid, d));
            let m = golden((mid - 0.1 * d, mid + 0.1 * d), |m| sse(profile, m, d));
            (mid, at) = (m, d);
            span = (0.8 * d, 1.25 * d);
        }
        let e = sse(profile, mid, at);
        *fit = (mid, at, (e / n).sqrt() * length);
    }
    Some(MoveFit {
        fits: fits.map(|(mid, d, rms)| (mid - 0.5 * d, rms)),
    })
}

/// The profile the swarm flies: the one whose squared RMS distances, summed
/// over the moves that some profile fits within `max_rms_m` (each capped
/// there), are least. A swarm's moves share one commander, and one move alone
/// under noise barely tells a minimum-jerk move from a polynomial one of
/// another duration; a move that no profile fits (two moves without a hover
/// between them) has no say.
pub(super) fn swarm_profile(moves: &[MoveFit], max_rms_m: f64) -> usize {
    let cap = max_rms_m * max_rms_m;
    let mut total = [0.0f64; 4];
    for m in moves {
        if m.fits.iter().any(|f| f.1 <= max_rms_m) {
            for (t, f) in total.iter_mut().zip(&m.fits) {
                *t += (f.1 * f.1).min(cap);
            }
        }
    }
    (0..total.len())
        .min_by(|&a, &b| total[a].total_cmp(&total[b]))
        .unwrap_or(0)
}

/// The RMS distance (metres) within which a profile fits a move, for a move
/// threshold of `threshold` metres.
pub(super) fn max_rms_m(threshold: f64) -> f64 {
    MAX_RMS_THRESHOLDS * threshold
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A move from (0, 0) to (0.3, 0) with `profile`, starting at `t0`,
    /// lasting `duration`, sampled at `hz` from the first pose beyond
    /// `threshold` until it settles, with noise of `sigma` (a fixed
    /// pseudo-random sequence).
    fn track(
        profile: usize,
        t0: f64,
        duration: f64,
        hz: f64,
        sigma: f64,
        seed: u64,
    ) -> Vec<(f64, [f64; 2])> {
        let mut seed = 12345u64 + 7919 * seed;
        let mut noise = || {
            // Sum of uniforms: roughly Gaussian, unit variance.
            (0..12)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (seed >> 11) as f64 / (1u64 << 53) as f64
                })
                .sum::<f64>()
                - 6.0
        };
        (0..)
            .map(|k| f64::from(k) / hz)
            .take_while(|&t| t < t0 + duration + 0.3)
            .map(|t| {
                let x = 0.3 * progress(PROFILES[profile], t, t0, duration);
                (t, [x + sigma * noise(), sigma * noise()])
            })
            .filter(|&(_, p)| p[0] > 6.0 * sigma)
            .collect()
    }

    #[test]
    fn every_profile_gives_its_onset_under_noise() {
        for (profile, duration) in [(0, 3.0), (1, 1.5), (1, 1.2), (2, 2.0), (3, 2.5), (3, 5.0)] {
            for (hz, sigma) in [(100.0, 0.002), (360.0, 0.005), (20.0, 0.001), (50.0, 0.003)] {
                // Twenty moves, each with its own noise.
                let fits: Vec<MoveFit> = (0..20)
                    .map(|k| {
                        let t = track(profile, 10.0, duration, hz, sigma, k);
                        fit_move(&t, [0.0, 0.0], [0.3, 0.0], 6.0 * sigma).unwrap()
                    })
                    .collect();
                let chosen = swarm_profile(&fits, max_rms_m(6.0 * sigma));
                for f in &fits {
                    let onset = f
                        .onset(chosen, max_rms_m(6.0 * sigma))
                        .unwrap_or_else(|| panic!("profile {profile} {duration} s {hz} Hz: {f:?}"));
                    assert!(
                        (onset - 10.0).abs() < 0.05,
                        "profile {profile} (chose {chosen}) {duration} s {hz} Hz {sigma} m: onset {onset}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_move_that_stops_halfway_fits_no_profile() {
        // Two cells with a stop between them, read as one move.
        let mut t = track(2, 0.0, 2.0, 100.0, 0.001, 0);
        let later: Vec<_> = track(2, 3.0, 2.0, 100.0, 0.001, 1)
            .into_iter()
            .map(|(s, p)| (s, [p[0] + 0.3, p[1]]))
            .collect();
        t.extend((200..300).map(|k| (f64::from(k) / 100.0, [0.3, 0.0])));
        t.extend(later);
        let fit = fit_move(&t, [0.0, 0.0], [0.6, 0.0], 0.006).unwrap();
        for profile in 0..4 {
            assert_eq!(fit.onset(profile, max_rms_m(0.006)), None, "{fit:?}");
        }
    }
}
