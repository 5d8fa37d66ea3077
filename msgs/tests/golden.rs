//! Golden tests: bytes written by the real ROS 2 serializer (rclpy on Fast DDS, see
//! `fixtures/make_fixtures.py`) decode to the recorded values, and our encoder writes
//! the same bytes back.
//!
//! Fast-CDR leaves alignment padding unwritten, so a few padding bytes in rclpy's
//! output hold stale buffer contents; the script records their offsets
//! (`stale_padding`, checked against the independent `rosbags` serializer, which
//! writes zeros there) and at those offsets we require our encoder's zero.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use serde_json::Value;
use swarm_msgs::builtin_interfaces::{Duration, Time};
use swarm_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use swarm_msgs::geometry_msgs::{
    Point, Pose, PoseArray, PoseStamped, PoseWithCovariance, Quaternion, Transform,
    TransformStamped, Twist, TwistWithCovariance, Vector3,
};
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::sensor_msgs::CompressedImage;
use swarm_msgs::std_msgs::{ColorRGBA, Header, StringMsg, UInt32};
use swarm_msgs::tf2_msgs::TFMessage;
use swarm_msgs::visualization_msgs::{Marker, MarkerArray, MeshFile, UVCoordinate};
use swarm_msgs::{RosMessage, decode, encode};

fn fixture(type_name: &str) -> (Vec<u8>, Value) {
    let stem = type_name.replacen("/msg/", "__", 1);
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let bytes = std::fs::read(dir.join(format!("{stem}.cdr"))).expect("fixture .cdr");
    let doc = std::fs::read_to_string(dir.join(format!("{stem}.json"))).expect("fixture .json");
    let doc: Value = serde_json::from_str(&doc).expect("fixture json");
    assert_eq!(doc["type"], type_name);
    (bytes, doc)
}

/// Equal values; floats equal to float32 precision (rclpy widens float32 fields to
/// Python floats; exactness is pinned by the byte comparison).
fn same(ours: &Value, theirs: &Value, path: &str) {
    match (ours, theirs) {
        (Value::Object(a), Value::Object(b)) => {
            let mut keys_a: Vec<_> = a.keys().collect();
            let mut keys_b: Vec<_> = b.keys().collect();
            keys_a.sort();
            keys_b.sort();
            assert_eq!(keys_a, keys_b, "fields of {path}");
            for key in keys_a {
                same(&a[key], &b[key], &format!("{path}.{key}"));
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            assert_eq!(a.len(), b.len(), "length of {path}");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                same(x, y, &format!("{path}[{i}]"));
            }
        }
        (Value::Number(a), Value::Number(b)) => {
            let (x, y) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-7 * x.abs().max(1.0),
                "{path}: {x} != {y}"
            );
        }
        (Value::Bool(a), Value::Bool(b)) => assert_eq!(a, b, "{path}"),
        (Value::String(a), Value::String(b)) => assert_eq!(a, b, "{path}"),
        _ => panic!("{path}: {ours} != {theirs}"),
    }
}

fn golden<M: RosMessage + PartialEq + std::fmt::Debug>() {
    let (bytes, doc) = fixture(M::TYPE_NAME);
    let msg: M = decode(&bytes).unwrap_or_else(|e| panic!("{}: {e}", M::TYPE_NAME));
    same(
        &serde_json::to_value(&msg).unwrap(),
        &doc["value"],
        M::TYPE_NAME,
    );

    let ours = encode(&msg).unwrap();
    assert_eq!(ours.len(), bytes.len(), "{}: encoded length", M::TYPE_NAME);
    let stale: Vec<usize> = doc["stale_padding"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    for (i, (a, b)) in ours.iter().zip(&bytes).enumerate() {
        let expected = if stale.contains(&i) { 0 } else { *b };
        assert_eq!(*a, expected, "{}: byte {i} of {}", M::TYPE_NAME, ours.len());
    }
    // And decoding our own bytes gives the same value back.
    assert_eq!(decode::<M>(&ours).unwrap(), msg);
}

macro_rules! golden_tests {
    ($($name:ident: $ty:ty),* $(,)?) => {
        $(#[test] fn $name() { golden::<$ty>(); })*

        #[test]
        fn every_fixture_has_a_test() {
            let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
            let mut on_disk: Vec<String> = std::fs::read_dir(dir)
                .unwrap()
                .filter_map(|e| {
                    let name = e.unwrap().file_name().into_string().unwrap();
                    name.strip_suffix(".cdr").map(|s| s.replacen("__", "/msg/", 1))
                })
                .collect();
            on_disk.sort();
            let mut tested = vec![$(<$ty as RosMessage>::TYPE_NAME.to_string()),*];
            tested.sort();
            assert_eq!(on_disk, tested);
        }

        /// Every type carries the RIHS01 hash its ROS 2 type description gives.
        #[test]
        fn type_hashes_match_the_type_descriptions() {
            let expected = type_hashes();
            let ours: Vec<(&str, Option<&str>)> = vec![$((
                <$ty as RosMessage>::TYPE_NAME,
                <$ty as RosMessage>::DEFINITION.type_hash,
            )),*];
            for (type_name, hash) in &ours {
                let theirs = expected.get(*type_name).map(String::as_str);
                assert_eq!(*hash, theirs, "{type_name}");
            }
            assert_eq!(ours.len(), expected.len(), "types in type_hashes.txt");
        }
    };
}

golden_tests! {
    time: Time,
    duration: Duration,
    header: Header,
    uint32: UInt32,
    string: StringMsg,
    color_rgba: ColorRGBA,
    point: Point,
    quaternion: Quaternion,
    pose: Pose,
    pose_stamped: PoseStamped,
    pose_array: PoseArray,
    vector3: Vector3,
    twist: Twist,
    transform: Transform,
    transform_stamped: TransformStamped,
    pose_with_covariance: PoseWithCovariance,
    twist_with_covariance: TwistWithCovariance,
    odometry: Odometry,
    tf_message: TFMessage,
    key_value: KeyValue,
    diagnostic_status: DiagnosticStatus,
    diagnostic_array: DiagnosticArray,
    compressed_image: CompressedImage,
    uv_coordinate: UVCoordinate,
    mesh_file: MeshFile,
    marker: Marker,
    marker_array: MarkerArray,
}

/// `fixtures/type_hashes.txt`: type name to `RIHS01_` and 64 hex digits.
fn type_hashes() -> std::collections::HashMap<String, String> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/type_hashes.txt");
    let text = std::fs::read_to_string(path).expect("type_hashes.txt");
    let mut hashes = std::collections::HashMap::new();
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let (type_name, hash) = line.split_once(' ').expect("`type hash` line");
        let hex = hash.strip_prefix("RIHS01_").expect("RIHS01 hash");
        assert!(
            hex.len() == 64 && hex.bytes().all(|b| b.is_ascii_hexdigit()),
            "{line}"
        );
        hashes.insert(type_name.to_string(), hash.to_string());
    }
    hashes
}

/// The schema's root text is the `.msg` file and each dependency appears once.
#[test]
fn marker_schema_names_every_dependency() {
    let schema = Marker::schema();
    for dep in [
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/Pose",
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
        "geometry_msgs/Vector3",
        "std_msgs/ColorRGBA",
        "builtin_interfaces/Duration",
        "sensor_msgs/CompressedImage",
        "visualization_msgs/UVCoordinate",
        "visualization_msgs/MeshFile",
    ] {
        assert_eq!(
            schema.matches(&format!("\nMSG: {dep}\n")).count(),
            1,
            "{dep}"
        );
    }
}
