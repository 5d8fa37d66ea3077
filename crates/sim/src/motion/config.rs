//! The motion layer's settings (the `[motion]` table of a scenario file) and
//! their checks.

use serde::{Deserialize, Serialize};

/// Motion-layer settings, the `[motion]` table of a scenario file; every field has
/// the default of the paper's Webots world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionConfig {
    /// Arena size along x, metres.
    pub arena_x_m: f64,
    /// Arena size along y, metres.
    pub arena_y_m: f64,
    /// Where the arena's corner of least x and y lies in the world frame,
    /// metres: `[0, 0]` (the default) for an arena from the origin,
    /// `[-1.5, -1.5]` for Crazyswarm2's 3 m arena centred on it. Cell `(i, j)`
    /// is centred at `origin + ((i + 0.5) * cell_x, (j + 0.5) * cell_y)`.
    #[serde(skip_serializing_if = "is_origin")]
    pub arena_origin_m: [f64; 2],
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
            arena_origin_m: [0.0, 0.0],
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

/// Whether an arena's corner is the world's origin (not written to a file).
fn is_origin(origin: &[f64; 2]) -> bool {
    *origin == [0.0, 0.0]
}

/// A field's name and what is wrong with its value.
type FieldProblem = (String, String);

/// The first of `fields` whose value fails `ok`, with "must be a finite number
/// `rule`".
fn check_each(
    fields: &[(&str, f64)],
    ok: impl Fn(f64) -> bool,
    rule: &str,
) -> Result<(), FieldProblem> {
    for &(field, value) in fields {
        if !ok(value) {
            return Err((
                field.into(),
                format!("{value}; must be a finite number {rule}"),
            ));
        }
    }
    Ok(())
}

impl MotionConfig {
    /// Checks the settings for a `width` x `height` grid; the error names the field.
    pub fn validate(&self, width: u16, height: u16) -> Result<(), (String, String)> {
        self.check_signs()?;
        self.check_rates()?;
        self.check_geometry(width, height)
    }

    /// Every field finite; all but `takeoff_s` and `geofence_margin_m` also > 0.
    fn check_signs(&self) -> Result<(), FieldProblem> {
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
        check_each(&positive, |v| v.is_finite() && v > 0.0, "> 0")?;
        let anywhere = [
            ("arena_origin_m[0]", self.arena_origin_m[0]),
            ("arena_origin_m[1]", self.arena_origin_m[1]),
        ];
        check_each(&anywhere, f64::is_finite, "(metres)")?;
        let non_negative = [
            ("takeoff_s", self.takeoff_s),
            ("geofence_margin_m", self.geofence_margin_m),
        ];
        check_each(&non_negative, |v| v.is_finite() && v >= 0.0, ">= 0")
    }

    /// The pose rate divides the physics rate, and the control period and the
    /// take-off are whole numbers of physics steps.
    fn check_rates(&self) -> Result<(), FieldProblem> {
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
        Ok(())
    }

    /// Neighbouring cells can both be held, the ceiling is above the hover
    /// height, and the geofence leaves room in the border cells.
    fn check_geometry(&self, width: u16, height: u16) -> Result<(), FieldProblem> {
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

    /// The arena in the world frame: `(min x, max x, min y, max y)`, metres.
    pub fn arena_bounds(&self) -> [f64; 4] {
        let [x, y] = self.arena_origin_m;
        [x, x + self.arena_x_m, y, y + self.arena_y_m]
    }

    /// Physics step, seconds.
    pub fn dt_s(&self) -> f64 {
        1.0 / self.physics_rate_hz
    }
}
