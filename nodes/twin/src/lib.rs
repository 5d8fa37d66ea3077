//! `swarmtwin twin`: the twin swarm. Drones of the motion layer take off from
//! seeded start cells and fly to the goals that arrive on
//! `{namespace}/cf{i}/goal_pose` (or all at once, as a PoseArray on
//! `{namespace}/goals`); the node publishes `{namespace}/cf{i}/pose` at
//! the pose rate of simulated time. A goal outside the geofence is clamped and
//! logged, a goal with a NaN or infinite value is rejected, counted and logged,
//! and a drone whose goals stop arriving for `--watchdog` seconds holds where it
//! is until the next one.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt as _;
use nalgebra::Vector3;
use ros2_client::Gid;
use serde::Serialize;
use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_sim::motion::ticks_for;
use swarm_sim::{Cell, MotionWorld, Rng, Scenario, VecEnv};
use tokio::sync::mpsc;

use swarm_msgs::topics::{goal_topic, namespace, pose_message, swarm_goal_topic, twin_pose_topic};
use swarm_ros as ros;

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
    /// No progress lines on stderr.
    pub quiet: bool,
}

/// Distinct free start cells drawn with `seed`, as the control layer draws them.
pub fn start_cells(scenario: &Scenario, seed: u64) -> Vec<Cell> {
    let mut env = VecEnv::new(scenario, 1);
    env.reset_random(&mut [Rng::new(seed)]);
    (0..env.n_agents()).map(|a| env.cell(0, a)).collect()
}

/// What the twin counted, printed when it stops.
#[derive(Debug, Default, Clone, Serialize)]
pub struct TwinCounts {
    /// Goals accepted (inside the geofence or clamped into it).
    pub goals: u64,
    /// Goals moved inside the geofence.
    pub clamped: u64,
    /// Goals refused: a NaN or infinite value.
    pub rejected: u64,
    /// Goals dropped: not from the commanding node.
    pub unauthorised: u64,
    /// Times a drone started holding because goals stopped.
    pub holds: u64,
    /// Poses published.
    pub poses: u64,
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
                eprintln!("twin: warning: a swarm goal array did not decode: {e:?}");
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
            Err(e) => eprintln!(
                "twin: warning: a goal for cf{} did not decode: {e:?}",
                drone + 1
            ),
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

/// Who may command the twin.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Commander {
    /// Goals from every publisher.
    Anyone,
    /// Goals only from writers of the node with this fully qualified name.
    Node(String),
}

impl Commander {
    /// `any`, or a node name (`swarmtwin_replay` and `/swarmtwin_replay` are one).
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        if text == "any" {
            return Ok(Self::Anyone);
        }
        let name = if text.starts_with('/') {
            text.to_string()
        } else {
            format!("/{text}")
        };
        let ok = name.len() > 1
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'/'));
        if !ok {
            anyhow::bail!(
                "--commander `{text}` is not a node name (e.g. /swarmtwin_replay) or `any`"
            );
        }
        Ok(Self::Node(name))
    }
}

/// The twin's state between pose periods: goals applied, watchdog, counters.
pub struct TwinCore {
    /// The motion layer.
    pub world: MotionWorld,
    last_goal: Vec<Option<Instant>>,
    holding: Vec<bool>,
    watchdog: Duration,
    /// Counters.
    pub counts: TwinCounts,
}

impl TwinCore {
    /// A twin over `scenario` with drones taking off from `starts`.
    pub fn new(scenario: &Scenario, starts: &[Cell], watchdog: Duration) -> anyhow::Result<Self> {
        let mut world = MotionWorld::new(scenario);
        world.reset(starts)?;
        let n = starts.len();
        Ok(Self {
            world,
            last_goal: vec![None; n],
            holding: vec![false; n],
            watchdog,
            counts: TwinCounts::default(),
        })
    }

    /// Drops a goal from a node that may not command the twin.
    pub fn unauthorised(&mut self, drone: usize, from: Option<&str>, allowed: &str) {
        self.counts.unauthorised += 1;
        let c = self.counts.unauthorised;
        if c <= 5 || c.is_power_of_two() {
            eprintln!(
                "twin: warning: ignored a goal for cf{} from {}: only {allowed} commands this twin (--commander) ({c} ignored so far)",
                drone + 1,
                from.unwrap_or("a node discovery has not named yet")
            );
        }
    }

    /// Refuses a swarm goal array that does not hold one pose per drone.
    pub fn bad_array(&mut self, poses: usize) {
        self.counts.rejected += 1;
        let c = self.counts.rejected;
        if c <= 5 || c.is_power_of_two() {
            eprintln!(
                "twin: warning: rejected a swarm goal array of {poses} poses: this twin flies {} drones, one pose each, in order ({c} rejected so far)",
                self.last_goal.len()
            );
        }
    }

    /// Applies one goal for `drone` received at `now`.
    pub fn goal(&mut self, drone: usize, msg: &PoseStamped, now: Instant) {
        let p = msg.pose.position;
        let name = format!("cf{}", drone + 1);
        match self.world.set_goal(drone, Vector3::new(p.x, p.y, p.z)) {
            Ok(outcome) => {
                self.counts.goals += 1;
                if outcome.clamped {
                    self.counts.clamped += 1;
                    let c = self.counts.clamped;
                    if c <= 5 || c.is_power_of_two() {
                        eprintln!(
                            "twin: warning: goal ({:.2}, {:.2}, {:.2}) for {name} lies outside the geofence; clamped to ({:.2}, {:.2}, {:.2}) ({c} clamped so far)",
                            p.x, p.y, p.z, outcome.goal.x, outcome.goal.y, outcome.goal.z
                        );
                    }
                }
                self.last_goal[drone] = Some(now);
                self.holding[drone] = false;
            }
            Err(e) => {
                self.counts.rejected += 1;
                let c = self.counts.rejected;
                if c <= 5 || c.is_power_of_two() {
                    eprintln!(
                        "twin: warning: rejected a goal for {name}: {} ({c} rejected so far)",
                        match e {
                            swarm_sim::motion::MotionError::NonFiniteGoal { x, y, z, .. } =>
                                format!("not finite: ({x}, {y}, {z})"),
                            other => other.to_string(),
                        }
                    );
                }
            }
        }
    }

    /// Holds every drone whose goals stopped for longer than the watchdog.
    pub fn watch(&mut self, now: Instant) {
        let mut started = Vec::new();
        for drone in 0..self.last_goal.len() {
            let Some(last) = self.last_goal[drone] else {
                continue;
            };
            if self.holding[drone] || now.duration_since(last) < self.watchdog {
                continue;
            }
            let here = self.world.drones()[drone].position;
            let hold = Vector3::new(here.x, here.y, self.world.drones()[drone].goal.z);
            if self.world.set_goal(drone, hold).is_ok() {
                self.holding[drone] = true;
                self.counts.holds += 1;
                started.push((drone, here));
            }
        }
        // One line however many drones stop at once (a hundred when replay ends).
        match started.as_slice() {
            [] => {}
            [(drone, here)] => eprintln!(
                "twin: cf{}: no goal for {:.1} s; holding at ({:.2}, {:.2})",
                drone + 1,
                self.watchdog.as_secs_f64(),
                here.x,
                here.y
            ),
            many => {
                let mut names: Vec<String> = many
                    .iter()
                    .take(5)
                    .map(|(d, _)| format!("cf{}", d + 1))
                    .collect();
                if many.len() > 5 {
                    names.push(format!("and {} more", many.len() - 5));
                }
                eprintln!(
                    "twin: {} drones ({}): no goal for {:.1} s; holding where they are",
                    many.len(),
                    names.join(", "),
                    self.watchdog.as_secs_f64()
                );
            }
        }
    }

    /// Whether `drone` is holding for lack of goals.
    pub fn holding(&self, drone: usize) -> bool {
        self.holding[drone]
    }
}

/// `swarmtwin twin`.
pub fn run(args: &Settings) -> anyhow::Result<()> {
    let scenario = Scenario::resolve(&args.scenario)?;
    let ns = namespace(&args.namespace)?;
    let commander = Commander::parse(&args.commander)?;
    let runtime = ros::runtime()?;
    let counts = runtime.block_on(serve(&scenario, &ns, commander, args))?;
    if !args.quiet {
        eprintln!(
            "twin: stopped: {} goals ({} clamped), {} rejected, {} unauthorised, {} holds, {} poses published",
            counts.goals,
            counts.clamped,
            counts.rejected,
            counts.unauthorised,
            counts.holds,
            counts.poses
        );
    }
    Ok(())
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
    let poses: Vec<_> = (0..n)
        .map(|i| {
            ros::publisher::<PoseStamped>(&mut node, &twin_pose_topic(ns, i), &ros::reliable(10))
        })
        .collect::<anyhow::Result<_>>()?;
    let (tx, mut rx) = mpsc::unbounded_channel();
    for i in 0..n {
        let sub =
            ros::subscription::<PoseStamped>(&mut node, &goal_topic(ns, i), &ros::reliable(10))?;
        tokio::spawn(listen(sub, i, tx.clone()));
    }
    let swarm =
        ros::subscription::<PoseArray>(&mut node, &swarm_goal_topic(ns), &ros::reliable(10))?;
    tokio::spawn(listen_swarm(swarm, n, tx.clone()));
    drop(tx);
    let writers = Writers::default();
    if let Commander::Node(_) = &commander {
        let spinner = node
            .spinner()
            .map_err(|e| anyhow::anyhow!("starting the node's spinner: {e:?}"))?;
        tokio::spawn(async move {
            let _ = spinner.spin().await;
        });
        if let Some(events) = node.status_receiver() {
            let learned = writers.clone();
            tokio::spawn(async move {
                while let Ok(event) = events.recv().await {
                    if let ros2_client::NodeEvent::ParticipantEntities(info) = event {
                        learned.learn(&info);
                    }
                }
            });
        }
    }
    let starts = start_cells(scenario, args.seed);
    let mut twin = TwinCore::new(scenario, &starts, Duration::from_secs_f64(args.watchdog_s))?;
    let config = twin.world.config().clone();
    let per_pose = ticks_for(&config, 1.0 / config.pose_rate_hz).max(1);
    let pose_period_s = per_pose as f64 * config.dt_s();
    if !args.quiet {
        eprintln!(
            "twin {}: {n} drones on {ns}/cf*/pose, goals on {ns}/cf*/goal_pose or {ns}/goals from {}, {}x real time",
            scenario.name,
            match &commander {
                Commander::Anyone => "any node".to_string(),
                Commander::Node(name) => name.clone(),
            },
            args.time_scale
        );
    }
    let stop = ros::shutdown_signal();
    tokio::pin!(stop);
    let wall0 = Instant::now();
    let stamp0 = ros::now_ns();
    let deadline = args.duration_s.map(Duration::from_secs_f64);
    let mut sample = 0u64;
    loop {
        let sim_s = sample as f64 * pose_period_s;
        for (drone, publisher) in poses.iter().enumerate() {
            let p = twin.world.drones()[drone].position;
            let stamp = stamp0 + (sim_s * 1e9) as u64;
            if publisher
                .publish(pose_message(stamp, p.x, p.y, p.z))
                .is_ok()
            {
                twin.counts.poses += 1;
            }
        }
        sample += 1;
        let due = wall0 + Duration::from_secs_f64(sample as f64 * pose_period_s / args.time_scale);
        tokio::select! {
            () = tokio::time::sleep_until(tokio::time::Instant::from_std(due)) => {}
            () = &mut stop => break,
        }
        if deadline.is_some_and(|d| wall0.elapsed() >= d) {
            break;
        }
        let now = Instant::now();
        while let Ok(incoming) = rx.try_recv() {
            let goal = match incoming {
                Incoming::Goal(goal) => goal,
                Incoming::BadArray(poses) => {
                    twin.bad_array(poses);
                    continue;
                }
            };
            match &commander {
                Commander::Anyone => twin.goal(goal.drone, &goal.msg, now),
                Commander::Node(allowed) => {
                    let from = writers.name_of(&goal.from);
                    if from.as_deref() == Some(allowed.as_str()) {
                        twin.goal(goal.drone, &goal.msg, now);
                    } else {
                        twin.unauthorised(goal.drone, from.as_deref(), allowed);
                    }
                }
            }
        }
        twin.watch(now);
        twin.world.advance(per_pose);
    }
    Ok(twin.counts)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario() -> Scenario {
        Scenario::resolve("aggregation").unwrap()
    }

    #[test]
    fn a_swarm_goal_array_of_the_wrong_length_is_rejected() {
        let s = Scenario::resolve("aggregation").unwrap();
        let starts = start_cells(&s, 1);
        let mut twin = TwinCore::new(&s, &starts, Duration::from_millis(500)).unwrap();
        let before: Vec<_> = twin.world.drones().iter().map(|d| d.goal).collect();
        twin.bad_array(2);
        assert_eq!(twin.counts.rejected, 1);
        assert_eq!(twin.counts.goals, 0);
        let after: Vec<_> = twin.world.drones().iter().map(|d| d.goal).collect();
        assert_eq!(before, after, "no drone was sent anywhere");
    }

    #[test]
    fn goals_are_clamped_rejected_and_held() {
        let s = scenario();
        let starts = start_cells(&s, 3);
        let mut twin = TwinCore::new(&s, &starts, Duration::from_millis(500)).unwrap();
        let t0 = Instant::now();
        let mut far = pose_message(0, 50.0, 1.0, 0.5);
        twin.goal(0, &far, t0);
        assert_eq!(twin.counts.clamped, 1);
        assert!(twin.world.drones()[0].goal.x < s.motion.arena_x_m);
        far.pose.position.y = f64::NAN;
        twin.goal(1, &far, t0);
        assert_eq!(twin.counts.rejected, 1);
        assert!(twin.world.drones()[1].goal.iter().all(|v| v.is_finite()));
        // Goals keep arriving for drone 0 until 0.4 s, then stop.
        twin.watch(t0 + Duration::from_millis(400));
        assert!(!twin.holding(0));
        twin.world.advance(200);
        twin.watch(t0 + Duration::from_millis(600));
        assert!(twin.holding(0));
        let d = &twin.world.drones()[0];
        assert!((d.goal.x - d.position.x).abs() < 1e-9, "holds where it is");
        assert_eq!(twin.counts.holds, 1);
        // Drone 1 never had a goal: it is not held by the watchdog.
        assert!(!twin.holding(1));
    }
}
