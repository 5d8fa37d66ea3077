//! Silences of the whole swarm: where each robot was before one and how far
//! from there its first pose after it lies, to tell an episode boundary (the
//! swarm starts again elsewhere) from a dropout (the robots are where they
//! were).

/// A stretch without any robot's pose, and how far the robots reappeared from
/// where they were.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Silence {
    /// The last pose before it, ns.
    pub before_ns: u64,
    /// The first pose after it, ns.
    pub after_ns: u64,
    /// Robots seen just before and just after it.
    pub compared: usize,
    /// The distance (x, y, z) from where it was at which the
    /// [`need`]`(compared)`-th farthest of them reappeared, metres; `None`
    /// when no robot could be compared.
    pub displaced_m: Option<f64>,
}

impl Silence {
    /// Seconds without a pose.
    pub(super) fn seconds(&self) -> f64 {
        self.after_ns.saturating_sub(self.before_ns) as f64 / 1e9
    }
}

/// Of `compared` robots, how many must reappear displaced for a silence to
/// end an episode: two (or all of one or two), and at least half the swarm.
pub(super) fn need(compared: usize) -> usize {
    compared.min(2).max(compared.div_ceil(2))
}

/// The silence being watched: per robot its last position before it and the
/// distance of its first pose after it, within a window after its end.
#[derive(Debug, Clone)]
pub(super) struct Watch {
    silence: Silence,
    until_ns: u64,
    before: Vec<Option<[f64; 3]>>,
    after: Vec<Option<f64>>,
}

fn dist_3d(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Watch {
    /// Watches the silence from `before_ns` to `after_ns`: `before` holds
    /// each robot's last position (`None` for a robot not seen just before);
    /// first poses up to `until_ns` are compared.
    pub(super) fn new(
        before_ns: u64,
        after_ns: u64,
        until_ns: u64,
        before: Vec<Option<[f64; 3]>>,
    ) -> Self {
        let after = vec![None; before.len()];
        Self {
            silence: Silence {
                before_ns,
                after_ns,
                compared: 0,
                displaced_m: None,
            },
            until_ns,
            before,
            after,
        }
    }

    /// A pose of `robot` at `ns`: its first after the silence is compared.
    pub(super) fn pose(&mut self, robot: usize, ns: u64, p: [f64; 3]) {
        if ns > self.until_ns {
            return;
        }
        if let (Some(Some(b)), Some(a)) = (self.before.get(robot), self.after.get_mut(robot))
            && a.is_none()
        {
            *a = Some(dist_3d(*b, p));
        }
    }

    /// The silence with what its watch saw.
    pub(super) fn close(self) -> Silence {
        let mut d: Vec<f64> = self.after.into_iter().flatten().collect();
        d.sort_by(|a, b| b.total_cmp(a));
        let compared = d.len();
        Silence {
            compared,
            displaced_m: need(compared)
                .checked_sub(1)
                .and_then(|k| d.get(k).copied()),
            ..self.silence
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_needed_robot_tells_the_displacement() {
        assert_eq!(
            (need(0), need(1), need(2), need(3), need(10)),
            (0, 1, 2, 2, 5)
        );
        let before = vec![
            Some([0.0; 3]),
            Some([1.0, 0.0, 0.0]),
            None,
            Some([2.0, 0.0, 0.0]),
        ];
        let mut w = Watch::new(0, 10, 20, before);
        w.pose(0, 11, [0.6, 0.0, 0.0]);
        w.pose(0, 12, [5.0, 0.0, 0.0]); // not its first pose after
        w.pose(1, 12, [1.0, 0.01, 0.0]);
        w.pose(2, 12, [9.0, 0.0, 0.0]); // not seen before
        w.pose(3, 25, [9.0, 0.0, 0.0]); // too late
        w.pose(9, 12, [9.0, 0.0, 0.0]); // unknown robot
        let s = w.close();
        assert_eq!(s.compared, 2);
        // Both must be displaced: the second farthest is robot 1, 1 cm away.
        assert!((s.displaced_m.unwrap() - 0.01).abs() < 1e-9, "{s:?}");
        assert_eq!(Watch::new(0, 10, 20, vec![None]).close().displaced_m, None);
    }
}
