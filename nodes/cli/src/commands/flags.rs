//! What several commands share: where a bag's robot poses come from
//! ([`PoseSourceArgs`]), `--quiet`, and the value parsers of the flags (a
//! number parsed and kept when it lies within the flag's bounds, with an error
//! that names the bounds).

use std::fmt::Display;
use std::str::FromStr;

use clap::Args;
use swarm_ingest::PoseSource;
use swarm_msgs::topics::POSE_PATTERN;

/// Where robot poses come from in a bag.
#[derive(Debug, Args, Clone)]
pub struct PoseSourceArgs {
    /// PoseStamped topics of the robots; `*` names the robot. A pose-bearing
    /// type other than PoseStamped is read through the schema stored in the bag.
    #[arg(long, default_value = POSE_PATTERN)]
    pub topics: String,
    /// Read robots from `/tf` instead: child frames matching this pattern (e.g. `cf*`).
    #[arg(long, conflicts_with = "odom")]
    pub tf: Option<String>,
    /// Read robots from Odometry topics matching this pattern (e.g. `/cf*/odom`).
    #[arg(long, conflicts_with = "poses")]
    pub odom: Option<String>,
    /// Read robots from a NamedPoseArray topic instead, as
    /// motion_capture_tracking publishes `/poses`: every named rigid body in it
    /// is a robot. A message of named poses of another type is read through
    /// the schema stored in the bag.
    #[arg(long, value_name = "TOPIC", conflicts_with = "tf")]
    pub poses: Option<String>,
}

impl From<PoseSourceArgs> for PoseSource {
    fn from(a: PoseSourceArgs) -> Self {
        PoseSource::from_flags(a.topics, a.tf, a.odom, a.poses)
    }
}

/// `--quiet`: no progress lines from here on (warnings and errors stay).
pub(crate) fn quiet_logs(quiet: bool) {
    if quiet {
        crate::logging::hide_progress();
    }
}

/// Parses `text` as a number and keeps it when `within` holds; else the error
/// is the number followed by `outside`. A `text` that is no number is "not
/// `a_number`".
fn number<T: FromStr + Display>(
    text: &str,
    a_number: &str,
    within: impl FnOnce(&T) -> bool,
    outside: &str,
) -> Result<T, String> {
    let v: T = text
        .parse()
        .map_err(|_| format!("`{text}` is not {a_number}"))?;
    if within(&v) {
        Ok(v)
    } else {
        Err(format!("{v} {outside}"))
    }
}

/// Seconds in [0, 86400].
pub(crate) fn non_negative_seconds(text: &str) -> Result<f64, String> {
    number(
        text,
        "a number of seconds",
        |v: &f64| v.is_finite() && (0.0..=86_400.0).contains(v),
        "is not in [0, 86400] seconds",
    )
}

/// Simulated seconds per wall second, in [0.01, 10000].
pub(crate) fn time_scale(text: &str) -> Result<f64, String> {
    number(
        text,
        "a number",
        |v: &f64| v.is_finite() && (0.01..=10_000.0).contains(v),
        "is not in [0.01, 10000]",
    )
}

/// A probability, in [0, 1].
pub(crate) fn probability(text: &str) -> Result<f64, String> {
    number(
        text,
        "a number",
        |v: &f64| (0.0..=1.0).contains(v),
        "is not a probability in [0, 1]",
    )
}

/// Any positive finite number (of seconds, or of MB).
pub(crate) fn positive_seconds_any(text: &str) -> Result<f64, String> {
    number(
        text,
        "a number",
        |v: &f64| v.is_finite() && *v > 0.0,
        "is not a positive number of seconds",
    )
}

/// A probability as `f32`, in [0, 1].
pub(crate) fn unit_interval(text: &str) -> Result<f32, String> {
    number(
        text,
        "a number",
        |v: &f32| (0.0..=1.0).contains(v),
        "is outside [0, 1]",
    )
}

/// Seconds in (0, 3600] (or a positive rate up to 3600).
pub(crate) fn positive_seconds(text: &str) -> Result<f64, String> {
    number(
        text,
        "a number",
        |v: &f64| v.is_finite() && *v > 0.0 && *v <= 3600.0,
        "is not in (0, 3600] seconds",
    )
}

/// A grid size `WxH`, each side 2 to 1024 cells (as a scenario allows).
/// A point `X,Y` in metres, each finite and within 10 km.
pub(crate) fn origin(text: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y] = parts[..] else {
        return Err(format!("`{text}` is not X,Y (metres, e.g. -1.5,-1.5)"));
    };
    let metres = |v: &str| {
        number(
            v,
            "a number of metres",
            |m: &f64| m.is_finite() && m.abs() <= 10_000.0,
            "is not a finite number of metres within 10 km",
        )
    };
    Ok([metres(x)?, metres(y)?])
}

pub(crate) fn grid_size(text: &str) -> Result<(u16, u16), String> {
    let side = |t: &str| {
        t.trim()
            .parse::<u16>()
            .ok()
            .filter(|n| (2..=1024).contains(n))
    };
    match text.split_once(['x', 'X']) {
        Some((w, h)) => match (side(w), side(h)) {
            (Some(w), Some(h)) => Ok((w, h)),
            _ => Err(format!("`{text}`: each side must be 2 to 1024 cells")),
        },
        None => Err(format!("`{text}` is not a grid size like 10x10")),
    }
}

/// A memory cue by name (`--memory`).
pub(crate) fn memory_cue(text: &str) -> Result<swarm_sim::MemoryCue, String> {
    swarm_sim::MemoryCue::from_name(text.trim()).ok_or_else(|| {
        let names: Vec<&str> = swarm_sim::MemoryCue::ALL.iter().map(|c| c.name()).collect();
        format!("`{text}` is not a memory cue; use {}", names.join(", "))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_bounds() {
        assert_eq!(non_negative_seconds("0"), Ok(0.0));
        assert_eq!(
            non_negative_seconds("x").unwrap_err(),
            "`x` is not a number of seconds"
        );
        assert_eq!(
            non_negative_seconds("-1").unwrap_err(),
            "-1 is not in [0, 86400] seconds"
        );
        assert_eq!(time_scale("0").unwrap_err(), "0 is not in [0.01, 10000]");
        assert_eq!(
            time_scale("inf").unwrap_err(),
            "inf is not in [0.01, 10000]"
        );
        assert_eq!(
            probability("NaN").unwrap_err(),
            "NaN is not a probability in [0, 1]"
        );
        assert_eq!(unit_interval("1.5").unwrap_err(), "1.5 is outside [0, 1]");
        assert_eq!(unit_interval("0.25"), Ok(0.25));
        assert_eq!(
            positive_seconds_any("0").unwrap_err(),
            "0 is not a positive number of seconds"
        );
        assert_eq!(positive_seconds_any("1e9"), Ok(1e9));
        assert_eq!(
            positive_seconds("3600.5").unwrap_err(),
            "3600.5 is not in (0, 3600] seconds"
        );
        assert_eq!(positive_seconds("y").unwrap_err(), "`y` is not a number");
        assert_eq!(grid_size("12x9"), Ok((12, 9)));
        assert_eq!(
            grid_size("1x9").unwrap_err(),
            "`1x9`: each side must be 2 to 1024 cells"
        );
        assert_eq!(
            grid_size("10").unwrap_err(),
            "`10` is not a grid size like 10x10"
        );
    }
}
