//! The twin's core, without DDS: the cells the drones start from
//! ([`start_cells`]), who may command the twin ([`Commander`]), and the goal
//! handling between pose periods ([`TwinCore`]): goals clamped into the
//! geofence or rejected when not finite, goals from other nodes dropped, the
//! watchdog that holds a drone whose goals stopped, and the counts
//! ([`TwinCounts`]).

use std::time::{Duration, Instant};

use nalgebra::Vector3;
use serde::Serialize;
use swarm_msgs::geometry_msgs::PoseStamped;
use swarm_sim::{Cell, MotionWorld, Rng, Scenario, VecEnv};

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
            log::warn!(
                "ignored a goal for cf{} from {}: only {allowed} commands this twin (--commander) ({c} ignored so far)",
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
            log::warn!(
                "rejected a swarm goal array of {poses} poses: this twin flies {} drones, one pose each, in order ({c} rejected so far)",
                self.last_goal.len()
            );
        }
    }

    /// Applies a goal for `drone` received at `now` when `commander` allows its
    /// writer, else drops it; `from` names the writer's node (asked only when
    /// one node commands).
    pub fn command(
        &mut self,
        commander: &Commander,
        drone: usize,
        msg: &PoseStamped,
        from: impl FnOnce() -> Option<String>,
        now: Instant,
    ) {
        match commander {
            Commander::Anyone => self.goal(drone, msg, now),
            Commander::Node(allowed) => {
                let from = from();
                if from.as_deref() == Some(allowed.as_str()) {
                    self.goal(drone, msg, now);
                } else {
                    self.unauthorised(drone, from.as_deref(), allowed);
                }
            }
        }
    }

    /// Applies one goal for `drone` received at `now`.
    pub fn goal(&mut self, drone: usize, msg: &PoseStamped, now: Instant) {
        let p = msg.pose.position;
        let name = swarm_msgs::topics::drone_name(drone);
        match self.world.set_goal(drone, Vector3::new(p.x, p.y, p.z)) {
            Ok(outcome) => {
                self.counts.goals += 1;
                if outcome.clamped {
                    self.counts.clamped += 1;
                    let c = self.counts.clamped;
                    if c <= 5 || c.is_power_of_two() {
                        log::warn!(
                            "goal ({:.2}, {:.2}, {:.2}) for {name} lies outside the geofence; clamped to ({:.2}, {:.2}, {:.2}) ({c} clamped so far)",
                            p.x,
                            p.y,
                            p.z,
                            outcome.goal.x,
                            outcome.goal.y,
                            outcome.goal.z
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
                    log::warn!(
                        "rejected a goal for {name}: {} ({c} rejected so far)",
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
            [(drone, here)] => log::info!(
                "cf{}: no goal for {:.1} s; holding at ({:.2}, {:.2})",
                drone + 1,
                self.watchdog.as_secs_f64(),
                here.x,
                here.y
            ),
            many => {
                let mut names: Vec<String> = many
                    .iter()
                    .take(5)
                    .map(|(d, _)| swarm_msgs::topics::drone_name(*d))
                    .collect();
                if many.len() > 5 {
                    names.push(format!("and {} more", many.len() - 5));
                }
                log::info!(
                    "{} drones ({}): no goal for {:.1} s; holding where they are",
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

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_msgs::topics::pose_message;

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

    #[test]
    fn only_the_commander_moves_the_drones() {
        let s = scenario();
        let starts = start_cells(&s, 2);
        let mut twin = TwinCore::new(&s, &starts, Duration::from_millis(500)).unwrap();
        let commander = Commander::parse("swarmtwin_replay").unwrap();
        let goal = pose_message(0, 1.0, 1.0, 0.5);
        let t0 = Instant::now();
        twin.command(&commander, 0, &goal, || Some("/intruder".into()), t0);
        twin.command(&commander, 0, &goal, || None, t0);
        assert_eq!((twin.counts.unauthorised, twin.counts.goals), (2, 0));
        twin.command(
            &commander,
            0,
            &goal,
            || Some("/swarmtwin_replay".into()),
            t0,
        );
        assert_eq!(twin.counts.goals, 1);
        let mut asked = false;
        twin.command(
            &Commander::Anyone,
            1,
            &goal,
            || {
                asked = true;
                None
            },
            t0,
        );
        assert_eq!(twin.counts.goals, 2);
        assert!(!asked, "anyone commands: the writer is not looked up");
    }

    #[test]
    fn commanders_are_node_names_or_any() {
        assert_eq!(Commander::parse("any").unwrap(), Commander::Anyone);
        assert_eq!(
            Commander::parse("swarmtwin_replay").unwrap(),
            Commander::Node("/swarmtwin_replay".into())
        );
        assert!(Commander::parse("/").is_err());
        assert!(Commander::parse("/a b").is_err());
    }
}
