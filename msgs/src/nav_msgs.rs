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
    "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
    [HEADER, POSE_WITH_COVARIANCE, TWIST_WITH_COVARIANCE]
);
