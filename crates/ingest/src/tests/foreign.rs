//! A generator of foreign recordings for the tests: a swarm nobody here wrote,
//! its own controller (a random walk that never steps back to the cell it just
//! left), its own motion profile, timing and pose noise, written with
//! `BagWriter` directly as `/robot_{i}/pose`, `/tf` child frames or Odometry.

use std::path::{Path, PathBuf};

use swarm_msgs::builtin_interfaces::Time;
use swarm_msgs::geometry_msgs::{PoseStamped, Transform, TransformStamped, Vector3};
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::std_msgs::{Header, UInt32};
use swarm_msgs::tf2_msgs::TFMessage;
use swarm_msgs::topics::EPISODE_TOPIC;
use swarm_sim::{Cell, Rng};

use swarm_bags::{BagWriter, QosProfile, TopicId, WriterOptions};

/// How the robots move between cells after a goal.
#[derive(Debug, Clone, Copy)]
pub enum Profile {
    /// `3 s^2 - 2 s^3` of the way over this many seconds.
    Smoothstep(f64),
    /// This many metres per second.
    ConstantSpeed(f64),
    /// Crazyswarm2's go_to between rest points over this many seconds: the
    /// septic `35 s^4 - 84 s^5 + 70 s^6 - 20 s^7` (no speed, acceleration or
    /// jerk at either end).
    Poly7(f64),
}

/// What lies between episodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Between {
    /// No pose for this many seconds; the next episode starts elsewhere.
    Pause(f64),
    /// The next episode's first pose follows at once, elsewhere (a reset).
    Reset,
    /// The next episode starts at once where the last one ended.
    Continue,
}

/// How the poses are published.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Topics {
    /// `/robot_{i}/pose`, PoseStamped.
    Poses,
    /// `/tf`, one TFMessage per sample with child frames `robot_{i}`.
    Tf,
    /// `/robot_{i}/odom`, Odometry.
    Odometry,
}

/// A foreign swarm and how it was recorded.
#[derive(Debug, Clone)]
pub struct Foreign {
    pub robots: usize,
    pub grid: (i16, i16),
    pub cell_m: f64,
    pub period_s: f64,
    /// Seconds from an episode's start to its first goal.
    pub phase_s: f64,
    pub steps: u32,
    pub rate_hz: f64,
    pub episodes: u32,
    /// The last poses of each episode missing this many seconds before its
    /// nominal end.
    pub cut_s: f64,
    pub markers: bool,
    pub between: Between,
    pub topics: Topics,
    pub profile: Profile,
    /// Standard deviation of each coordinate, metres.
    pub noise_m: f64,
    /// The robots move only on every `every`-th goal (and stay on the others).
    pub every: u32,
    /// No pose of any robot from this many seconds after each episode's
    /// start, for this many seconds (a dropout of the recording).
    pub dropout: Option<(f64, f64)>,
    /// Every episode's cells `[step][agent]` as given, instead of the
    /// controller's (then `episodes` is their number).
    pub cells: Option<Vec<Vec<Vec<Cell>>>>,
    pub seed: u64,
}

impl Default for Foreign {
    /// The user's swarm: no take-off, 4 s period, 10 Hz poses, the last pose
    /// of each episode 0.3 s early, with markers.
    fn default() -> Self {
        Self {
            robots: 3,
            grid: (10, 10),
            cell_m: 0.3,
            period_s: 4.0,
            phase_s: 0.0,
            steps: 20,
            rate_hz: 10.0,
            episodes: 4,
            cut_s: 0.3,
            markers: true,
            between: Between::Pause(5.0),
            topics: Topics::Poses,
            profile: Profile::Smoothstep(1.6),
            noise_m: 0.001,
            every: 1,
            dropout: None,
            cells: None,
            seed: 7,
        }
    }
}

/// Distinct random cells.
pub fn random_cells(rng: &mut Rng, n: usize, grid: (i16, i16)) -> Vec<Cell> {
    let mut out: Vec<Cell> = Vec::new();
    while out.len() < n {
        let c = Cell::new(
            rng.below(grid.0 as u32) as i16,
            rng.below(grid.1 as u32) as i16,
        );
        if !out.contains(&c) {
            out.push(c);
        }
    }
    out
}

/// The controller: each robot steps to a random neighbouring cell other than
/// the one it just left, or stays (one time in six, or when boxed in); no two
/// robots share a cell.
fn walk(
    rng: &mut Rng,
    start: Vec<Cell>,
    steps: u32,
    grid: (i16, i16),
    every: u32,
) -> Vec<Vec<Cell>> {
    let mut rows = vec![start.clone()];
    let mut previous = start;
    for step in 0..steps {
        let now = rows.last().cloned().unwrap_or_default();
        if step % every.max(1) != 0 {
            rows.push(now);
            continue;
        }
        let mut next: Vec<Cell> = Vec::with_capacity(now.len());
        for (i, &c) in now.iter().enumerate() {
            let options: Vec<Cell> = [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .map(|&(dx, dy)| Cell::new(c.x + dx, c.y + dy))
                .filter(|n| (0..grid.0).contains(&n.x) && (0..grid.1).contains(&n.y))
                .filter(|n| *n != previous[i] && !next.contains(n) && !now[i + 1..].contains(n))
                .collect();
            let stay = rng.below(6) == 0 || options.is_empty() || next.contains(&c);
            if stay && !next.contains(&c) {
                next.push(c);
            } else if let Some(&n) = options.get(rng.below(options.len().max(1) as u32) as usize) {
                next.push(n);
            } else {
                next.push(c);
            }
        }
        previous = now;
        rows.push(next);
    }
    rows
}

/// One pose of the recording: robot, ns, (x, y, z).
pub type ForeignPose = (usize, u64, [f64; 3]);

/// A standard normal draw (Box-Muller).
fn normal(rng: &mut Rng) -> f64 {
    let u = rng.unit_f64().max(1e-12);
    let v = rng.unit_f64();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

impl Foreign {
    fn centre(&self, c: Cell) -> [f64; 2] {
        [
            (f64::from(c.x) + 0.5) * self.cell_m,
            (f64::from(c.y) + 0.5) * self.cell_m,
        ]
    }

    /// Share of the way from one cell to the next, `u` seconds after the goal.
    fn progress(&self, u: f64, distance: f64) -> f64 {
        match self.profile {
            Profile::Smoothstep(d) => {
                let s = (u / d).clamp(0.0, 1.0);
                s * s * (3.0 - 2.0 * s)
            }
            Profile::ConstantSpeed(v) if distance > 0.0 => (u * v / distance).clamp(0.0, 1.0),
            Profile::ConstantSpeed(_) => 1.0,
            Profile::Poly7(d) => {
                let s = (u / d).clamp(0.0, 1.0);
                s.powi(4) * (35.0 - 84.0 * s + 70.0 * s * s - 20.0 * s.powi(3))
            }
        }
    }

    /// Where robot `i` is `tau` seconds after its episode's start.
    fn position(&self, cells: &[Vec<Cell>], i: usize, tau: f64) -> [f64; 2] {
        if tau < self.phase_s {
            return self.centre(cells[0][i]);
        }
        let k = ((tau - self.phase_s) / self.period_s).floor() as usize;
        if k >= self.steps as usize {
            return self.centre(cells[self.steps as usize][i]);
        }
        let (a, b) = (self.centre(cells[k][i]), self.centre(cells[k + 1][i]));
        let distance = (b[0] - a[0]).hypot(b[1] - a[1]);
        let s = self.progress(tau - self.phase_s - k as f64 * self.period_s, distance);
        [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
    }

    /// The scenario this swarm would be written as, with `motion` as its
    /// `[motion]` table (the period and take-off deliberately left wrong by
    /// the callers that test inference).
    pub fn scenario(&self, steps: u32, motion: &str) -> swarm_sim::Scenario {
        let text = format!(
            "name = \"foreign\"\n[grid]\nwidth = {}\nheight = {}\n[agents]\ncount = {}\nperception_range = 6\n[entities]\nkind = \"active_uav\"\ncells = []\n[episode]\nsteps = {steps}\n[reward]\nkind = \"aggregation\"\nthreshold = 1.5\n[motion]\narena_x_m = {}\narena_y_m = {}\n{motion}\n",
            self.grid.0,
            self.grid.1,
            self.robots,
            f64::from(self.grid.0) * self.cell_m,
            f64::from(self.grid.1) * self.cell_m,
        );
        swarm_sim::Scenario::from_toml(&text, "foreign.toml").unwrap()
    }

    /// Every pose, in time order: (robot, ns, x, y, z), with the episodes'
    /// cells and start times.
    pub fn poses(&self) -> (Vec<ForeignPose>, Vec<Vec<Vec<Cell>>>, Vec<u64>) {
        let mut rng = Rng::new(self.seed);
        let mut poses = Vec::new();
        let mut episodes = Vec::new();
        let mut starts = Vec::new();
        let dt = 1.0 / self.rate_hz;
        let mut start_s: f64 = 100.0;
        let mut last_cells: Option<Vec<Cell>> = None;
        let count = self.cells.as_ref().map_or(self.episodes as usize, Vec::len);
        for e in 0..count {
            let cells = match (&self.cells, &last_cells, self.between) {
                (Some(given), _, _) => given[e].clone(),
                (None, Some(c), Between::Continue) => {
                    walk(&mut rng, c.clone(), self.steps, self.grid, self.every)
                }
                (None, _, _) => {
                    let start = random_cells(&mut rng, self.robots, self.grid);
                    walk(&mut rng, start, self.steps, self.grid, self.every)
                }
            };
            let end = self.phase_s + f64::from(self.steps) * self.period_s - self.cut_s;
            let samples = (end / dt + 1e-9).floor() as u64;
            starts.push((start_s * 1e9).round() as u64);
            for j in 0..=samples {
                let tau = j as f64 * dt;
                if self
                    .dropout
                    .is_some_and(|(from, len)| tau >= from && tau < from + len)
                {
                    continue;
                }
                let ns = ((start_s + tau) * 1e9).round() as u64;
                for i in 0..self.robots {
                    let p = self.position(&cells, i, tau);
                    let mut noisy = [p[0], p[1], 0.8];
                    for v in &mut noisy {
                        *v += self.noise_m * normal(&mut rng);
                    }
                    poses.push((i, ns, noisy));
                }
            }
            last_cells = cells.last().cloned();
            episodes.push(cells);
            start_s += samples as f64 * dt
                + match self.between {
                    Between::Pause(s) => s,
                    Between::Reset | Between::Continue => dt,
                };
        }
        (poses, episodes, starts)
    }

    /// Writes the recording into a new bag at `dir`; returns the episodes' cells.
    pub fn write(&self, dir: &Path) -> Vec<Vec<Vec<Cell>>> {
        let (poses, episodes, starts) = self.poses();
        let mut w = BagWriter::create(dir, WriterOptions::default()).unwrap();
        let marker = w.add_topic::<UInt32>(EPISODE_TOPIC, vec![QosProfile::latched()]);
        let topics: Vec<TopicId> = (0..self.robots)
            .map(|i| match self.topics {
                Topics::Poses => w.add_topic::<PoseStamped>(
                    &format!("/robot_{i}/pose"),
                    vec![QosProfile::pose()],
                ),
                Topics::Odometry => {
                    w.add_topic::<Odometry>(&format!("/robot_{i}/odom"), vec![QosProfile::pose()])
                }
                Topics::Tf => w.add_topic::<TFMessage>("/tf", vec![QosProfile::pose()]),
            })
            .collect();
        let mut next_episode = 0;
        let mut tf = TFMessage::default();
        for (k, &(i, ns, p)) in poses.iter().enumerate() {
            if self.markers && next_episode < starts.len() && ns >= starts[next_episode] {
                w.write(
                    marker,
                    ns,
                    ns,
                    &UInt32 {
                        data: next_episode as u32,
                    },
                )
                .unwrap();
                next_episode += 1;
            }
            let header = Header {
                stamp: Time::from_nanos(ns),
                frame_id: "map".into(),
            };
            match self.topics {
                Topics::Poses => {
                    let mut m = PoseStamped {
                        header,
                        ..PoseStamped::default()
                    };
                    (m.pose.position.x, m.pose.position.y, m.pose.position.z) = (p[0], p[1], p[2]);
                    w.write(topics[i], ns, ns, &m).unwrap();
                }
                Topics::Odometry => {
                    let mut m = Odometry {
                        header,
                        ..Odometry::default()
                    };
                    m.child_frame_id = format!("robot_{i}");
                    let q = &mut m.pose.pose.position;
                    (q.x, q.y, q.z) = (p[0], p[1], p[2]);
                    w.write(topics[i], ns, ns, &m).unwrap();
                }
                Topics::Tf => {
                    tf.transforms.push(TransformStamped {
                        header,
                        child_frame_id: format!("robot_{i}"),
                        transform: Transform {
                            translation: Vector3 {
                                x: p[0],
                                y: p[1],
                                z: p[2],
                            },
                            ..Transform::default()
                        },
                    });
                    if poses.get(k + 1).is_none_or(|n| n.1 != ns) {
                        w.write(topics[0], ns, ns, &std::mem::take(&mut tf))
                            .unwrap();
                    }
                }
            }
        }
        w.finish().unwrap();
        episodes
    }
}

/// A fresh folder for a test bag (removed first if a run left one).
pub fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("swarm_bags_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}
