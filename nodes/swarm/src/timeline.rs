//! What the black-box swarm publishes, without DDS: its episodes flown through the
//! motion layer one after another on one simulated clock. Each episode starts
//! one pose period after the last pose of the one before, so a recording's
//! episodes never overlap in time; the node turns each sample's simulated time
//! into a header stamp and a wall-clock due time.

use nalgebra::Vector3;
use swarm_sim::motion::{Trace, fly_cells};
use swarm_sim::{Episode, MotionWorld, Scenario};

/// Seconds between an episode's last pose and the next episode's first: one
/// period of the 20 Hz pose stream.
pub const EPISODE_GAP_S: f64 = 1.0 / 20.0;

/// One episode as the swarm flies it.
#[derive(Debug, Clone)]
pub struct Flight {
    /// The episode's number (0-based), as `/arena/episode` announces it.
    pub index: usize,
    /// Simulated seconds from the first episode's start to this one's.
    pub start_s: f64,
    /// The drones' poses through the episode.
    pub trace: Trace,
}

impl Flight {
    /// Every pose sample: simulated seconds since the first episode began, and
    /// the drones' positions then.
    pub fn samples(&self) -> impl Iterator<Item = (f64, &[Vector3<f64>])> {
        let n = self.trace.n_drones;
        self.trace
            .times_s
            .iter()
            .enumerate()
            .map(move |(k, &t)| (self.start_s + t, &self.trace.positions[k * n..(k + 1) * n]))
    }

    /// Simulated seconds from the first episode's start to the next one's.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.trace.times_s.last().copied().unwrap_or(0.0) + EPISODE_GAP_S
    }
}

/// The swarm's episodes in flying order, each flown when it is reached.
pub struct Timeline<'a> {
    world: MotionWorld,
    episodes: &'a [Episode],
    next: usize,
    start_s: f64,
}

impl<'a> Timeline<'a> {
    /// The timeline of `episodes` (their cells recorded) in `scenario`.
    pub fn new(scenario: &Scenario, episodes: &'a [Episode]) -> Self {
        Self {
            world: MotionWorld::new(scenario),
            episodes,
            next: 0,
            start_s: 0.0,
        }
    }

    /// Episodes on the timeline.
    pub fn len(&self) -> usize {
        self.episodes.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.episodes.is_empty()
    }
}

impl Iterator for Timeline<'_> {
    type Item = anyhow::Result<Flight>;

    fn next(&mut self) -> Option<Self::Item> {
        let episode = self.episodes.get(self.next)?;
        let index = self.next;
        self.next += 1;
        let Some(cells) = episode.cells.as_ref() else {
            return Some(Err(anyhow::anyhow!("episode cells were not recorded")));
        };
        Some(match fly_cells(&mut self.world, cells) {
            Ok(trace) => {
                let flight = Flight {
                    index,
                    start_s: self.start_s,
                    trace,
                };
                self.start_s = flight.end_s();
                Ok(flight)
            }
            Err(e) => Err(e.into()),
        })
    }
}

/// The header stamp of simulated second `sim_s`, on a clock that read
/// `stamp0_ns` when the first episode began.
pub fn stamp_ns(stamp0_ns: u64, sim_s: f64) -> u64 {
    stamp0_ns + (sim_s * 1e9) as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_sim::{Init, run_episodes, scripted_for};

    fn episodes(count: usize) -> (Scenario, Vec<Episode>) {
        let scenario = Scenario::resolve("homing").unwrap();
        let mut policy = scripted_for(&scenario);
        let eps = run_episodes(&scenario, &mut policy, count, 3, &Init::Random, true).unwrap();
        (scenario, eps)
    }

    #[test]
    fn episodes_follow_each_other_one_pose_period_apart() {
        let (scenario, eps) = episodes(3);
        let flights: Vec<Flight> = Timeline::new(&scenario, &eps)
            .collect::<anyhow::Result<_>>()
            .unwrap();
        assert_eq!(flights.len(), 3);
        assert_eq!(flights[0].start_s, 0.0);
        for pair in flights.windows(2) {
            let last = pair[0].samples().last().unwrap().0;
            assert!((pair[1].start_s - last - EPISODE_GAP_S).abs() < 1e-9);
            assert_eq!(pair[1].index, pair[0].index + 1);
        }
        for f in &flights {
            let times: Vec<f64> = f.samples().map(|(t, _)| t).collect();
            assert!(times.windows(2).all(|w| w[1] > w[0]));
            assert!(f.samples().all(|(_, p)| p.len() == scenario.n_agents()));
        }
    }

    #[test]
    fn an_episode_without_cells_is_an_error() {
        let (scenario, mut eps) = episodes(1);
        eps[0].cells = None;
        let err = Timeline::new(&scenario, &eps).next().unwrap().unwrap_err();
        assert!(err.to_string().contains("cells were not recorded"));
    }

    #[test]
    fn stamps_count_from_the_first_episode() {
        assert_eq!(stamp_ns(1_000, 0.0), 1_000);
        assert_eq!(stamp_ns(1_000, 1.5), 1_500_001_000);
    }
}
