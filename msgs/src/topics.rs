//! The topic names and the frame every part of swarmtwin shares: the observed
//! swarm's (Crazyswarm2's names), the twin's under its namespace, and the
//! comparison's.
//!
//! ```
//! use swarm_msgs::topics;
//!
//! assert_eq!(topics::pose_topic(0), "/cf1/pose");
//! let ns = topics::namespace("/twin/").unwrap();
//! assert_eq!(topics::goal_topic(&ns, 2), "/twin/cf3/goal_pose");
//! assert_eq!(topics::twin_pose_topic(&ns, 0), "/twin/cf1/pose");
//! ```

use crate::builtin_interfaces::Time;
use crate::geometry_msgs::{Point, Pose, PoseArray, PoseStamped};
use crate::std_msgs::Header;

/// The frame every pose is expressed in.
pub const WORLD_FRAME: &str = "world";
/// The episode-marker topic (`std_msgs/msg/UInt32`, latched, at each reset).
pub const EPISODE_TOPIC: &str = "/arena/episode";
/// The fixed-entity topic (`geometry_msgs/msg/PoseArray`, latched).
pub const ENTITIES_TOPIC: &str = "/arena/entities";
/// Every robot's pose topic, as a pattern where `*` names the robot.
pub const POSE_PATTERN: &str = "/cf*/pose";
/// The arena's topics (entities and episode markers), as a pattern.
pub const ARENA_PATTERN: &str = "/arena/*";
/// The transform topic, for labs whose motion capture publishes TF.
pub const TF_TOPIC: &str = "/tf";
/// The comparison metrics replay publishes (`diagnostic_msgs/msg/DiagnosticArray`).
pub const METRICS_TOPIC: &str = "/compare/metrics";
/// The markers replay publishes (`visualization_msgs/msg/MarkerArray`).
pub const MARKERS_TOPIC: &str = "/viz/markers";
/// A reconstruction's progress (`diagnostic_msgs/msg/DiagnosticArray`, reliable).
pub const RECONSTRUCT_STATUS_TOPIC: &str = "/reconstruct/status";
/// The model folder a reconstruction wrote, as an absolute path
/// (`std_msgs/msg/String`, latched).
pub const RECONSTRUCT_MODEL_TOPIC: &str = "/reconstruct/model";
/// The reconstruction node's name.
pub const RECONSTRUCT_NODE: &str = "swarmtwin_reconstruct";
/// The twin's namespace unless a command says otherwise.
pub const TWIN_NAMESPACE: &str = "/twin";
/// The replay node's name; the twin obeys only this node unless told otherwise.
pub const REPLAY_NODE: &str = "swarmtwin_replay";
/// [`REPLAY_NODE`] fully qualified, as `ros2 node list` shows it and the twin's
/// `--commander` takes it.
pub const REPLAY_NODE_FQN: &str = "/swarmtwin_replay";

/// The name of robot `agent` (0-based agent index; Crazyswarm2 names from 1):
/// `cf1`, `cf2`, ...
pub fn drone_name(agent: usize) -> String {
    format!("cf{}", agent + 1)
}

/// The pose topic of robot `agent`: `/cf{agent+1}/pose`.
pub fn pose_topic(agent: usize) -> String {
    format!("/{}/pose", drone_name(agent))
}

/// `{namespace}/cf{i+1}/goal_pose`.
pub fn goal_topic(namespace: &str, agent: usize) -> String {
    format!("{namespace}/{}/goal_pose", drone_name(agent))
}

/// `{namespace}/goals`: every drone's goal in one PoseArray, `poses[i]` for
/// `cf{i+1}` (one message a tick instead of one per drone, for large swarms).
pub fn swarm_goal_topic(namespace: &str) -> String {
    format!("{namespace}/goals")
}

/// `{namespace}/cf{i+1}/pose`.
pub fn twin_pose_topic(namespace: &str, agent: usize) -> String {
    format!("{namespace}{}", pose_topic(agent))
}

/// A namespace that is not a ROS namespace.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "namespace `{0}` is not a ROS namespace: it starts with `/` and holds letters, digits, `_` and `/`, e.g. /twin"
)]
pub struct NamespaceError(pub String);

/// Checks and normalises a topic namespace: `/twin`, `/lab/twin`, or `/` for none
/// (returned as the empty string, so that names join as `{ns}/cf1/pose`).
pub fn namespace(ns: &str) -> Result<String, NamespaceError> {
    let trimmed = ns.trim_end_matches('/');
    let ok = ns.starts_with('/')
        && !trimmed.contains("//")
        && trimmed
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'/'));
    if !ok {
        return Err(NamespaceError(ns.to_string()));
    }
    Ok(trimmed.to_string())
}

/// A header stamped `stamp_ns` (nanoseconds since the epoch) in [`WORLD_FRAME`].
pub fn world_header(stamp_ns: u64) -> Header {
    Header {
        stamp: Time::from_nanos(stamp_ns),
        frame_id: WORLD_FRAME.into(),
    }
}

/// A robot's pose message: a position in [`WORLD_FRAME`], level orientation.
pub fn pose_message(stamp_ns: u64, x: f64, y: f64, z: f64) -> PoseStamped {
    PoseStamped {
        header: world_header(stamp_ns),
        pose: Pose {
            position: Point { x, y, z },
            ..Pose::default()
        },
    }
}

/// The fixed entities at `positions` (metres, [`WORLD_FRAME`]) as one
/// [`ENTITIES_TOPIC`] message, level orientations.
pub fn entities_message(stamp_ns: u64, positions: &[[f64; 3]]) -> PoseArray {
    PoseArray {
        header: world_header(stamp_ns),
        poses: positions
            .iter()
            .map(|&[x, y, z]| Pose {
                position: Point { x, y, z },
                ..Pose::default()
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn namespaces_are_checked() {
        assert_eq!(namespace("/twin").unwrap(), "/twin");
        assert_eq!(namespace("/twin/").unwrap(), "/twin");
        assert_eq!(namespace("/").unwrap(), "");
        assert!(namespace("twin").is_err());
        assert!(namespace("/tw in").is_err());
        assert_eq!(goal_topic("/twin", 0), "/twin/cf1/goal_pose");
        assert_eq!(twin_pose_topic("", 2), "/cf3/pose");
        assert_eq!(swarm_goal_topic("/twin"), "/twin/goals");
    }

    #[test]
    fn the_replay_node_is_named_once() {
        assert_eq!(REPLAY_NODE_FQN, format!("/{REPLAY_NODE}"));
    }

    #[test]
    fn poses_are_in_the_world_frame() {
        let p = pose_message(7, 1.0, 2.0, 0.5);
        assert_eq!(p.header.frame_id, WORLD_FRAME);
        assert_eq!(p.header.stamp.as_nanos(), 7);
        assert_eq!(p.pose.orientation.w, 1.0);
    }
}
