//! Comparing a channel's stored schema text with ours, leniently: the
//! top-level fields (type and name) of the first section, ignoring comments,
//! constants, whitespace, package paths and the dependent-type sections, so
//! that the texts rosbag2 (the `.msg` files verbatim) and Python `rosbags`
//! (generated definitions) store compare equal when they mean the same. Only
//! `ros2msg` texts are compared; an empty schema or another encoding (such as
//! `ros2idl`) tells nothing.

use swarm_msgs::RosMessage;
use swarm_msgs::geometry_msgs::{
    Pose, PoseArray, PoseStamped, PoseWithCovariance, TransformStamped,
};
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::tf2_msgs::TFMessage;

/// A field's type without its package (`Header`, `float64[36]`, `string`) and
/// its name.
pub(super) type Field = (String, String);

/// `pkg/msg/Type` or `pkg/Type` as `Type`, keeping an array suffix; bounded
/// strings as `string`.
fn normalise_type(t: &str) -> String {
    let (base, array) = match t.find('[') {
        Some(i) => (&t[..i], &t[i..]),
        None => (t, ""),
    };
    let base = base.rsplit('/').next().unwrap_or(base);
    let base = match base.split_once("<=") {
        Some((b, _)) if b == "string" || b == "wstring" => b,
        _ => base,
    };
    format!("{base}{array}")
}

/// The fields of the first section of `schema`; constants (`TYPE NAME=VALUE`)
/// and default values are left out.
pub(super) fn fields(schema: &str) -> Vec<Field> {
    let mut out = Vec::new();
    for line in schema.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with("==") || trimmed.starts_with("MSG:") {
            break;
        }
        let code = trimmed.split('#').next().unwrap_or("").trim();
        let mut words = code.split_whitespace();
        let (Some(ty), Some(name)) = (words.next(), words.next()) else {
            continue;
        };
        let rest: Vec<&str> = words.collect();
        if name.contains('=') || rest.first().is_some_and(|w| w.starts_with('=')) {
            continue;
        }
        out.push((normalise_type(ty), name.to_string()));
    }
    out
}

/// `type name, ...` as one line.
fn show(fields: &[Field]) -> String {
    if fields.is_empty() {
        return "no fields".into();
    }
    fields
        .iter()
        .map(|(t, n)| format!("{t} {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The type names and fields of the messages we know, to name what a
/// mismatched schema holds.
fn known() -> Vec<(&'static str, Vec<Field>)> {
    fn of<M: RosMessage>() -> (&'static str, Vec<Field>) {
        (M::TYPE_NAME, fields(&M::schema()))
    }
    vec![
        of::<PoseStamped>(),
        of::<Odometry>(),
        of::<TFMessage>(),
        of::<PoseArray>(),
        of::<UInt32>(),
        of::<Pose>(),
        of::<PoseWithCovariance>(),
        of::<TransformStamped>(),
    ]
}

/// A channel whose stored schema is not that of the type it is read as.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Mismatch {
    /// For the user: the topic, what it claims, what its schema holds, that
    /// its messages are not used, and what to do.
    pub warning: String,
    /// For the topic's count of unused messages: why they were not used.
    pub error: String,
}

/// Whether a channel's `schema` text (in `encoding`) holds `M`'s fields;
/// `None` when it cannot tell (an empty text, or not `ros2msg`).
pub(super) fn holds<M: RosMessage>(encoding: &str, schema: &str) -> Option<bool> {
    if schema.trim().is_empty() || !encoding.eq_ignore_ascii_case("ros2msg") {
        return None;
    }
    Some(fields(schema) == fields(&M::schema()))
}

/// `None` when the channel's `schema` (in `encoding`) means the same as `M`'s
/// or cannot be compared ([`holds`]), else what is wrong with `topic`, which
/// claims the type `claimed`.
pub(super) fn check<M: RosMessage>(
    topic: &str,
    claimed: &str,
    encoding: &str,
    schema: &str,
) -> Option<Mismatch> {
    if holds::<M>(encoding, schema) != Some(false) {
        return None;
    }
    let theirs = fields(schema);
    let ours = fields(&M::schema());
    let named = known()
        .into_iter()
        .find(|(_, f)| *f == theirs)
        .map(|(name, _)| name);
    let holds = match named {
        Some(name) => format!("the fields of {name} ({})", show(&theirs)),
        None => format!("the fields {}", show(&theirs)),
    };
    let todo = match named {
        Some(n) if n == Odometry::TYPE_NAME || n == TFMessage::TYPE_NAME => {
            let flag = if n == Odometry::TYPE_NAME {
                "--odom"
            } else {
                "--tf"
            };
            format!(
                "re-record {topic} with its true type ({n}), or, if every robot's topic carries {n} like it, read them with {flag} PATTERN"
            )
        }
        _ => format!(
            "re-record {topic} with its true type, or name the robots' topics with a pattern that leaves it out"
        ),
    };
    Some(Mismatch {
        warning: format!(
            "{topic}: the channel claims {claimed}, but its schema holds {holds}, not those of {} ({}); its messages are not used (read as {claimed} their poses would be wrong): {todo}",
            M::TYPE_NAME,
            show(&ours),
        ),
        error: format!(
            "not used: the channel's schema is not {}'s but holds {holds}",
            M::TYPE_NAME
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Schema texts as Python `rosbags` stores them (`tests/rosbags_schemas/`).
    const ROSBAGS: [(&str, &str); 5] = [
        (
            PoseStamped::TYPE_NAME,
            include_str!("tests/rosbags_schemas/PoseStamped.txt"),
        ),
        (
            PoseArray::TYPE_NAME,
            include_str!("tests/rosbags_schemas/PoseArray.txt"),
        ),
        (
            TFMessage::TYPE_NAME,
            include_str!("tests/rosbags_schemas/TFMessage.txt"),
        ),
        (
            UInt32::TYPE_NAME,
            include_str!("tests/rosbags_schemas/UInt32.txt"),
        ),
        (
            Odometry::TYPE_NAME,
            include_str!("tests/rosbags_schemas/Odometry.txt"),
        ),
    ];

    /// PoseStamped as rosbag2 stores it: the `.msg` file verbatim with its
    /// comments and short type names, then its dependencies.
    const ROSBAG2_POSE_STAMPED: &str = "# A Pose with reference coordinate frame and timestamp\n\nstd_msgs/Header header\nPose pose\n\n================================================================================\nMSG: std_msgs/Header\n# Standard metadata\nbuiltin_interfaces/Time stamp\nstring frame_id\n";

    /// Whether `text` means the type named `name`, as ingestion checks it.
    fn same(name: &str, text: &str) -> bool {
        let c = |m: Option<Mismatch>| m.is_none();
        match name {
            n if n == PoseStamped::TYPE_NAME => c(check::<PoseStamped>("/t", n, "ros2msg", text)),
            n if n == PoseArray::TYPE_NAME => c(check::<PoseArray>("/t", n, "ros2msg", text)),
            n if n == TFMessage::TYPE_NAME => c(check::<TFMessage>("/t", n, "ros2msg", text)),
            n if n == UInt32::TYPE_NAME => c(check::<UInt32>("/t", n, "ros2msg", text)),
            n if n == Odometry::TYPE_NAME => c(check::<Odometry>("/t", n, "ros2msg", text)),
            _ => false,
        }
    }

    #[test]
    fn texts_that_mean_the_same_compare_equal() {
        for (name, text) in ROSBAGS {
            assert!(same(name, text), "rosbags' {name}");
        }
        let ours: [(&str, String); 5] = [
            (PoseStamped::TYPE_NAME, PoseStamped::schema()),
            (PoseArray::TYPE_NAME, PoseArray::schema()),
            (TFMessage::TYPE_NAME, TFMessage::schema()),
            (UInt32::TYPE_NAME, UInt32::schema()),
            (Odometry::TYPE_NAME, Odometry::schema()),
        ];
        for (name, text) in &ours {
            assert!(same(name, text), "our {name}");
        }
        assert!(same(PoseStamped::TYPE_NAME, ROSBAG2_POSE_STAMPED));
        // Each text is another type's: the comparison can fail.
        for (name, _) in &ours {
            for (other, text) in ROSBAGS {
                assert_eq!(same(name, text), *name == other, "{other}'s text as {name}");
            }
        }
        let with_constants =
            "# a comment\nuint8 KIND_A=1\nuint8 KIND_B = 2\n  uint32   data   # the value\n";
        assert!(same(UInt32::TYPE_NAME, with_constants));
        assert_eq!(
            fields("float64[36] covariance\nstring<=8 name 'x'\ngeometry_msgs/msg/Point[] points"),
            [
                ("float64[36]".to_string(), "covariance".to_string()),
                ("string".into(), "name".into()),
                ("Point[]".into(), "points".into())
            ]
        );
    }

    #[test]
    fn texts_that_cannot_be_compared_tell_nothing() {
        let odom = Odometry::schema();
        assert_eq!(holds::<PoseStamped>("ros2msg", ""), None);
        assert_eq!(holds::<PoseStamped>("ros2idl", &odom), None);
        assert_eq!(holds::<PoseStamped>("", &odom), None);
        assert_eq!(holds::<PoseStamped>("ROS2MSG", &odom), Some(false));
        assert_eq!(check::<PoseStamped>("/t", "x", "ros2idl", &odom), None);
    }

    #[test]
    fn odometry_under_a_pose_stamped_name_is_named() {
        let odom = ROSBAGS[4].1;
        let m = check::<PoseStamped>("/cf1/pose", PoseStamped::TYPE_NAME, "ros2msg", odom).unwrap();
        let w = &m.warning;
        assert!(
            w.starts_with("/cf1/pose: the channel claims geometry_msgs/msg/PoseStamped"),
            "{w}"
        );
        assert!(w.contains("the fields of nav_msgs/msg/Odometry"), "{w}");
        assert!(w.contains("not used"), "{w}");
        assert!(
            w.contains("re-record /cf1/pose") && w.contains("--odom"),
            "{w}"
        );
        assert!(
            m.error.contains("not geometry_msgs/msg/PoseStamped's") && m.error.contains("Odometry"),
            "{}",
            m.error
        );
    }
}
