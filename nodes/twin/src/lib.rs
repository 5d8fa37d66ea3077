//! `swarmtwin twin`: the twin swarm. Drones of the motion layer take off from
//! seeded start cells and fly to the goals that arrive on
//! `{namespace}/cf{i}/goal_pose` (or all at once, as a PoseArray on
//! `{namespace}/goals`); the node publishes `{namespace}/cf{i}/pose` at
//! the pose rate of simulated time. A goal outside the geofence is clamped and
//! logged, a goal with a NaN or infinite value is rejected, counted and logged,
//! and a drone whose goals stop arriving for `--watchdog` seconds holds where it
//! is until the next one.
//!
//! The goal handling is the core (`core`, no DDS); this module is the node
//! around it: the goal listeners, who wrote each goal, and the pose loop.

/// The log target of progress lines, which `--quiet` hides (warnings stay).
pub const PROGRESS: &str = concat!(module_path!(), "::progress");

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt as _;
use ros2_client::{Gid, Node, Publisher};
use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_sim::Scenario;
use swarm_sim::motion::ticks_for;
use tokio::sync::mpsc;

use swarm_msgs::topics::{goal_topic, namespace, pose_message, swarm_goal_topic, twin_pose_topic};
use swarm_ros as ros;

mod core;

pub use crate::core::{Commander, TwinCore, TwinCounts, start_cells};

/// What `swarmtwin twin` flies.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Scenario name or file.
    pub scenario: String,
    /// Namespace of the twin's topics.
    pub namespace: String,
    /// Simulated seconds per wall second.
    pub time_scale: f64,
    /// Wall seconds without a goal after which a drone holds where it is.
    pub watchdog_s: f64,
    /// The only node whose goals the twin obeys, or `any`.
    pub commander: String,
    /// Seed of the cells the drones start from.
    pub seed: u64,
    /// Stop after this many wall seconds.
    pub duration_s: Option<f64>,
}

struct Goal {
    drone: usize,
    msg: PoseStamped,
    from: Gid,
}

/// What the goal listeners pass on: a goal, or a swarm goal array of the wrong
/// length (with its length).
enum Incoming {
    Goal(Goal),
    BadArray(usize),
}

async fn listen_swarm(
    sub: ros2_client::Subscription<PoseArray>,
    drones: usize,
    tx: mpsc::UnboundedSender<Incoming>,
) {
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    while let Some(item) = stream.next().await {
        let sent = match item {
            Ok((msg, info)) if msg.poses.len() == drones => {
                let from = info.publisher_gid();
                msg.poses.iter().enumerate().all(|(drone, pose)| {
                    let msg = PoseStamped {
                        header: msg.header.clone(),
                        pose: *pose,
                    };
                    tx.send(Incoming::Goal(Goal { drone, msg, from })).is_ok()
                })
            }
            Ok((msg, _)) => tx.send(Incoming::BadArray(msg.poses.len())).is_ok(),
            Err(e) => {
                log::warn!("a swarm goal array did not decode: {e:?}");
                true
            }
        };
        if !sent {
            break;
        }
    }
}

async fn listen(
    sub: ros2_client::Subscription<PoseStamped>,
    drone: usize,
    tx: mpsc::UnboundedSender<Incoming>,
) {
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    while let Some(item) = stream.next().await {
        match item {
            Ok((msg, info)) => {
                let from = info.publisher_gid();
                if tx.send(Incoming::Goal(Goal { drone, msg, from })).is_err() {
                    break;
                }
            }
            Err(e) => log::warn!("a goal for cf{} did not decode: {e:?}", drone + 1),
        }
    }
}

/// Which node wrote each goal: writer GIDs to node names, from the
/// `ros_discovery_info` every ROS 2 participant publishes.
#[derive(Debug, Default, Clone)]
pub struct Writers {
    names: Arc<Mutex<HashMap<Gid, String>>>,
}

/// `rmw_dds_common/msg/NodeEntitiesInfo`, the fields we read.
#[derive(serde::Deserialize)]
struct NodeWriters {
    node_namespace: String,
    node_name: String,
    writer_gid_seq: Vec<Gid>,
}

impl Writers {
    fn learn(&self, info: &ros2_client::entities_info::ParticipantEntitiesInfo) {
        let Ok(mut names) = self.names.lock() else {
            return;
        };
        for node in info.nodes() {
            // NodeEntitiesInfo keeps its writers private; its serde form is the
            // .msg's fields.
            let Ok(parsed) =
                serde_json::to_value(node).and_then(serde_json::from_value::<NodeWriters>)
            else {
                continue;
            };
            let ns = parsed.node_namespace.trim_end_matches('/');
            let name = format!("{ns}/{}", parsed.node_name);
            for gid in parsed.writer_gid_seq {
                names.insert(gid, name.clone());
            }
        }
    }

    /// The node that owns writer `gid`, when discovery has said.
    pub fn name_of(&self, gid: &Gid) -> Option<String> {
        self.names.lock().ok().and_then(|n| n.get(gid).cloned())
    }
}

/// `swarmtwin twin`.
pub fn run(args: &Settings) -> anyhow::Result<()> {
    let scenario = Scenario::resolve(&args.scenario)?;
    let ns = namespace(&args.namespace)?;
    let commander = Commander::parse(&args.commander)?;
    let runtime = ros::runtime()?;
    let counts = runtime.block_on(serve(&scenario, &ns, commander, args))?;
    log::info!(target: crate::PROGRESS,
        "stopped: {} goals ({} clamped), {} rejected, {} unauthorised, {} holds, {} poses published",
        counts.goals,
        counts.clamped,
        counts.rejected,
        counts.unauthorised,
        counts.holds,
        counts.poses
    );

    Ok(())
}

/// The twin's topics: a pose publisher per drone and the goals from both goal
/// listeners.
struct Topics {
    poses: Vec<Publisher<PoseStamped>>,
    goals: mpsc::UnboundedReceiver<Incoming>,
}

/// Publishes each drone's pose on `{ns}/cf{i}/pose` and listens for its goals on
/// `{ns}/cf{i}/goal_pose` and for the swarm's on `{ns}/goals`.
fn open_topics(node: &mut Node, ns: &str, n: usize) -> anyhow::Result<Topics> {
    let poses: Vec<_> = (0..n)
        .map(|i| ros::publisher::<PoseStamped>(node, &twin_pose_topic(ns, i), &ros::reliable(10)))
        .collect::<anyhow::Result<_>>()?;
    let (tx, goals) = mpsc::unbounded_channel();
    for i in 0..n {
        let sub = ros::subscription::<PoseStamped>(node, &goal_topic(ns, i), &ros::reliable(10))?;
        tokio::spawn(listen(sub, i, tx.clone()));
    }
    let swarm = ros::subscription::<PoseArray>(node, &swarm_goal_topic(ns), &ros::reliable(10))?;
    tokio::spawn(listen_swarm(swarm, n, tx.clone()));
    drop(tx);
    Ok(Topics { poses, goals })
}

/// Who wrote each goal, learned from `ros_discovery_info` while one node
/// commands (no lookups otherwise).
fn learn_writers(
    context: &ros2_client::Context,
    node: &mut Node,
    commander: &Commander,
) -> anyhow::Result<Writers> {
    let writers = Writers::default();
    if let Commander::Node(_) = commander {
        let sub = ros::discovery_info(context, node)?;
        let learned = writers.clone();
        tokio::spawn(async move {
            let stream = sub.async_stream();
            futures::pin_mut!(stream);
            while let Some(item) = stream.next().await {
                // A sample that does not decode says nothing about who wrote what.
                if let Ok((info, _)) = item {
                    learned.learn(&info);
                }
            }
        });
    }
    Ok(writers)
}

async fn serve(
    scenario: &Scenario,
    ns: &str,
    commander: Commander,
    args: &Settings,
) -> anyhow::Result<TwinCounts> {
    let context = ros::context()?;
    let mut node = ros::node(&context, "swarmtwin_twin")?;
    let n = scenario.n_agents();
    let topics = open_topics(&mut node, ns, n)?;
    let writers = learn_writers(&context, &mut node, &commander)?;
    let starts = start_cells(scenario, args.seed);
    let twin = TwinCore::new(scenario, &starts, Duration::from_secs_f64(args.watchdog_s))?;
    log::info!(target: crate::PROGRESS,
        "{}: {n} drones on {ns}/cf*/pose, goals on {ns}/cf*/goal_pose or {ns}/goals from {}, {}x real time",
        scenario.name,
        match &commander {
            Commander::Anyone => "any node".to_string(),
            Commander::Node(name) => name.clone(),
        },
        args.time_scale
    );

    let flight = Flight {
        twin,
        topics,
        commander,
        writers,
    };
    Ok(flight.fly(args).await)
}

/// The pose loop's state: the core, the topics and who may command.
struct Flight {
    twin: TwinCore,
    topics: Topics,
    commander: Commander,
    writers: Writers,
}

impl Flight {
    /// Publishes the poses every pose period of simulated time (paced by
    /// `--time-scale`), applies the goals that arrived and advances the world,
    /// until SIGINT, SIGTERM or `--duration`.
    async fn fly(mut self, args: &Settings) -> TwinCounts {
        let config = self.twin.world.config().clone();
        let per_pose = ticks_for(&config, 1.0 / config.pose_rate_hz).max(1);
        let pose_period_s = per_pose as f64 * config.dt_s();
        let stop = ros::shutdown_signal();
        tokio::pin!(stop);
        let wall0 = Instant::now();
        let stamp0 = ros::now_ns();
        let deadline = args.duration_s.map(Duration::from_secs_f64);
        let mut sample = 0u64;
        loop {
            let sim_s = sample as f64 * pose_period_s;
            self.publish_poses(stamp0 + (sim_s * 1e9) as u64);
            sample += 1;
            let due =
                wall0 + Duration::from_secs_f64(sample as f64 * pose_period_s / args.time_scale);
            tokio::select! {
                () = tokio::time::sleep_until(tokio::time::Instant::from_std(due)) => {}
                () = &mut stop => break,
            }
            if deadline.is_some_and(|d| wall0.elapsed() >= d) {
                break;
            }
            let now = Instant::now();
            self.take_goals(now);
            self.twin.watch(now);
            self.twin.world.advance(per_pose);
        }
        self.twin.counts
    }

    /// Publishes every drone's position stamped `stamp` (ns).
    fn publish_poses(&mut self, stamp: u64) {
        for (drone, publisher) in self.topics.poses.iter().enumerate() {
            let p = self.twin.world.drones()[drone].position;
            if publisher
                .publish(pose_message(stamp, p.x, p.y, p.z))
                .is_ok()
            {
                self.twin.counts.poses += 1;
            }
        }
    }

    /// Applies (or drops) every goal that arrived since the last period.
    fn take_goals(&mut self, now: Instant) {
        while let Ok(incoming) = self.topics.goals.try_recv() {
            match incoming {
                Incoming::Goal(goal) => {
                    let writers = &self.writers;
                    self.twin.command(
                        &self.commander,
                        goal.drone,
                        &goal.msg,
                        || writers.name_of(&goal.from),
                        now,
                    );
                }
                Incoming::BadArray(poses) => self.twin.bad_array(poses),
            }
        }
    }
}
