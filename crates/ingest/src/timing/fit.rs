//! Fitting the grid of goals to the move events: goals come at
//! `start + phase + k * period` in every episode, so the gaps between events
//! are whole multiples of the period. A robust base estimate from the gaps, then a least
//! squares fit of the event times to whole grid indices (one offset per
//! episode, one period for all), then the phase and the episode length.

/// Gaps may be at most this many periods to count for the period.
const MAX_MULTIPLE: f64 = 12.0;
/// A gap within this fraction of a period of a whole multiple fits.
const FIT_TOLERANCE: f64 = 0.1;
/// An event within this fraction of a period of the fitted grid is kept.
const GRID_TOLERANCE: f64 = 0.15;
/// Gaps and candidates looked at, at most (evenly spread over all).
const MAX_GAPS: usize = 4000;
const MAX_CANDIDATE_GAPS: usize = 300;

/// How well `c` explains `gaps`: a kernel of each gap's distance from a whole
/// multiple (1 at a whole multiple, 0 beyond [`FIT_TOLERANCE`]).
fn score(gaps: &[f64], c: f64) -> f64 {
    let total: f64 = gaps
        .iter()
        .map(|&g| {
            let r = g / c;
            let k = r.round();
            let dev = (r - k).abs() / FIT_TOLERANCE;
            if (1.0..=MAX_MULTIPLE).contains(&k) && dev < 1.0 {
                1.0 - dev * dev
            } else {
                0.0
            }
        })
        .sum();
    total / gaps.len().max(1) as f64
}

/// Every `len / max`-th element, at most `max` of them.
fn spread(values: &[f64], max: usize) -> Vec<f64> {
    let stride = values.len().div_ceil(max).max(1);
    values.iter().step_by(stride).copied().collect()
}

/// The least-squares period of gaps that are whole multiples of about `c`.
fn refine_on_gaps(gaps: &[f64], mut c: f64) -> f64 {
    for _ in 0..4 {
        let (mut gk, mut kk) = (0.0, 0.0);
        for &g in gaps {
            let r = g / c;
            let k = r.round();
            if (1.0..=MAX_MULTIPLE).contains(&k) && (r - k).abs() <= GRID_TOLERANCE {
                gk += g * k;
                kk += k * k;
            }
        }
        if kk > 0.0 {
            c = gk / kk;
        }
    }
    c
}

/// The base period of the gaps between consecutive events (seconds): the
/// largest candidate (a gap divided by 1 to 4) that explains nearly as many
/// gaps as the best one, refined on the gaps it explains; `None` when no
/// period of at least `min_period` explains a third of them.
pub(super) fn base_period(gaps: &[f64], min_period: f64) -> Option<f64> {
    let gaps: Vec<f64> = gaps.iter().copied().filter(|g| g.is_finite()).collect();
    if gaps.len() < 3 {
        return None;
    }
    let scored = spread(&gaps, MAX_GAPS);
    let mut candidates: Vec<(f64, f64)> = spread(&gaps, MAX_CANDIDATE_GAPS)
        .into_iter()
        .flat_map(|g| (1..=4).map(move |n| g / f64::from(n)))
        .filter(|&c| c >= min_period)
        .map(|c| (c, score(&scored, c)))
        .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let best = candidates.iter().map(|c| c.1).fold(0.0, f64::max);
    if best < 1.0 / 3.0 {
        return None;
    }
    let top = candidates
        .iter()
        .rev()
        .find(|c| c.1 >= 0.8 * best)
        .map(|c| c.0)?;
    Some(refine_on_gaps(&gaps, top))
}

/// The circular centre of `values` modulo `c`: where most of them lie, in `[0, c)`.
fn circular_centre(values: impl Iterator<Item = (f64, f64)>, c: f64) -> f64 {
    let (mut s, mut k) = (0.0, 0.0);
    for (v, w) in values {
        let a = std::f64::consts::TAU * v / c;
        s += w * a.sin();
        k += w * a.cos();
    }
    (s.atan2(k) / std::f64::consts::TAU * c).rem_euclid(c)
}

/// `v` moved by whole multiples of `c` into `[centre - c/2, centre + c/2)`.
fn unwrap_near(v: f64, centre: f64, c: f64) -> f64 {
    v - ((v - centre) / c + 0.5).floor() * c
}

/// The weighted median of `(value, weight)`.
fn weighted_median(mut values: Vec<(f64, f64)>) -> Option<f64> {
    values.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = values.iter().map(|v| v.1).sum();
    let mut below = 0.0;
    for (v, w) in &values {
        below += w;
        if below >= 0.5 * total {
            return Some(*v);
        }
    }
    values.last().map(|v| v.0)
}

/// The grid fitted to the events.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Grid {
    /// Seconds between goals.
    pub period: f64,
    /// Per segment: the time of its grid's goal 0 (seconds from the origin),
    /// or `None` for a segment without kept events.
    pub offsets: Vec<Option<f64>>,
    /// Per segment: events kept on its grid.
    pub kept: Vec<usize>,
    /// The root mean square of the kept events' distances from their goals,
    /// seconds.
    pub residual_s: f64,
}

impl Grid {
    /// Events kept on the grid, in all segments.
    pub(super) fn kept_total(&self) -> usize {
        self.kept.iter().sum()
    }
}

/// Fits `events[i] = offset[segment[i]] + period * n_i` with whole `n_i`,
/// starting from the period `c`: events farther than [`GRID_TOLERANCE`] periods
/// from their segment's grid are left out.
pub(super) fn fit_grid(events: &[(f64, usize)], segments: usize, c: f64) -> Grid {
    let mut grid = Grid {
        period: c,
        offsets: vec![None; segments],
        kept: vec![0; segments],
        residual_s: 0.0,
    };
    for _ in 0..4 {
        let c = grid.period;
        // A robust offset per segment: the circular centre, then the median.
        let mut phases: Vec<Vec<(f64, f64)>> = vec![Vec::new(); segments];
        for &(t, s) in events {
            if let Some(p) = phases.get_mut(s) {
                p.push((t, 1.0));
            }
        }
        let mut kept: Vec<Vec<(f64, f64)>> = vec![Vec::new(); segments];
        for (s, p) in phases.iter().enumerate() {
            if p.is_empty() {
                continue;
            }
            let centre = circular_centre(p.iter().copied(), c);
            let rel: Vec<(f64, f64)> = p
                .iter()
                .map(|&(t, w)| (unwrap_near(t.rem_euclid(c), centre, c), w))
                .collect();
            let Some(offset) = weighted_median(rel) else {
                continue;
            };
            for &(t, _) in p {
                let n = ((t - offset) / c).round();
                if (t - offset - n * c).abs() <= GRID_TOLERANCE * c {
                    kept[s].push((n, t));
                }
            }
        }
        let (mut sxy, mut sxx) = (0.0, 0.0);
        let mut means = vec![None; segments];
        for (s, k) in kept.iter().enumerate() {
            if k.is_empty() {
                continue;
            }
            let len = k.len() as f64;
            let mn = k.iter().map(|v| v.0).sum::<f64>() / len;
            let mt = k.iter().map(|v| v.1).sum::<f64>() / len;
            sxy += k.iter().map(|v| (v.0 - mn) * (v.1 - mt)).sum::<f64>();
            sxx += k.iter().map(|v| (v.0 - mn).powi(2)).sum::<f64>();
            means[s] = Some((mn, mt));
        }
        if sxx > 0.0 && sxy > 0.0 {
            grid.period = sxy / sxx;
        }
        grid.offsets = means
            .iter()
            .map(|m| m.map(|(mn, mt)| mt - grid.period * mn))
            .collect();
        grid.kept = kept.iter().map(Vec::len).collect();
        let (mut sq, mut n) = (0.0, 0usize);
        for (k, offset) in kept.iter().zip(&grid.offsets) {
            if let Some(offset) = offset {
                for &(i, t) in k {
                    sq += (t - offset - grid.period * i).powi(2);
                    n += 1;
                }
            }
        }
        grid.residual_s = if n > 0 { (sq / n as f64).sqrt() } else { 0.0 };
    }
    grid
}

/// The phase: seconds from each segment's start to its grid, in `[-c/4,
/// 3c/4)`, the median over segments weighted by their kept events; a
/// segment whose start is NaN does not count.
pub(super) fn phase(grid: &Grid, starts: &[f64]) -> Option<f64> {
    let c = grid.period;
    let per_segment: Vec<(f64, f64)> = grid
        .offsets
        .iter()
        .zip(&grid.kept)
        .zip(starts)
        .filter_map(|((o, &k), &s)| o.map(|o| (o - s, k as f64)))
        .filter(|v| v.1 > 0.0 && v.0.is_finite())
        .collect();
    if per_segment.is_empty() {
        return None;
    }
    let centre = circular_centre(per_segment.iter().copied(), c);
    let near: Vec<(f64, f64)> = per_segment
        .iter()
        .map(|&(p, w)| (unwrap_near(p, centre, c), w))
        .collect();
    let p = weighted_median(near)?;
    Some(unwrap_near(p, 0.25 * c, c))
}

/// Control steps of an episode that lasted `duration` seconds (start to last
/// pose): whole periods after the phase, an episode up to half a period short
/// of its nominal end still counting as complete.
pub(super) fn steps_of(duration: f64, period: f64, phase: f64) -> u32 {
    let x = (duration - phase) / period + 0.5;
    if x.is_finite() && x >= 1.0 {
        x.floor().min(f64::from(u32::MAX)) as u32
    } else {
        0
    }
}

/// The most common step count among `durations` (ties: the longer), `None`
/// when no episode holds a whole step.
pub(super) fn common_steps(durations: &[f64], period: f64, phase: f64) -> Option<u32> {
    let mut counts: std::collections::BTreeMap<u32, usize> = std::collections::BTreeMap::new();
    for &d in durations {
        let s = steps_of(d, period, phase);
        if s > 0 {
            *counts.entry(s).or_default() += 1;
        }
    }
    counts
        .into_iter()
        .max_by_key(|&(s, n)| (n, s))
        .map(|(s, _)| s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base_period_prefers_the_period_over_its_fractions() {
        // Gaps of 1, 2 and 3 periods of 4 s with 50 ms of jitter.
        let gaps: Vec<f64> = (0..60)
            .map(|k| f64::from(1 + k % 3) * 4.0 + 0.05 * f64::from(k % 5) - 0.1)
            .collect();
        let c = base_period(&gaps, 0.5).unwrap();
        assert!((c - 4.0).abs() < 0.02, "{c}");
        assert_eq!(base_period(&[1.0, 2.0], 0.5), None);
        let noise: Vec<f64> = (0..50).map(|k| 1.0 + 0.37 * f64::from(k)).collect();
        assert_eq!(base_period(&noise, 5.0), None);
    }

    #[test]
    fn grid_fit_recovers_period_and_phase_across_episodes() {
        // Three episodes starting at 0, 130.3 and 260.9 s; goals 1.5 s after
        // each start, every 6 s; one outlier event.
        let starts = [0.0, 130.3, 260.9];
        let mut events = Vec::new();
        for (s, &start) in starts.iter().enumerate() {
            for k in 0..20 {
                if k % 7 != 3 {
                    events.push((
                        start + 1.5 + 6.0 * f64::from(k) + 0.01 * f64::from(k % 3),
                        s,
                    ));
                }
            }
        }
        events.push((52.5, 0));
        let grid = fit_grid(&events, 3, 6.1);
        assert!((grid.period - 6.0).abs() < 0.01, "{grid:?}");
        assert_eq!(grid.kept_total(), events.len() - 1);
        let p = phase(&grid, &starts).unwrap();
        assert!((p - 1.51).abs() < 0.02, "{p}");
        assert_eq!(
            common_steps(&[120.0, 119.0, 121.2, 30.0], 6.0, 1.5),
            Some(20)
        );
        // Half a period short still counts; more than half does not.
        assert_eq!(steps_of(1.5 + 6.0 * 19.5, 6.0, 1.5), 20);
        assert_eq!(steps_of(1.5 + 6.0 * 19.4, 6.0, 1.5), 19);
    }

    #[test]
    fn phase_wraps_into_its_range() {
        let grid = Grid {
            period: 4.0,
            offsets: vec![Some(10.0 - 0.5), Some(20.0 + 3.5)],
            kept: vec![5, 5],
            residual_s: 0.0,
        };
        assert!((phase(&grid, &[10.0, 20.0]).unwrap() + 0.5).abs() < 1e-9);
    }
}
