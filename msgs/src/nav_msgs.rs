//! `nav_msgs`: odometry.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::{
    POSE_WITH_COVARIANCE, PoseWithCovariance, TWIST_WITH_COVARIANCE, TwistWithCovariance,
};
use crate::ros_message;
use crate::std_msgs::{HEADER, Header};

/// `nav_msgs/msg/Odometry`: a pose in `header.frame_id` and a twist in
/// `child_frame_id`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and pose frame.
    pub header: Header,
    /// Frame of the twist.
    pub child_frame_id: String,
    /// Estimated pose.
    pub pose: PoseWithCovariance,
    /// Estimated velocity.
    pub twist: TwistWithCovariance,
}
ros_message!(
    Odometry,
    ODOMETRY,
    "nav_msgs",
    "Odometry",
    [HEADER, POSE_WITH_COVARIANCE, TWIST_WITH_COVARIANCE]
);
