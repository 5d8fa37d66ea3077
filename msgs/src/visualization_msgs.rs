//! `visualization_msgs`: markers for RViz and Foxglove (`/viz/markers`).

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::{DURATION, Duration};
use crate::geometry_msgs::{POINT, POSE, Point, Pose, VECTOR3, Vector3};
use crate::ros_message;
use crate::sensor_msgs::{COMPRESSED_IMAGE, CompressedImage};
use crate::std_msgs::{COLOR_RGBA, ColorRGBA, HEADER, Header};

/// `visualization_msgs/msg/UVCoordinate`: a texture coordinate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct UVCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}
ros_message!(
    UVCoordinate,
    UV_COORDINATE,
    "visualization_msgs",
    "UVCoordinate",
    "RIHS01_f27f7ed21fe360c6066944f856b801a0c0d1e94e815b6886444b42d90b196a26",
    []
);

/// `visualization_msgs/msg/MeshFile`: an embedded mesh.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name, whose extension tells the format.
    pub filename: String,
    /// The file's bytes.
    pub data: Vec<u8>,
}
ros_message!(
    MeshFile,
    MESH_FILE,
    "visualization_msgs",
    "MeshFile",
    "RIHS01_7710ece15a148fb7c9b546364cfb215bb06098087bd6394fe5b73a493508f8c4",
    []
);

/// `visualization_msgs/msg/Marker`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame.
    pub header: Header,
    /// Namespace; with `id`, names the marker.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Shape: [`Marker::SPHERE`], [`Marker::LINE_STRIP`], ...
    #[serde(rename = "type")]
    pub marker_type: i32,
    /// [`Marker::ADD`], [`Marker::DELETE`] or [`Marker::DELETEALL`].
    pub action: i32,
    /// Pose of the marker.
    pub pose: Pose,
    /// Size, metres.
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRGBA,
    /// How long the marker lives; zero is forever.
    pub lifetime: Duration,
    /// Whether the marker follows its frame.
    pub frame_locked: bool,
    /// Points, for lists and strips.
    pub points: Vec<Point>,
    /// Per-point colours.
    pub colors: Vec<ColorRGBA>,
    /// Texture resource URI.
    pub texture_resource: String,
    /// Embedded texture.
    pub texture: CompressedImage,
    /// Texture coordinates.
    pub uv_coordinates: Vec<UVCoordinate>,
    /// Text, for text markers.
    pub text: String,
    /// Mesh resource URI.
    pub mesh_resource: String,
    /// Embedded mesh.
    pub mesh_file: MeshFile,
    /// Whether to use the mesh's own materials.
    pub mesh_use_embedded_materials: bool,
}
ros_message!(
    Marker,
    MARKER,
    "visualization_msgs",
    "Marker",
    "RIHS01_45b13ccf791f225962bf74e746f9644518855d783a6f42ba0cc14fde2b4f3ce0",
    [
        HEADER,
        POSE,
        VECTOR3,
        COLOR_RGBA,
        DURATION,
        POINT,
        COMPRESSED_IMAGE,
        UV_COORDINATE,
        MESH_FILE
    ]
);

impl Marker {
    /// Shape: arrow.
    pub const ARROW: i32 = 0;
    /// Shape: cube.
    pub const CUBE: i32 = 1;
    /// Shape: sphere.
    pub const SPHERE: i32 = 2;
    /// Shape: cylinder.
    pub const CYLINDER: i32 = 3;
    /// Shape: line strip.
    pub const LINE_STRIP: i32 = 4;
    /// Shape: line list.
    pub const LINE_LIST: i32 = 5;
    /// Shape: cube list.
    pub const CUBE_LIST: i32 = 6;
    /// Shape: sphere list.
    pub const SPHERE_LIST: i32 = 7;
    /// Shape: points.
    pub const POINTS: i32 = 8;
    /// Shape: text facing the viewer.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// Action: add or modify.
    pub const ADD: i32 = 0;
    /// Action: delete this marker.
    pub const DELETE: i32 = 2;
    /// Action: delete all markers.
    pub const DELETEALL: i32 = 3;
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}
ros_message!(
    MarkerArray,
    MARKER_ARRAY,
    "visualization_msgs",
    "MarkerArray",
    "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf",
    [MARKER]
);
