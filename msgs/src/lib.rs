//! ROS 2 message types for swarmtwin, field for field, with their `ros2msg` schema
//! text and CDR encoding.
//!
//! Every struct mirrors its `.msg` file in field order, because CDR is positional: a
//! reordered field decodes as garbage. Golden tests (`tests/golden.rs`) pin each type
//! against bytes written by the real ROS 2 serializer (`rclpy`), so a drift here is
//! caught before it reaches a bag or the wire.
//!
//! Encoding uses `cdr-encoding`, the serializer RustDDS (and so ros2-client) puts on
//! the wire, behind the 4-byte encapsulation header ROS 2 prepends to every payload.
//!
//! ```
//! use swarm_msgs::{decode, encode, geometry_msgs::PoseStamped, RosMessage};
//!
//! let mut pose = PoseStamped::default();
//! pose.header.frame_id = "world".into();
//! pose.pose.position.x = 1.5;
//! let bytes = encode(&pose).unwrap();
//! let back: PoseStamped = decode(&bytes).unwrap();
//! assert_eq!(back, pose);
//! assert_eq!(PoseStamped::TYPE_NAME, "geometry_msgs/msg/PoseStamped");
//! assert!(PoseStamped::schema().contains("MSG: builtin_interfaces/Time"));
//! ```

pub mod builtin_interfaces;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod motion_capture_tracking_interfaces;
pub mod nav_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod topics;
pub mod visualization_msgs;

mod fixed_array;

pub use fixed_array::Covariance;

use byteorder::{BigEndian, LittleEndian};
use serde::{Serialize, de::DeserializeOwned};

/// The 4-byte encapsulation header for little-endian plain CDR (`CDR_LE`).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// What went wrong turning bytes into a message, or a message into bytes.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// The payload is shorter than the 4-byte encapsulation header.
    #[error("CDR payload of {len} bytes is shorter than its 4-byte encapsulation header")]
    TooShort {
        /// Length of the payload in bytes.
        len: usize,
    },
    /// The encapsulation header names a representation we do not read.
    #[error(
        "unsupported CDR encapsulation {kind:#06x} (expected plain CDR, 0x0000 big or 0x0001 little endian)"
    )]
    UnsupportedEncapsulation {
        /// The representation identifier read from the first two bytes.
        kind: u16,
    },
    /// The body does not decode as the expected type.
    #[error("cannot decode {type_name} from CDR")]
    Decode {
        /// ROS type name of the expected message.
        type_name: &'static str,
        /// The underlying decoder error.
        #[source]
        source: cdr_encoding::Error,
    },
    /// The message could not be serialized.
    #[error("cannot encode {type_name} as CDR")]
    Encode {
        /// ROS type name of the message.
        type_name: &'static str,
        /// The underlying encoder error.
        #[source]
        source: cdr_encoding::Error,
    },
}

/// One `.msg` definition and the definitions it uses directly.
#[derive(Debug)]
pub struct Definition {
    /// Full ROS type name, e.g. `geometry_msgs/msg/Pose`.
    pub type_name: &'static str,
    /// The `.msg` file's text, verbatim.
    pub text: &'static str,
    /// Message types this one uses as fields.
    pub dependencies: &'static [&'static Definition],
    /// The ROS 2 type description hash (`RIHS01_` and 64 hex digits), as the
    /// type's `share/<pkg>/msg/<Type>.json` gives it: rosbag2 writes it into
    /// `metadata.yaml`, and rmw announces it in each endpoint's DDS user data,
    /// where `ros2 topic info -v` reads it. `tests/fixtures/type_hashes.txt`
    /// pins every one; `None` would mean a type whose hash we do not know.
    pub type_hash: Option<&'static str>,
}

impl Definition {
    /// The name used after `MSG:` in a concatenated schema: `pkg/Type`, without `msg/`.
    pub fn short_name(&self) -> String {
        self.type_name.replacen("/msg/", "/", 1)
    }

    /// The complete `ros2msg` schema, as rosbag2 writes it into MCAP: this type's
    /// text, then every dependency (depth first, each once) after a line of 80 `=`
    /// and `MSG: pkg/Type`.
    pub fn schema(&'static self) -> String {
        let mut seen: Vec<&'static str> = vec![self.type_name];
        let mut order: Vec<&'static Definition> = Vec::new();
        collect(self, &mut seen, &mut order);
        let mut out = String::from(self.text);
        for dep in order {
            if !out.ends_with('\n') {
                out.push('\n');
            }
            out.push_str(&"=".repeat(80));
            out.push_str("\nMSG: ");
            out.push_str(&dep.short_name());
            out.push('\n');
            out.push_str(dep.text);
        }
        out
    }
}

fn collect(
    def: &'static Definition,
    seen: &mut Vec<&'static str>,
    order: &mut Vec<&'static Definition>,
) {
    for dep in def.dependencies {
        if !seen.contains(&dep.type_name) {
            seen.push(dep.type_name);
            order.push(dep);
            collect(dep, seen, order);
        }
    }
}

/// A ROS 2 message type: its name, its definition and its serde (CDR) form.
pub trait RosMessage: Serialize + DeserializeOwned {
    /// Full ROS type name, e.g. `geometry_msgs/msg/PoseStamped`.
    const TYPE_NAME: &'static str;
    /// This type's `.msg` definition and its dependencies.
    const DEFINITION: &'static Definition;

    /// The complete `ros2msg` schema text (root, then every dependency).
    fn schema() -> String {
        Self::DEFINITION.schema()
    }
}

/// Encodes `msg` as a ROS 2 CDR payload (little endian, with encapsulation header).
pub fn encode<M: RosMessage>(msg: &M) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::with_capacity(64);
    encode_into(msg, &mut out)?;
    Ok(out)
}

/// Encodes `msg` into `out` (cleared first), reusing its allocation.
pub fn encode_into<M: RosMessage>(msg: &M, out: &mut Vec<u8>) -> Result<(), CdrError> {
    out.clear();
    out.extend_from_slice(&CDR_LE_HEADER);
    // CDR alignment counts from the end of the encapsulation header, which is where
    // the serializer's own byte count starts.
    cdr_encoding::to_writer::<M, LittleEndian, _>(&mut *out, msg).map_err(|source| {
        CdrError::Encode {
            type_name: M::TYPE_NAME,
            source,
        }
    })
}

/// Decodes a ROS 2 CDR payload (either byte order, with encapsulation header).
/// Trailing padding after the message is accepted, as every DDS implementation may
/// add some.
pub fn decode<M: RosMessage>(bytes: &[u8]) -> Result<M, CdrError> {
    let Some((header, body)) = bytes.split_first_chunk::<4>() else {
        return Err(CdrError::TooShort { len: bytes.len() });
    };
    let kind = u16::from_be_bytes([header[0], header[1]]);
    let result = match kind {
        0x0001 => cdr_encoding::from_bytes::<M, LittleEndian>(body),
        0x0000 => cdr_encoding::from_bytes::<M, BigEndian>(body),
        _ => return Err(CdrError::UnsupportedEncapsulation { kind }),
    };
    result
        .map(|(msg, _consumed)| msg)
        .map_err(|source| CdrError::Decode {
            type_name: M::TYPE_NAME,
            source,
        })
}

/// Declares a message type's [`Definition`] static and its [`RosMessage`] impl.
macro_rules! ros_message {
    ($ty:ident, $static_name:ident, $pkg:literal, $name:literal, $hash:literal, [$($dep:path),* $(,)?]) => {
        /// The `.msg` definition of this type, with its dependencies.
        pub static $static_name: $crate::Definition = $crate::Definition {
            type_name: concat!($pkg, "/msg/", $name),
            text: include_str!(concat!("../defs/", $pkg, "/", $name, ".msg")),
            dependencies: &[$(&$dep),*],
            type_hash: if $hash.is_empty() { None } else { Some($hash) },
        };
        impl $crate::RosMessage for $ty {
            const TYPE_NAME: &'static str = concat!($pkg, "/msg/", $name);
            const DEFINITION: &'static $crate::Definition = &$static_name;
        }
    };
}
pub(crate) use ros_message;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry_msgs::PoseStamped;
    use crate::std_msgs::UInt32;

    #[test]
    fn schema_lists_each_dependency_once() {
        let schema = PoseStamped::schema();
        assert!(schema.starts_with(PoseStamped::DEFINITION.text));
        for dep in [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
        ] {
            let marker = format!("\n{}\nMSG: {dep}\n", "=".repeat(80));
            assert_eq!(schema.matches(&marker).count(), 1, "{dep} in\n{schema}");
        }
    }

    #[test]
    fn leaf_schema_is_its_own_text() {
        assert_eq!(UInt32::schema(), UInt32::DEFINITION.text);
    }

    #[test]
    fn short_payload_is_refused() {
        let err = decode::<UInt32>(&[0, 1]).unwrap_err();
        assert!(matches!(err, CdrError::TooShort { len: 2 }), "{err}");
    }

    #[test]
    fn unknown_encapsulation_is_refused() {
        let err = decode::<UInt32>(&[0, 9, 0, 0, 1, 0, 0, 0]).unwrap_err();
        assert!(err.to_string().contains("0x0009"), "{err}");
    }

    #[test]
    fn truncated_body_names_the_type() {
        let err = decode::<PoseStamped>(&[0, 1, 0, 0, 1, 0]).unwrap_err();
        assert!(
            err.to_string().contains("geometry_msgs/msg/PoseStamped"),
            "{err}"
        );
    }

    #[test]
    fn big_endian_payload_decodes() {
        let msg: UInt32 = decode(&[0, 0, 0, 0, 0, 0, 1, 2]).unwrap();
        assert_eq!(msg.data, 258);
    }
}
