//! The four horizontal range sensors of a Crazyflie multi-ranger.

use super::{MotionError, MotionWorld};

impl MotionWorld {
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
        let [x0, x1, y0, y1] = c.arena_bounds();
        let walls = [x1 - p.x, p.x - x0, y1 - p.y, p.y - y0];
        let dirs: [(usize, f64); 4] = [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)];
        let bodies = self
            .other_drones(drone)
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
}
