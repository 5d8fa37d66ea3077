//! Placing drones, setting their goals and stepping the bounded-velocity,
//! bounded-acceleration position controller.

use nalgebra::Vector3;

use super::{Drone, GoalOutcome, MotionError, MotionWorld, Phase};
use crate::env::Cell;

impl MotionWorld {
    /// Puts one landed drone at the centre of each start cell, taking off.
    pub fn reset(&mut self, starts: &[Cell]) -> Result<(), MotionError> {
        for (i, c) in starts.iter().enumerate() {
            if !self.map.contains(*c) {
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

    /// Advances the world by one physics step: drone by drone in id order, the
    /// controller's velocity, limited by the safety layer and the geofence.
    pub fn step(&mut self) {
        let dt = self.config.dt_s();
        let hover = self.config.hover_height_m;
        for i in 0..self.drones.len() {
            let p = self.drones[i].position;
            let v = self.commanded_velocity(&self.drones[i], dt);
            let v = self.keep_separation(i, p, v, dt);
            let (next, v) = self.fence(p, v, dt);
            let drone = &mut self.drones[i];
            drone.position = next;
            drone.velocity = v;
            if drone.phase == Phase::TakingOff && (drone.position.z - hover).abs() < 0.05 {
                drone.phase = Phase::Flying;
            }
        }
        self.ticks += 1;
    }

    /// The velocity the position controller asks of `drone` for the next `dt`
    /// seconds: gain times the position error (vertical only while taking off),
    /// within the speed limits, reached within the acceleration limit.
    fn commanded_velocity(&self, drone: &Drone, dt: f64) -> Vector3<f64> {
        let c = &self.config;
        let mut error = drone.goal - drone.position;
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
        drone.velocity + dv
    }

    /// Advances the world by `ticks` physics steps.
    pub fn advance(&mut self, ticks: u64) {
        for _ in 0..ticks {
            self.step();
        }
    }
}
