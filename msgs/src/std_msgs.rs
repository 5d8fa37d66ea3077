//! `std_msgs`: header, scalars and colours.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::{TIME, Time};
use crate::ros_message;

/// `std_msgs/msg/Header`: a stamp and a coordinate frame.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was acquired.
    pub stamp: Time,
    /// The coordinate frame the data is expressed in.
    pub frame_id: String,
}
ros_message!(Header, HEADER, "std_msgs", "Header", [TIME]);

/// `std_msgs/msg/UInt32`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct UInt32 {
    /// The value.
    pub data: u32,
}
ros_message!(UInt32, UINT32, "std_msgs", "UInt32", []);

/// `std_msgs/msg/String` (named `StringMsg` so it never shadows Rust's `String`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}
ros_message!(StringMsg, STRING, "std_msgs", "String", []);

/// `std_msgs/msg/ColorRGBA`: components in `0..=1`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity.
    pub a: f32,
}
ros_message!(ColorRGBA, COLOR_RGBA, "std_msgs", "ColorRGBA", []);
