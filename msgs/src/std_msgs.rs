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
ros_message!(
    Header,
    HEADER,
    "std_msgs",
    "Header",
    "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
    [TIME]
);

/// `std_msgs/msg/UInt32`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct UInt32 {
    /// The value.
    pub data: u32,
}
ros_message!(
    UInt32,
    UINT32,
    "std_msgs",
    "UInt32",
    "RIHS01_a5c874829b752bc5fa190024b0ad76f578cc278271e855c7d02a818b3516fb4a",
    []
);

/// `std_msgs/msg/String` (named `StringMsg` so it never shadows Rust's `String`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}
ros_message!(
    StringMsg,
    STRING,
    "std_msgs",
    "String",
    "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
    []
);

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
ros_message!(
    ColorRGBA,
    COLOR_RGBA,
    "std_msgs",
    "ColorRGBA",
    "RIHS01_77a7a5b9ae477306097665106e0413ba74440245b1f3d0c6d6405fe5c7813fe8",
    []
);
