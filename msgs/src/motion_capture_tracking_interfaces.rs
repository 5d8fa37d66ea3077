//! `motion_capture_tracking_interfaces`: what Crazyswarm2 labs most often
//! record from their motion capture, `motion_capture_tracking`'s `/poses`,
//! every tracked rigid body by name in one message at the capture rate. The
//! `.msg` texts are those of IMRCLab/motion_capture_tracking. The package
//! publishes no REP-2011 type hash of its own here, so these carry none.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::{POSE, Pose};
use crate::ros_message;
use crate::std_msgs::{HEADER, Header};

/// `motion_capture_tracking_interfaces/msg/NamedPose`: one rigid body.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NamedPose {
    /// The rigid body's name, e.g. `cf231`.
    pub name: String,
    /// Its pose.
    pub pose: Pose,
}
ros_message!(
    NamedPose,
    NAMED_POSE,
    "motion_capture_tracking_interfaces",
    "NamedPose",
    "",
    [POSE]
);

/// `motion_capture_tracking_interfaces/msg/NamedPoseArray`: every tracked
/// rigid body at one instant.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NamedPoseArray {
    /// Stamp and frame.
    pub header: Header,
    /// The rigid bodies.
    pub poses: Vec<NamedPose>,
}
ros_message!(
    NamedPoseArray,
    NAMED_POSE_ARRAY,
    "motion_capture_tracking_interfaces",
    "NamedPoseArray",
    "",
    [HEADER, NAMED_POSE]
);
