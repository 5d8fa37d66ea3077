//! A move's two ends, for its whole-move fit (`shape`): where it began (the
//! hover's poses before a slow start crept away from them) and the poses it
//! flew, up to a tail into the hover it settled in (whose second half says
//! where it ended). A slow profile (a go_to or a smoothstep of 5 s) creeps
//! within the move threshold for a second and more at either end, and the
//! hover's running anchor follows the creep, which would read every such move
//! late.

use std::collections::VecDeque;

/// Poses of a move kept for its whole-move fit; beyond, every other one is
/// dropped and the rest sampled half as often.
const TRACK_MAX_SAMPLES: usize = 1024;
/// A move starts from the mean of its hover's poses until this long before
/// it was seen leaving, s.
const FROM_LAG_S: f64 = 2.5;

/// A move's poses, for the onset from the whole move.
#[derive(Debug, Clone, Default)]
pub(super) struct MoveTrack {
    pub(super) from: [f64; 2],
    pub(super) samples: Vec<(f64, [f64; 2])>,
    /// Keep every `stride`-th pose.
    stride: usize,
    seen: usize,
    /// The onset from the move's first poses, once the window closed
    /// (`Some(None)`: a jump that stayed, no move).
    pub(super) first_poses: Option<Option<f64>>,
    /// The earliest the onset may be: the start of the hover it left.
    pub(super) earliest: f64,
}

impl MoveTrack {
    /// A move from `from`, whose onset is no earlier than `earliest`.
    pub(super) fn new(from: [f64; 2], earliest: f64) -> Self {
        Self {
            from,
            earliest,
            ..Self::default()
        }
    }

    /// Keeps a pose (every `stride`-th, halving the kept ones at the cap).
    pub(super) fn push(&mut self, t: f64, p: [f64; 3]) {
        if self.seen.is_multiple_of(self.stride.max(1)) {
            self.samples.push((t, [p[0], p[1]]));
            if self.samples.len() >= TRACK_MAX_SAMPLES {
                let mut k = 0;
                self.samples.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.stride = self.stride.max(1) * 2;
            }
        }
        self.seen += 1;
    }

    /// Where the move ended: the mean of its poses from `late` on, when
    /// there are three or more.
    pub(super) fn end_after(&self, late: f64) -> Option<[f64; 2]> {
        let (sum, n) = self
            .samples
            .iter()
            .filter(|p| p.0 >= late)
            .fold(([0.0; 2], 0.0), |(s, n), p| {
                ([s[0] + p.1[0], s[1] + p.1[1]], n + 1.0)
            });
        (n >= 3.0).then(|| [sum[0] / n, sum[1] / n])
    }
}

/// A hover's poses of the last [`FROM_LAG_S`] (newest last), and the sum and
/// count of its poses before them.
#[derive(Debug, Clone, Default)]
pub(super) struct HoverStart {
    recent: VecDeque<(f64, [f64; 2])>,
    settled_sum: ([f64; 2], u32),
}

impl HoverStart {
    /// Keeps a hovering pose: the last [`FROM_LAG_S`] of them apart, the
    /// older ones summed.
    pub(super) fn keep(&mut self, t: f64, xy: [f64; 2]) {
        self.recent.push_back((t, xy));
        while let Some(&(at, p)) = self.recent.front() {
            if at >= t - FROM_LAG_S {
                break;
            }
            self.recent.pop_front();
            let (sum, n) = &mut self.settled_sum;
            *sum = [sum[0] + p[0], sum[1] + p[1]];
            *n = n.saturating_add(1);
        }
    }

    /// Where a move that leaves the hover now began: the mean of the hover's
    /// poses until [`FROM_LAG_S`] ago; for a shorter hover (a move at an
    /// episode's very start), of its first third, the least crept away.
    pub(super) fn departure(&self) -> Option<[f64; 2]> {
        let mean = |sum: [f64; 2], n: usize| [sum[0] / n as f64, sum[1] / n as f64];
        match self.settled_sum {
            (sum, n) if n >= 3 => Some(mean(sum, n as usize)),
            _ if self.recent.len() >= 3 => {
                let n = (self.recent.len() / 3).max(3);
                let sum = self
                    .recent
                    .iter()
                    .take(n)
                    .fold([0.0; 2], |s, (_, p)| [s[0] + p[0], s[1] + p[1]]);
                Some(mean(sum, n))
            }
            _ => None,
        }
    }
}
