//! Counts of non-negative values in logarithmic bins: quantiles of a stream in
//! bounded memory.

/// Counts of non-negative values in logarithmic bins between `lo` and `hi`;
/// values below `lo` count as zero, values above `hi` in the last bin.
#[derive(Debug, Clone)]
pub(super) struct LogHistogram {
    lo: f64,
    per_decade: f64,
    zero: u64,
    bins: Vec<u64>,
    total: u64,
}

impl LogHistogram {
    /// Bins from `lo` to `hi` (both > 0), `per_decade` to a factor of ten.
    pub(super) fn new(lo: f64, hi: f64, per_decade: u32) -> Self {
        let decades = (hi / lo).log10().ceil().max(1.0) as usize;
        Self {
            lo,
            per_decade: f64::from(per_decade),
            zero: 0,
            bins: vec![0; decades * per_decade as usize],
            total: 0,
        }
    }

    /// Counts `v`; NaN and negative values are ignored.
    pub(super) fn add(&mut self, v: f64) {
        if v.is_nan() || v < 0.0 {
            return;
        }
        self.total += 1;
        if v < self.lo {
            self.zero += 1;
            return;
        }
        let k = ((v / self.lo).log10() * self.per_decade).floor();
        let k = if k.is_finite() {
            k.max(0.0) as usize
        } else {
            0
        };
        let last = self.bins.len() - 1;
        self.bins[k.min(last)] += 1;
    }

    /// Values counted.
    pub(super) fn count(&self) -> u64 {
        self.total
    }

    /// The `q` quantile (0 to 1), interpolated geometrically within its bin;
    /// 0 where it falls among the values below `lo`; `None` when empty.
    pub(super) fn quantile(&self, q: f64) -> Option<f64> {
        if self.total == 0 {
            return None;
        }
        let target = q.clamp(0.0, 1.0) * self.total as f64;
        let mut below = self.zero as f64;
        if target <= below {
            return Some(0.0);
        }
        for (k, &n) in self.bins.iter().enumerate() {
            let n = n as f64;
            if n > 0.0 && below + n >= target {
                let within = ((target - below) / n).clamp(0.0, 1.0);
                let exponent = (k as f64 + within) / self.per_decade;
                return Some(self.lo * 10f64.powf(exponent));
            }
            below += n;
        }
        Some(self.lo * 10f64.powf(self.bins.len() as f64 / self.per_decade))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_land_within_a_bin() {
        let mut h = LogHistogram::new(1e-4, 1e3, 100);
        for k in 1..=1000 {
            h.add(f64::from(k) * 0.01);
        }
        let median = h.quantile(0.5).unwrap();
        assert!((median - 5.0).abs() < 0.15, "{median}");
        assert_eq!(h.count(), 1000);
        h.add(f64::NAN);
        h.add(-1.0);
        assert_eq!(h.count(), 1000);
        assert_eq!(LogHistogram::new(1.0, 10.0, 10).quantile(0.5), None);
        let mut zeros = LogHistogram::new(1e-3, 1.0, 10);
        zeros.add(0.0);
        zeros.add(1e9);
        assert_eq!(zeros.quantile(0.25), Some(0.0));
        assert!(zeros.quantile(1.0).unwrap() >= 1.0);
    }
}
