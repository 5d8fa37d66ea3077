//! `sensor_msgs`: only what `visualization_msgs/Marker` embeds.

use serde::{Deserialize, Serialize};

use crate::ros_message;
use crate::std_msgs::{HEADER, Header};

/// `sensor_msgs/msg/CompressedImage` (a marker's optional texture).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Stamp and optical frame.
    pub header: Header,
    /// `jpeg`, `png`, ...
    pub format: String,
    /// The compressed image.
    pub data: Vec<u8>,
}
ros_message!(
    CompressedImage,
    COMPRESSED_IMAGE,
    "sensor_msgs",
    "CompressedImage",
    "RIHS01_15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a",
    [HEADER]
);
