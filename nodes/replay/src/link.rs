//! The ROS side of replay: the goal publishers ([`GoalPublisher`], per drone
//! or one array for the swarm), and the [`Link`] that reads the twin's (and
//! the live swarm's) poses and resends the goals every 100 ms.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use ros2_client::{Publisher, Subscription};
use swarm_msgs::builtin_interfaces::Time;
use swarm_msgs::diagnostic_msgs::DiagnosticArray;
use swarm_msgs::geometry_msgs::{Point, Pose, PoseArray, PoseStamped};
use swarm_msgs::std_msgs::Header;
use swarm_msgs::topics::{
    MARKERS_TOPIC, METRICS_TOPIC, WORLD_FRAME, goal_topic, pose_message, pose_topic,
    swarm_goal_topic, twin_pose_topic,
};
use swarm_msgs::visualization_msgs::MarkerArray;
use swarm_ros as ros;
use swarm_sim::{Cell, GridMap};

use crate::GoalMode;

/// Where the goals go: a topic per drone, or one for the swarm.
pub enum GoalPublisher {
    /// `{namespace}/cf{i}/goal_pose`.
    PerDrone(Vec<Publisher<PoseStamped>>),
    /// `{namespace}/goals`.
    Swarm(Box<Publisher<PoseArray>>),
}

impl GoalPublisher {
    /// Publishers for `n` drones under `ns`.
    pub fn new(
        node: &mut ros2_client::Node,
        ns: &str,
        n: usize,
        how: GoalMode,
    ) -> anyhow::Result<Self> {
        let qos = ros::reliable(10);
        Ok(match how {
            GoalMode::PerDrone => Self::PerDrone(
                (0..n)
                    .map(|i| ros::publisher::<PoseStamped>(node, &goal_topic(ns, i), &qos))
                    .collect::<anyhow::Result<_>>()?,
            ),
            GoalMode::Swarm => Self::Swarm(Box::new(ros::publisher::<PoseArray>(
                node,
                &swarm_goal_topic(ns),
                &qos,
            )?)),
        })
    }

    /// Publishes `goals` (drone `i`'s at `i`), stamped now; returns how many
    /// goals went out.
    pub fn publish(&self, goals: &[Vector3<f64>]) -> u64 {
        let stamp = ros::now_ns();
        match self {
            Self::PerDrone(publishers) => publishers
                .iter()
                .zip(goals)
                .filter(|(p, g)| p.publish(pose_message(stamp, g.x, g.y, g.z)).is_ok())
                .count() as u64,
            Self::Swarm(publisher) => {
                let array = PoseArray {
                    header: Header {
                        stamp: Time::from_nanos(stamp),
                        frame_id: WORLD_FRAME.into(),
                    },
                    poses: goals
                        .iter()
                        .map(|g| Pose {
                            position: Point {
                                x: g.x,
                                y: g.y,
                                z: g.z,
                            },
                            ..Pose::default()
                        })
                        .collect(),
                };
                if publisher.publish(array).is_ok() {
                    goals.len() as u64
                } else {
                    0
                }
            }
        }
    }
}

/// The ROS side: goal publishers, pose subscriptions, metrics and markers.
pub(crate) struct Link {
    goals: GoalPublisher,
    twin: Vec<Subscription<PoseStamped>>,
    live: Vec<Subscription<PoseStamped>>,
    /// `/compare/metrics`.
    pub metrics: Publisher<DiagnosticArray>,
    /// `/viz/markers`.
    pub markers: Publisher<MarkerArray>,
    /// Where each twin drone was last heard of.
    pub twin_at: Vec<Option<Vector3<f64>>>,
    /// Where each live drone was last heard of (`--live`).
    pub live_at: Vec<Option<Vector3<f64>>>,
    current_goals: Vec<Vector3<f64>>,
    /// Goals published so far.
    pub published: u64,
    /// When the current goals go out again (every 100 ms, however the waits
    /// between are cut).
    next_beat: Instant,
    stop: Arc<AtomicBool>,
}

/// Takes every pose waiting on `subs` into `at` (the newest finite one wins).
fn drain(subs: &[Subscription<PoseStamped>], at: &mut [Option<Vector3<f64>>]) {
    for (sub, slot) in subs.iter().zip(at.iter_mut()) {
        while let Ok(Some((msg, _))) = sub.take() {
            let p = msg.pose.position;
            if p.x.is_finite() && p.y.is_finite() && p.z.is_finite() {
                *slot = Some(Vector3::new(p.x, p.y, p.z));
            }
        }
    }
}

/// The cells the drones stand in (none until every drone is heard of and on
/// the grid).
pub(crate) fn cells_of(map: &GridMap, at: &[Option<Vector3<f64>>]) -> Option<Vec<Cell>> {
    at.iter()
        .map(|p| p.and_then(|p| map.cell_of(p.x, p.y)))
        .collect()
}

impl Link {
    /// The link of `n` drones under `ns` on `node`: goals as `how` says, the
    /// twin's poses, the live swarm's too where `live`; `stop` is set on
    /// SIGINT/SIGTERM.
    pub fn open(
        node: &mut ros2_client::Node,
        ns: &str,
        n: usize,
        (how, live): (GoalMode, bool),
        stop: Arc<AtomicBool>,
    ) -> anyhow::Result<Self> {
        let qos = ros::reliable(10);
        Ok(Self {
            goals: GoalPublisher::new(node, ns, n, how)?,
            twin: (0..n)
                .map(|i| ros::subscription::<PoseStamped>(node, &twin_pose_topic(ns, i), &qos))
                .collect::<anyhow::Result<_>>()?,
            live: if live {
                (0..n)
                    .map(|i| ros::subscription::<PoseStamped>(node, &pose_topic(i), &qos))
                    .collect::<anyhow::Result<_>>()?
            } else {
                Vec::new()
            },
            metrics: ros::publisher::<DiagnosticArray>(node, METRICS_TOPIC, &qos)?,
            markers: ros::publisher::<MarkerArray>(node, MARKERS_TOPIC, &qos)?,
            twin_at: vec![None; n],
            live_at: vec![None; n],
            current_goals: Vec::new(),
            published: 0,
            next_beat: Instant::now(),
            stop,
        })
    }

    /// Whether SIGINT/SIGTERM asked replay to stop.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Publishes `goals` now and keeps resending them every 100 ms.
    pub fn send_goals(&mut self, goals: &[Vector3<f64>]) {
        self.current_goals.clear();
        self.current_goals.extend_from_slice(goals);
        self.republish();
    }

    /// Publishes the current goals again.
    fn republish(&mut self) {
        self.published += self.goals.publish(&self.current_goals);
        self.next_beat = Instant::now() + Duration::from_millis(100);
    }

    /// Waits `wall`, reading poses and resending the goals every 100 ms.
    pub async fn wait(&mut self, wall: Duration) {
        let end = Instant::now() + wall;
        loop {
            drain(&self.twin, &mut self.twin_at);
            drain(&self.live, &mut self.live_at);
            let now = Instant::now();
            if now >= end || self.stopped() {
                return;
            }
            if now >= self.next_beat && !self.current_goals.is_empty() {
                self.republish();
            }
            let nap = end
                .min(self.next_beat)
                .saturating_duration_since(now)
                .min(Duration::from_millis(20));
            tokio::time::sleep(nap.max(Duration::from_micros(200))).await;
        }
    }
}
