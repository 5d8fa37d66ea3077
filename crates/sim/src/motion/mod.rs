//! The motion layer: the paper's 3 m x 3 m Crazyflie world as a small deterministic
//! simulator.
//!
//! Each drone takes off from its start cell, flies to its goal with a
//! bounded-velocity, bounded-acceleration position controller and hovers. A safety
//! layer keeps every pair of drones (and every hovering fixed UAV) at least
//! `min_separation_m` apart and every drone inside the geofence. Four horizontal
//! range sensors (a Crazyflie multi-ranger: front +x, back -x, left +y, right -y;
//! drones keep yaw 0) see the arena walls, other drones and fixed UAVs.
//!
//! The world is stepped at a fixed physics rate and never reads a clock:
//! `time_scale` is only read by the nodes that pace it against wall time.
//!
//! By concern: `config` holds the settings, `grid` maps cells to metres, `control`
//! places drones, sets goals and steps the position controller, `safety` keeps
//! separation and the geofence, `sensors` reads the range sensors and `fly` flies
//! a whole control-layer trajectory.

mod config;
mod control;
mod fly;
mod grid;
mod safety;
mod sensors;
#[cfg(test)]
mod tests;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

pub use config::MotionConfig;
pub use fly::{Trace, fly_cells, ticks_for};
pub use grid::GridMap;

use crate::env::Cell;
use crate::scenario::Scenario;

/// What a drone is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Climbing to hover height above its start.
    TakingOff,
    /// Flying to (or hovering at) its goal.
    Flying,
}

/// One drone's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Drone {
    /// Position, metres.
    pub position: Vector3<f64>,
    /// Velocity, m/s.
    pub velocity: Vector3<f64>,
    /// Where it is flying to, metres (inside the geofence).
    pub goal: Vector3<f64>,
    /// What it is doing.
    pub phase: Phase,
}

/// The result of asking a drone to fly somewhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalOutcome {
    /// The goal actually set.
    pub goal: Vector3<f64>,
    /// Whether the request lay outside the geofence and was moved inside it.
    pub clamped: bool,
}

/// Why a request to the motion layer was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// No such drone.
    #[error("no drone {drone}: the world has {count}")]
    NoDrone {
        /// The index asked for.
        drone: usize,
        /// How many there are.
        count: usize,
    },
    /// A goal with a NaN or infinite coordinate.
    #[error("goal for drone {drone} (counted from 0) is not finite: ({x}, {y}, {z})")]
    NonFiniteGoal {
        /// The drone.
        drone: usize,
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// z.
        z: f64,
    },
    /// Start cells that cannot hold the swarm.
    #[error("start cells: {0}")]
    BadStart(String),
}

/// A fixed entity as the motion layer sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Body {
    position: Vector3<f64>,
    blocks: bool,
}

/// Where the fixed entities of `scenario` stand in the world frame (metres):
/// their cells' centres, at their kind's height. The swarm publishes them on
/// `/arena/entities`, and a recorded pool writes the same.
pub fn entity_positions(scenario: &Scenario) -> Vec<[f64; 3]> {
    let map = GridMap::of(scenario);
    let z = scenario
        .entities
        .kind
        .height_m(scenario.motion.hover_height_m);
    scenario
        .entity_cells()
        .map(|c| {
            let (x, y) = map.centre(c);
            [x, y, z]
        })
        .collect()
}

/// The drones of a swarm (or its twin) in the continuous world.
#[derive(Debug, Clone)]
pub struct MotionWorld {
    config: MotionConfig,
    map: GridMap,
    drones: Vec<Drone>,
    fixed: Vec<Body>,
    ticks: u64,
}

impl MotionWorld {
    /// An empty world for `scenario`; call [`MotionWorld::reset`] to place drones.
    pub fn new(scenario: &Scenario) -> Self {
        let map = GridMap::of(scenario);
        let config = scenario.motion.clone();
        let blocks = scenario.entities.kind.blocks_flight();
        let fixed = entity_positions(scenario)
            .into_iter()
            .map(|[x, y, z]| Body {
                position: Vector3::new(x, y, z),
                blocks,
            })
            .collect();
        Self {
            config,
            map,
            drones: Vec::new(),
            fixed,
            ticks: 0,
        }
    }

    /// The settings.
    pub fn config(&self) -> &MotionConfig {
        &self.config
    }
    /// The grid mapping.
    pub fn map(&self) -> &GridMap {
        &self.map
    }
    /// The drones.
    pub fn drones(&self) -> &[Drone] {
        &self.drones
    }
    /// Simulated seconds since the last reset.
    pub fn time_s(&self) -> f64 {
        self.ticks as f64 * self.config.dt_s()
    }

    /// Positions of every drone but `drone`, in id order.
    fn other_drones(&self, drone: usize) -> impl Iterator<Item = Vector3<f64>> + Clone + '_ {
        self.drones
            .iter()
            .enumerate()
            .filter(move |(j, _)| *j != drone)
            .map(|(_, d)| d.position)
    }

    /// The smallest distance between two drone centres, metres (infinite with
    /// fewer than two drones).
    pub fn min_pair_distance(&self) -> f64 {
        let mut best = f64::INFINITY;
        for (i, a) in self.drones.iter().enumerate() {
            for b in &self.drones[i + 1..] {
                best = best.min((a.position - b.position).norm());
            }
        }
        best
    }

    /// The cell under each drone.
    pub fn cells(&self) -> Vec<Cell> {
        self.drones
            .iter()
            .filter_map(|d| self.map.cell_of(d.position.x, d.position.y))
            .collect()
    }
}
