//! The safety layer: separation from other drones and hovering fixed UAVs, and
//! the geofence.

use nalgebra::Vector3;

use super::MotionWorld;

impl MotionWorld {
    /// Limits velocity `v` of drone `drone` at `p` so that it never closes in on
    /// another drone or a hovering fixed UAV inside the separation distance: the
    /// closing part is removed, and if some obstacle would still come closer inside
    /// that distance the drone stops.
    pub(super) fn keep_separation(
        &self,
        drone: usize,
        p: Vector3<f64>,
        mut v: Vector3<f64>,
        dt: f64,
    ) -> Vector3<f64> {
        let sep = self.config.min_separation_m;
        let obstacles = self
            .other_drones(drone)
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
        if violated { Vector3::zeros() } else { v }
    }

    /// The position after moving from `p` at `v` for `dt`, held inside the
    /// geofence, and the velocity with every component that the fence stopped
    /// set to 0.
    pub(super) fn fence(
        &self,
        p: Vector3<f64>,
        mut v: Vector3<f64>,
        dt: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let next = p + v * dt;
        let inside = self.clamp_to_geofence(next);
        for k in 0..3 {
            if inside[k] != next[k] {
                v[k] = 0.0;
            }
        }
        (inside, v)
    }

    /// The nearest point to `p` inside the geofence.
    pub(super) fn clamp_to_geofence(&self, p: Vector3<f64>) -> Vector3<f64> {
        let c = &self.config;
        let m = c.geofence_margin_m;
        let [x0, x1, y0, y1] = c.arena_bounds();
        Vector3::new(
            p.x.clamp(x0 + m, x1 - m),
            p.y.clamp(y0 + m, y1 - m),
            p.z.clamp(0.0, c.ceiling_m),
        )
    }
}
