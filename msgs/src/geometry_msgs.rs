//! `geometry_msgs`: points, poses, transforms and twists.

use serde::{Deserialize, Serialize};

use crate::Covariance;
use crate::ros_message;
use crate::std_msgs::{HEADER, Header};

/// `geometry_msgs/msg/Point`: a position in metres.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// z, metres.
    pub z: f64,
}
ros_message!(Point, POINT, "geometry_msgs", "Point", []);

/// `geometry_msgs/msg/Quaternion`: an orientation (x, y, z, w).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}
ros_message!(Quaternion, QUATERNION, "geometry_msgs", "Quaternion", []);

impl Default for Quaternion {
    /// The identity rotation, as the `.msg` file's default `w = 1` says.
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/Pose`: position and orientation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position, metres.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}
ros_message!(Pose, POSE, "geometry_msgs", "Pose", [POINT, QUATERNION]);

/// `geometry_msgs/msg/PoseStamped`: a pose with a frame and a stamp.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}
ros_message!(
    PoseStamped,
    POSE_STAMPED,
    "geometry_msgs",
    "PoseStamped",
    [HEADER, POSE]
);

/// `geometry_msgs/msg/PoseArray`: several poses in one frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseArray {
    /// Stamp and frame.
    pub header: Header,
    /// The poses.
    pub poses: Vec<Pose>,
}
ros_message!(
    PoseArray,
    POSE_ARRAY,
    "geometry_msgs",
    "PoseArray",
    [HEADER, POSE]
);

/// `geometry_msgs/msg/Vector3`: a free vector.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}
ros_message!(Vector3, VECTOR3, "geometry_msgs", "Vector3", []);

/// `geometry_msgs/msg/Twist`: linear and angular velocity.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}
ros_message!(Twist, TWIST, "geometry_msgs", "Twist", [VECTOR3]);

/// `geometry_msgs/msg/Transform`: translation and rotation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// Translation, metres.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}
ros_message!(
    Transform,
    TRANSFORM,
    "geometry_msgs",
    "Transform",
    [VECTOR3, QUATERNION]
);

/// `geometry_msgs/msg/TransformStamped`: a transform from `header.frame_id` to
/// `child_frame_id`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Stamp and parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// The transform.
    pub transform: Transform,
}
ros_message!(
    TransformStamped,
    TRANSFORM_STAMPED,
    "geometry_msgs",
    "TransformStamped",
    [HEADER, TRANSFORM]
);

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6 x 6 covariance of (x, y, z, rot x, rot y, rot z).
    pub covariance: Covariance,
}
ros_message!(
    PoseWithCovariance,
    POSE_WITH_COVARIANCE,
    "geometry_msgs",
    "PoseWithCovariance",
    [POSE]
);

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Row-major 6 x 6 covariance.
    pub covariance: Covariance,
}
ros_message!(
    TwistWithCovariance,
    TWIST_WITH_COVARIANCE,
    "geometry_msgs",
    "TwistWithCovariance",
    [TWIST]
);
