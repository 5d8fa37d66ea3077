//! `tf2_msgs`: the `/tf` message.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::{TRANSFORM_STAMPED, TransformStamped};
use crate::ros_message;

/// `tf2_msgs/msg/TFMessage`: a batch of transforms, as published on `/tf`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TFMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}
ros_message!(
    TFMessage,
    TF_MESSAGE,
    "tf2_msgs",
    "TFMessage",
    "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
    [TRANSFORM_STAMPED]
);
