//! Flying a control-layer trajectory: the drones' poses sampled at the pose
//! rate while every control step's cells become goals in turn.

use nalgebra::Vector3;

use super::{MotionConfig, MotionError, MotionWorld};
use crate::env::Cell;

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
