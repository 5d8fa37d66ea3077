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

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::env::Cell;
use crate::scenario::Scenario;

/// Motion-layer settings, the `[motion]` table of a scenario file; every field has
/// the default of the paper's Webots world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionConfig {
    /// Arena size along x, metres.
    pub arena_x_m: f64,
    /// Arena size along y, metres.
    pub arena_y_m: f64,
    /// Hover height, metres.
    pub hover_height_m: f64,
    /// Simulated seconds per control step.
    pub control_period_s: f64,
    /// Simulated seconds allowed for take-off before the first control step.
    pub takeoff_s: f64,
    /// Physics steps per simulated second.
    pub physics_rate_hz: f64,
    /// Pose samples per simulated second (what `/cf{i}/pose` publishes).
    pub pose_rate_hz: f64,
    /// Horizontal speed limit, m/s.
    pub max_speed_m_s: f64,
    /// Vertical speed limit, m/s.
    pub max_vertical_speed_m_s: f64,
    /// Acceleration limit, m/s^2.
    pub max_accel_m_s2: f64,
    /// Position-controller gain, 1/s (velocity command = gain x position error).
    pub position_gain_per_s: f64,
    /// Minimum distance kept between drone centres (and to hovering fixed UAVs), m.
    pub min_separation_m: f64,
    /// How far inside the arena walls the geofence lies, m.
    pub geofence_margin_m: f64,
    /// Geofence ceiling, m.
    pub ceiling_m: f64,
    /// Radius of a drone's body, as the range sensors see it, m.
    pub body_radius_m: f64,
    /// Range-sensor maximum, m (a reading of this value means nothing in range).
    pub ranger_max_m: f64,
    /// Simulated seconds per wall-clock second when a node paces the world; 1 is
    /// real time. The simulation itself is stepped, so results do not depend on it.
    pub time_scale: f64,
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            arena_x_m: 3.0,
            arena_y_m: 3.0,
            hover_height_m: 0.5,
            control_period_s: 6.0,
            takeoff_s: 3.0,
            physics_rate_hz: 100.0,
            pose_rate_hz: 20.0,
            max_speed_m_s: 0.5,
            max_vertical_speed_m_s: 0.5,
            max_accel_m_s2: 2.0,
            position_gain_per_s: 2.0,
            min_separation_m: 0.2,
            geofence_margin_m: 0.05,
            ceiling_m: 1.5,
            body_radius_m: 0.05,
            ranger_max_m: 4.0,
            time_scale: 1.0,
        }
    }
}

impl MotionConfig {
    /// Checks the settings for a `width` x `height` grid; the error names the field.
    pub fn validate(&self, width: u16, height: u16) -> Result<(), (String, String)> {
        let positive = [
            ("arena_x_m", self.arena_x_m),
            ("arena_y_m", self.arena_y_m),
            ("hover_height_m", self.hover_height_m),
            ("control_period_s", self.control_period_s),
            ("physics_rate_hz", self.physics_rate_hz),
            ("pose_rate_hz", self.pose_rate_hz),
            ("max_speed_m_s", self.max_speed_m_s),
            ("max_vertical_speed_m_s", self.max_vertical_speed_m_s),
            ("max_accel_m_s2", self.max_accel_m_s2),
            ("position_gain_per_s", self.position_gain_per_s),
            ("min_separation_m", self.min_separation_m),
            ("ceiling_m", self.ceiling_m),
            ("body_radius_m", self.body_radius_m),
            ("ranger_max_m", self.ranger_max_m),
            ("time_scale", self.time_scale),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err((
                    field.into(),
                    format!("{value}; must be a finite number > 0"),
                ));
            }
        }
        for (field, value) in [
            ("takeoff_s", self.takeoff_s),
            ("geofence_margin_m", self.geofence_margin_m),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err((
                    field.into(),
                    format!("{value}; must be a finite number >= 0"),
                ));
            }
        }
        if self.pose_rate_hz > self.physics_rate_hz {
            return Err((
                "pose_rate_hz".into(),
                format!(
                    "{} Hz is faster than physics_rate_hz ({} Hz)",
                    self.pose_rate_hz, self.physics_rate_hz
                ),
            ));
        }
        let whole = |x: f64| (x - x.round()).abs() < 1e-6 && x.round() >= 1.0;
        if !whole(self.physics_rate_hz / self.pose_rate_hz) {
            return Err((
                "pose_rate_hz".into(),
                format!(
                    "{} Hz does not divide physics_rate_hz ({} Hz) into whole steps",
                    self.pose_rate_hz, self.physics_rate_hz
                ),
            ));
        }
        for (field, seconds) in [
            ("control_period_s", self.control_period_s),
            ("takeoff_s", self.takeoff_s),
        ] {
            let ticks = seconds * self.physics_rate_hz;
            if (ticks - ticks.round()).abs() > 1e-6 {
                return Err((
                    field.into(),
                    format!(
                        "{seconds} s is not a whole number of physics steps at {} Hz",
                        self.physics_rate_hz
                    ),
                ));
            }
        }
        let cell = (self.arena_x_m / f64::from(width)).min(self.arena_y_m / f64::from(height));
        if cell < self.min_separation_m {
            return Err((
                "min_separation_m".into(),
                format!(
                    "{} m exceeds the {cell:.3} m cell size: neighbouring cells could never both be held; enlarge arena_x_m/arena_y_m",
                    self.min_separation_m
                ),
            ));
        }
        if self.ceiling_m < self.hover_height_m {
            return Err((
                "ceiling_m".into(),
                format!("{} m is below hover_height_m", self.ceiling_m),
            ));
        }
        if 2.0 * self.geofence_margin_m >= cell {
            return Err((
                "geofence_margin_m".into(),
                format!(
                    "{} m leaves no room in the border cells ({cell:.3} m)",
                    self.geofence_margin_m
                ),
            ));
        }
        Ok(())
    }

    /// Physics step, seconds.
    pub fn dt_s(&self) -> f64 {
        1.0 / self.physics_rate_hz
    }
}

/// Maps grid cells to metres and back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridMap {
    /// Cells along x.
    pub width: u16,
    /// Cells along y.
    pub height: u16,
    /// Cell size along x, metres.
    pub cell_x_m: f64,
    /// Cell size along y, metres.
    pub cell_y_m: f64,
}

impl GridMap {
    /// The mapping of a scenario: cell size = arena / grid.
    pub fn of(scenario: &Scenario) -> Self {
        let m = &scenario.motion;
        Self {
            width: scenario.grid.width,
            height: scenario.grid.height,
            cell_x_m: m.arena_x_m / f64::from(scenario.grid.width),
            cell_y_m: m.arena_y_m / f64::from(scenario.grid.height),
        }
    }

    /// The centre of `cell`, metres: `((x + 0.5) * cell, (y + 0.5) * cell)`.
    pub fn centre(&self, cell: Cell) -> (f64, f64) {
        (
            (f64::from(cell.x) + 0.5) * self.cell_x_m,
            (f64::from(cell.y) + 0.5) * self.cell_y_m,
        )
    }

    /// Whether `cell` lies on the grid.
    pub fn contains(&self, cell: Cell) -> bool {
        cell.x >= 0 && cell.y >= 0 && cell.x < self.width as i16 && cell.y < self.height as i16
    }

    /// The cell containing (x, y) metres, clamped onto the grid; `None` for a
    /// non-finite position.
    pub fn cell_of(&self, x_m: f64, y_m: f64) -> Option<Cell> {
        if !(x_m.is_finite() && y_m.is_finite()) {
            return None;
        }
        let cx = (x_m / self.cell_x_m)
            .floor()
            .clamp(0.0, f64::from(self.width - 1));
        let cy = (y_m / self.cell_y_m)
            .floor()
            .clamp(0.0, f64::from(self.height - 1));
        Some(Cell::new(cx as i16, cy as i16))
    }
}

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
        let kind = scenario.entities.kind;
        let fixed = scenario
            .entities
            .cells
            .iter()
            .map(|c| {
                let (x, y) = map.centre(Cell::new(c[0] as i16, c[1] as i16));
                Body {
                    position: Vector3::new(x, y, kind.height_m(config.hover_height_m)),
                    blocks: kind.blocks_flight(),
                }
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

    /// Puts one landed drone at the centre of each start cell, taking off.
    pub fn reset(&mut self, starts: &[Cell]) -> Result<(), MotionError> {
        for (i, c) in starts.iter().enumerate() {
            if c.x < 0 || c.y < 0 || c.x >= self.map.width as i16 || c.y >= self.map.height as i16 {
                return Err(MotionError::BadStart(format!(
                    "drone {i} at ({}, {}) is off the grid",
                    c.x, c.y
                )));
            }
            if starts[..i].contains(c) {
                return Err(MotionError::BadStart(format!(
                    "drones share cell ({}, {})",
                    c.x, c.y
                )));
            }
        }
        let hover = self.config.hover_height_m;
        self.drones = starts
            .iter()
            .map(|&c| {
                let (x, y) = self.map.centre(c);
                Drone {
                    position: Vector3::new(x, y, 0.0),
                    velocity: Vector3::zeros(),
                    goal: Vector3::new(x, y, hover),
                    phase: Phase::TakingOff,
                }
            })
            .collect();
        self.ticks = 0;
        Ok(())
    }

    /// Sends drone `drone` to the centre of `cell` at hover height; over a cell
    /// where a fixed UAV hovers (which the control layer lets agents enter) it
    /// hovers above that UAV, clear of the separation distance, so that the cell
    /// under it is still the cell the control layer holds.
    pub fn set_goal_cell(&mut self, drone: usize, cell: Cell) -> Result<GoalOutcome, MotionError> {
        let goal = self.goal_position(cell);
        self.set_goal(drone, goal)
    }

    /// Where [`MotionWorld::set_goal_cell`] sends a drone for `cell`, metres (what
    /// a replay node publishes as the goal pose).
    pub fn goal_position(&self, cell: Cell) -> Vector3<f64> {
        let (x, y) = self.map.centre(cell);
        let mut z = self.config.hover_height_m;
        let occupied = self.fixed.iter().any(|b| {
            b.blocks && (b.position.x - x).abs() < 1e-9 && (b.position.y - y).abs() < 1e-9
        });
        if occupied {
            z = (z + self.config.min_separation_m + 0.05).min(self.config.ceiling_m);
        }
        Vector3::new(x, y, z)
    }

    /// Sends drone `drone` to `goal` (metres); a goal outside the geofence is moved
    /// to the nearest point inside it, and the outcome says so.
    pub fn set_goal(
        &mut self,
        drone: usize,
        goal: Vector3<f64>,
    ) -> Result<GoalOutcome, MotionError> {
        let count = self.drones.len();
        if drone >= count {
            return Err(MotionError::NoDrone { drone, count });
        }
        if !goal.iter().all(|v| v.is_finite()) {
            return Err(MotionError::NonFiniteGoal {
                drone,
                x: goal.x,
                y: goal.y,
                z: goal.z,
            });
        }
        let inside = self.clamp_to_geofence(goal);
        self.drones[drone].goal = inside;
        Ok(GoalOutcome {
            goal: inside,
            clamped: inside != goal,
        })
    }

    fn clamp_to_geofence(&self, p: Vector3<f64>) -> Vector3<f64> {
        let c = &self.config;
        let m = c.geofence_margin_m;
        Vector3::new(
            p.x.clamp(m, c.arena_x_m - m),
            p.y.clamp(m, c.arena_y_m - m),
            p.z.clamp(0.0, c.ceiling_m),
        )
    }

    /// Advances the world by one physics step.
    pub fn step(&mut self) {
        let c = &self.config;
        let dt = c.dt_s();
        let sep = c.min_separation_m;
        for i in 0..self.drones.len() {
            let drone = &self.drones[i];
            let p = drone.position;
            let mut error = drone.goal - p;
            if drone.phase == Phase::TakingOff {
                error.x = 0.0;
                error.y = 0.0;
            }
            let mut wanted = error * c.position_gain_per_s;
            let horizontal = wanted.xy().norm();
            if horizontal > c.max_speed_m_s {
                let scale = c.max_speed_m_s / horizontal;
                wanted.x *= scale;
                wanted.y *= scale;
            }
            wanted.z = wanted
                .z
                .clamp(-c.max_vertical_speed_m_s, c.max_vertical_speed_m_s);
            let mut dv = wanted - drone.velocity;
            let dv_max = c.max_accel_m_s2 * dt;
            if dv.norm() > dv_max {
                dv *= dv_max / dv.norm();
            }
            let mut v = drone.velocity + dv;

            // Safety layer: never close in on another drone or a hovering fixed UAV
            // inside the separation distance.
            let obstacles = self
                .drones
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, d)| d.position)
                .chain(self.fixed.iter().filter(|b| b.blocks).map(|b| b.position));
            let mut violated = false;
            for q in obstacles.clone() {
                let to = q - p;
                let dist = to.norm();
                if (p + v * dt - q).norm() < sep && dist > 1e-9 {
                    let u = to / dist;
                    let closing = v.dot(&u);
                    if closing > 0.0 {
                        v -= u * closing;
                    }
                }
            }
            for q in obstacles {
                let now = (p - q).norm();
                let next = (p + v * dt - q).norm();
                violated |= next < sep && next < now;
            }
            if violated {
                v = Vector3::zeros();
            }

            // Geofence.
            let mut next = p + v * dt;
            let inside = self.clamp_to_geofence(next);
            for k in 0..3 {
                if inside[k] != next[k] {
                    v[k] = 0.0;
                }
            }
            next = inside;

            let drone = &mut self.drones[i];
            drone.position = next;
            drone.velocity = v;
            if drone.phase == Phase::TakingOff && (drone.position.z - c.hover_height_m).abs() < 0.05
            {
                drone.phase = Phase::Flying;
            }
        }
        self.ticks += 1;
    }

    /// Advances the world by `ticks` physics steps.
    pub fn advance(&mut self, ticks: u64) {
        for _ in 0..ticks {
            self.step();
        }
    }

    /// The four horizontal range readings of drone `drone`, metres from its centre:
    /// front (+x), back (-x), left (+y), right (-y). Walls, other drones and fixed
    /// UAVs at the ray's height are seen; `ranger_max_m` means nothing in range.
    pub fn ranges(&self, drone: usize) -> Result<[f64; 4], MotionError> {
        let count = self.drones.len();
        let Some(me) = self.drones.get(drone) else {
            return Err(MotionError::NoDrone { drone, count });
        };
        let c = &self.config;
        let p = me.position;
        let r = c.body_radius_m;
        let walls = [c.arena_x_m - p.x, p.x, c.arena_y_m - p.y, p.y];
        let dirs: [(usize, f64); 4] = [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)];
        let bodies = self
            .drones
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != drone)
            .map(|(_, d)| d.position)
            .chain(self.fixed.iter().map(|b| b.position));
        let mut out = [0.0; 4];
        for (k, (axis, sign)) in dirs.iter().enumerate() {
            let mut best = walls[k].max(0.0);
            for q in bodies.clone() {
                let d = q - p;
                let along = d[*axis] * sign;
                let lateral_sq = d.norm_squared() - d[*axis] * d[*axis];
                if along > 0.0 && lateral_sq <= r * r {
                    best = best.min((along - (r * r - lateral_sq).sqrt()).max(0.0));
                }
            }
            out[k] = best.min(c.ranger_max_m);
        }
        Ok(out)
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

/// Drone positions sampled at the pose rate while flying a cell sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Drones.
    pub n_drones: usize,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Simulated time of each sample, seconds from the reset.
    pub times_s: Vec<f64>,
    /// `[sample * n_drones + drone]`.
    pub positions: Vec<Vector3<f64>>,
}

impl Trace {
    /// Position of `drone` at sample `sample`.
    pub fn at(&self, sample: usize, drone: usize) -> Vector3<f64> {
        self.positions[sample * self.n_drones + drone]
    }
}

/// How many physics ticks a span of simulated seconds takes.
pub fn ticks_for(config: &MotionConfig, seconds: f64) -> u64 {
    (seconds * config.physics_rate_hz).round().max(0.0) as u64
}

/// Flies a control-layer trajectory: `cells[0]` are the start cells, `cells[k]` the
/// cells after control step `k`. Drones take off for `takeoff_s`, then the goal of
/// step `k` is set at `takeoff_s + (k - 1) * control_period_s`, so at
/// `takeoff_s + k * control_period_s` every drone hovers over `cells[k]`.
/// Returns poses sampled at `pose_rate_hz` up to the end of the last step.
pub fn fly_cells(world: &mut MotionWorld, cells: &[Vec<Cell>]) -> Result<Trace, MotionError> {
    let Some(start) = cells.first() else {
        return Err(MotionError::BadStart("no cells to fly".into()));
    };
    world.reset(start)?;
    let n = start.len();
    let c = world.config().clone();
    let per_pose = ticks_for(&c, 1.0 / c.pose_rate_hz).max(1);
    let takeoff = ticks_for(&c, c.takeoff_s);
    let period = ticks_for(&c, c.control_period_s).max(1);
    let total = takeoff + period * (cells.len() as u64 - 1);
    let mut trace = Trace {
        n_drones: n,
        rate_hz: c.physics_rate_hz / per_pose as f64,
        times_s: Vec::new(),
        positions: Vec::new(),
    };
    let mut tick = 0u64;
    loop {
        if tick.is_multiple_of(per_pose) {
            trace.times_s.push(tick as f64 * c.dt_s());
            trace
                .positions
                .extend(world.drones().iter().map(|d| d.position));
        }
        if tick >= total {
            break;
        }
        if tick >= takeoff && (tick - takeoff).is_multiple_of(period) {
            let k = ((tick - takeoff) / period + 1) as usize;
            if let Some(goals) = cells.get(k) {
                if goals.len() != n {
                    return Err(MotionError::BadStart(format!(
                        "step {k} has {} cells for {n} drones",
                        goals.len()
                    )));
                }
                for (i, &cell) in goals.iter().enumerate() {
                    world.set_goal_cell(i, cell)?;
                }
            }
        }
        world.step();
        tick += 1;
    }
    Ok(trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(name: &str) -> MotionWorld {
        MotionWorld::new(&Scenario::resolve(name).unwrap())
    }

    fn hovering(name: &str, cells: &[(i16, i16)]) -> MotionWorld {
        let mut w = world(name);
        let starts: Vec<Cell> = cells.iter().map(|&(x, y)| Cell::new(x, y)).collect();
        w.reset(&starts).unwrap();
        let t = ticks_for(w.config(), w.config().takeoff_s);
        w.advance(t);
        w
    }

    #[test]
    fn takes_off_to_hover_height() {
        let w = hovering("homing", &[(1, 1)]);
        let d = &w.drones()[0];
        assert_eq!(d.phase, Phase::Flying);
        assert!((d.position.z - 0.5).abs() < 0.02, "{}", d.position.z);
    }

    #[test]
    fn reaches_the_goal_cell_within_one_control_period_and_hovers() {
        let mut w = hovering("homing", &[(1, 1)]);
        w.set_goal_cell(0, Cell::new(2, 1)).unwrap();
        let period = ticks_for(w.config(), w.config().control_period_s);
        w.advance(period);
        let (gx, gy) = w.map().centre(Cell::new(2, 1));
        let goal = Vector3::new(gx, gy, 0.5);
        let d = &w.drones()[0];
        assert!((d.position - goal).norm() < 0.02, "{:?}", d.position);
        // And it stays there.
        w.advance(period);
        assert!((w.drones()[0].position - goal).norm() < 0.02);
    }

    #[test]
    fn goals_outside_the_geofence_are_clamped() {
        let mut w = hovering("homing", &[(0, 0)]);
        let out = w.set_goal(0, Vector3::new(-1.0, 5.0, 9.0)).unwrap();
        assert!(out.clamped);
        assert_eq!(out.goal, Vector3::new(0.05, 2.95, 1.5));
        assert!(w.set_goal(0, Vector3::new(f64::NAN, 0.0, 0.0)).is_err());
        assert!(matches!(
            w.set_goal(3, out.goal),
            Err(MotionError::NoDrone { .. })
        ));
    }

    #[test]
    fn head_on_drones_keep_their_separation() {
        let mut w = hovering("homing", &[(2, 5), (6, 5)]);
        w.set_goal_cell(0, Cell::new(6, 5)).unwrap();
        w.set_goal_cell(1, Cell::new(2, 5)).unwrap();
        let mut closest = f64::INFINITY;
        for _ in 0..2_000 {
            w.step();
            closest = closest.min(w.min_pair_distance());
        }
        assert!(closest >= 0.2 - 1e-9, "closest {closest}");
    }

    #[test]
    fn range_readings_match_the_geometry() {
        // Drone 0 at cell (1, 1) = (0.45, 0.45); drone 1 at (4, 1) = (1.35, 0.45).
        let w = hovering("homing", &[(1, 1), (4, 1)]);
        let p = w.drones()[0].position;
        let q = w.drones()[1].position;
        let r = w.ranges(0).unwrap();
        let front = (q.x - p.x) - 0.05;
        assert!((r[0] - front).abs() < 0.02, "front {r:?}");
        assert!((r[1] - p.x).abs() < 1e-9, "back {r:?}");
        assert!((r[2] - (3.0 - p.y)).abs() < 1e-9, "left {r:?}");
        assert!((r[3] - p.y).abs() < 1e-9, "right {r:?}");
    }

    #[test]
    fn active_uavs_are_seen_and_avoided() {
        // Aggregation: an active UAV hovers at (2, 7). Fly into its cell.
        let mut w = hovering("aggregation", &[(1, 7)]);
        let r = w.ranges(0).unwrap();
        let (ux, uy) = w.map().centre(Cell::new(2, 7));
        let (px, _) = w.map().centre(Cell::new(1, 7));
        assert!((r[0] - (ux - px - 0.05)).abs() < 0.02, "{r:?}");
        w.set_goal_cell(0, Cell::new(2, 7)).unwrap();
        let uav = Vector3::new(ux, uy, 0.5);
        let mut closest = f64::INFINITY;
        for _ in 0..600 {
            w.step();
            closest = closest.min((w.drones()[0].position - uav).norm());
        }
        assert!(
            closest >= 0.2 - 1e-6,
            "came within {closest} of the hovering UAV"
        );
        // Within one control period it hovers above the UAV, in the UAV's cell.
        let p = w.drones()[0].position;
        assert_eq!(w.map().cell_of(p.x, p.y), Some(Cell::new(2, 7)), "{p:?}");
    }

    #[test]
    fn fly_cells_samples_each_cell_at_its_step() {
        let mut w = world("homing");
        let cells: Vec<Vec<Cell>> = vec![
            vec![Cell::new(0, 0), Cell::new(5, 5)],
            vec![Cell::new(1, 0), Cell::new(5, 6)],
            vec![Cell::new(1, 1), Cell::new(5, 6)],
        ];
        let trace = fly_cells(&mut w, &cells).unwrap();
        assert_eq!(trace.rate_hz, 20.0);
        let c = w.config().clone();
        for (k, step) in cells.iter().enumerate() {
            let t = c.takeoff_s + k as f64 * c.control_period_s;
            let sample = (t * trace.rate_hz).round() as usize;
            for (i, cell) in step.iter().enumerate() {
                let p = trace.at(sample, i);
                assert_eq!(w.map().cell_of(p.x, p.y), Some(*cell), "step {k} drone {i}");
            }
        }
        assert_eq!(trace.times_s.len(), (3.0 + 12.0) as usize * 20 + 1);
    }

    #[test]
    fn stepping_is_deterministic() {
        let run = || {
            let mut w = hovering("homing", &[(0, 0), (3, 3)]);
            w.set_goal_cell(0, Cell::new(9, 9)).unwrap();
            w.set_goal_cell(1, Cell::new(0, 0)).unwrap();
            w.advance(1_000);
            w.drones().to_vec()
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn cell_mapping_round_trips() {
        let s = Scenario::resolve("homing").unwrap();
        let map = GridMap::of(&s);
        for x in 0..10 {
            for y in 0..10 {
                let (mx, my) = map.centre(Cell::new(x, y));
                assert_eq!(map.cell_of(mx, my), Some(Cell::new(x, y)));
            }
        }
        assert_eq!(map.cell_of(f64::NAN, 0.0), None);
        assert_eq!(map.cell_of(-3.0, 99.0), Some(Cell::new(0, 9)));
    }
}
