//! QoS profiles as rosbag2 records them (metadata version 9).

use serde::{Deserialize, Serialize};

/// A duration in a QoS profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosTime {
    /// Seconds.
    pub sec: i64,
    /// Nanoseconds.
    pub nsec: i64,
}

/// rosbag2's value for "no limit" (the largest `rmw_time_t`).
pub const INFINITE: QosTime = QosTime {
    sec: 9_223_372_036,
    nsec: 854_775_807,
};

/// Reliability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reliability {
    /// Delivery is retried.
    Reliable,
    /// Samples may be lost.
    BestEffort,
}

/// Durability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Durability {
    /// Late joiners get nothing old.
    Volatile,
    /// Late joiners get the last samples.
    TransientLocal,
}

/// One offered QoS profile.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosProfile {
    /// `keep_last` or `keep_all`.
    pub history: String,
    /// History depth.
    pub depth: u32,
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
    /// Deadline.
    pub deadline: QosTime,
    /// Lifespan.
    pub lifespan: QosTime,
    /// `automatic` or `manual_by_topic`.
    pub liveliness: String,
    /// Liveliness lease.
    pub liveliness_lease_duration: QosTime,
    /// Whether ROS name mangling is off.
    pub avoid_ros_namespace_conventions: bool,
}

impl QosProfile {
    /// keep-last `depth`, with the given reliability and durability, no limits.
    pub fn new(reliability: Reliability, durability: Durability, depth: u32) -> Self {
        Self {
            history: "keep_last".into(),
            depth,
            reliability,
            durability,
            deadline: INFINITE,
            lifespan: INFINITE,
            liveliness: "automatic".into(),
            liveliness_lease_duration: INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }

    /// `/cf{i}/pose`: reliable, volatile, depth 10.
    pub fn pose() -> Self {
        Self::new(Reliability::Reliable, Durability::Volatile, 10)
    }

    /// `/arena/*`: reliable, transient local, depth 1.
    pub fn latched() -> Self {
        Self::new(Reliability::Reliable, Durability::TransientLocal, 1)
    }
}

/// The profiles as the YAML text rosbag2 stores in the MCAP channel metadata
/// (`offered_qos_profiles`).
pub fn to_yaml(profiles: &[QosProfile]) -> String {
    serde_yaml::to_string(profiles)
        .unwrap_or_default()
        .trim_end()
        .to_string()
}
