//! Poses from a message type swarmtwin has no code for, read through the
//! `ros2msg` schema that the bag stores with the channel: the type's fields
//! and, after a line of `=`, each type it uses under `MSG: pkg/Type`.
//!
//! [`PoseReader::new`] parses the schema into a layout and finds where the
//! poses lie: a position (`x`, `y`, `z`) under a field named `position`,
//! `translation` or `point`, outside anything named like a velocity or a
//! covariance, for one robot per message; or a sequence of records each with
//! a name (the first string field, `name`, `label`, `id` or a frame id
//! preferred) and such a position, for a message of every rigid body.
//! [`PoseReader::read`] decodes a message's CDR (XCDR1, either byte order)
//! along the layout.

use std::collections::HashMap;

mod cdr;

use cdr::Cursor;

/// A primitive field type and its CDR size in bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Prim {
    Bool,
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Prim {
    fn of(name: &str) -> Option<Self> {
        Some(match name {
            "bool" => Prim::Bool,
            "int8" => Prim::I8,
            "uint8" | "byte" | "char" => Prim::U8,
            "int16" => Prim::I16,
            "uint16" => Prim::U16,
            "int32" => Prim::I32,
            "uint32" => Prim::U32,
            "int64" => Prim::I64,
            "uint64" => Prim::U64,
            "float32" => Prim::F32,
            "float64" => Prim::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Prim::Bool | Prim::I8 | Prim::U8 => 1,
            Prim::I16 | Prim::U16 => 2,
            Prim::I32 | Prim::U32 | Prim::F32 => 4,
            Prim::I64 | Prim::U64 | Prim::F64 => 8,
        }
    }
}

/// What one field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Prim(Prim),
    Text,
    /// A record of the layout's type at this index.
    Record(usize),
}

/// How many of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Arity {
    One,
    Fixed(usize),
    Sequence,
}

#[derive(Debug, Clone, PartialEq, Eq)]
struct Field {
    name: String,
    kind: Kind,
    arity: Arity,
}

/// A decoded value, as much of it as finding poses needs.
#[derive(Debug, Clone, PartialEq)]
enum Value {
    Number(f64),
    Text(String),
    List(Vec<Value>),
    Record(Vec<Value>),
}

/// Field names whose positions are not the robot's.
const NOT_A_POSE: [&str; 6] = [
    "covariance",
    "twist",
    "velocity",
    "accel",
    "linear",
    "angular",
];
/// Field names that hold a position, best first.
const POSITIONS: [&str; 3] = ["position", "translation", "point"];
/// Field names that hold a rigid body's name, best first.
const NAMES: [&str; 6] = ["name", "label", "id", "child_frame_id", "frame_id", "body"];
/// The deepest nesting of types read.
const MAX_DEPTH: usize = 16;

/// Where a message's poses lie: field indices from the message's top.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Target {
    /// One robot's position.
    One(Vec<usize>),
    /// A sequence (at `list`) of records, each with its name and position.
    Named {
        list: Vec<usize>,
        name: usize,
        position: Vec<usize>,
    },
}

/// Reads the poses of one channel's messages through its stored schema.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PoseReader {
    types: Vec<Vec<Field>>,
    target: Target,
    /// Where the poses were found, for the user: `bodies[].pose.position`.
    pub described: String,
}

impl PoseReader {
    /// The reader for messages of `type_name` whose `ros2msg` schema is
    /// `schema`; `named` asks for a message of every rigid body (a sequence
    /// of named poses), else one robot's pose. Why not, when the schema holds
    /// no such poses or cannot be read.
    pub(super) fn new(type_name: &str, schema: &str, named: bool) -> Result<Self, String> {
        let types = parse(type_name, schema)?;
        let found = if named {
            find_named(&types)
        } else {
            find_position(&types, 0, 0).map(Target::One)
        };
        let Some(target) = found else {
            return Err(format!(
                "its schema holds no {} (x, y, z under a field named position, translation or point)",
                if named {
                    "sequence of named positions"
                } else {
                    "position"
                }
            ));
        };
        let described = describe(&types, &target);
        Ok(Self {
            types,
            target,
            described,
        })
    }

    /// The poses of one message (its CDR bytes with their encapsulation
    /// header): `(name, position)`, the name empty for one robot's pose.
    pub(super) fn read(&self, bytes: &[u8]) -> Result<Vec<(String, [f64; 3])>, String> {
        let Some((header, body)) = bytes.split_first_chunk::<4>() else {
            return Err(format!("{} bytes: too short for CDR", bytes.len()));
        };
        let little = match u16::from_be_bytes([header[0], header[1]]) {
            0x0001 => true,
            0x0000 => false,
            kind => return Err(format!("CDR encapsulation {kind:#06x} is not read")),
        };
        let mut cursor = Cursor {
            bytes: body,
            at: 0,
            little,
        };
        let message = cursor.record(&self.types, 0, 0)?;
        match &self.target {
            Target::One(path) => Ok(vec![(String::new(), xyz(at(&message, path))?)]),
            Target::Named {
                list,
                name,
                position,
            } => {
                let Some(Value::List(items)) = at(&message, list) else {
                    return Err("no sequence where the schema puts it".into());
                };
                items
                    .iter()
                    .map(|item| {
                        let Value::Record(fields) = item else {
                            return Err("a sequence element is not a record".into());
                        };
                        let Some(Value::Text(n)) = fields.get(*name) else {
                            return Err("a rigid body without its name".into());
                        };
                        Ok((n.clone(), xyz(at(item, position))?))
                    })
                    .collect()
            }
        }
    }
}

/// The value at `path` (field indices) inside `v`.
fn at<'v>(v: &'v Value, path: &[usize]) -> Option<&'v Value> {
    path.iter().try_fold(v, |v, &k| match v {
        Value::Record(fields) => fields.get(k),
        _ => None,
    })
}

/// x, y and z of a position record.
fn xyz(v: Option<&Value>) -> Result<[f64; 3], String> {
    match v {
        Some(Value::Record(f)) => match (f.first(), f.get(1), f.get(2)) {
            (Some(Value::Number(x)), Some(Value::Number(y)), Some(Value::Number(z))) => {
                Ok([*x, *y, *z])
            }
            _ => Err("a position without x, y and z".into()),
        },
        _ => Err("no position where the schema puts it".into()),
    }
}

/// `pkg/msg/Type` and `pkg/Type` as `pkg/Type`.
fn short_key(name: &str) -> String {
    let parts: Vec<&str> = name.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", ty] => format!("{pkg}/{ty}"),
        _ => name.to_string(),
    }
}

/// The layout of `schema`: every section's fields, the first section's type
/// (`type_name`) at index 0.
fn parse(type_name: &str, schema: &str) -> Result<Vec<Vec<Field>>, String> {
    // Sections: (type key, field lines).
    let mut sections: Vec<(String, Vec<&str>)> = vec![(short_key(type_name), Vec::new())];
    let mut lines = schema.lines().peekable();
    while let Some(line) = lines.next() {
        let trimmed = line.trim();
        if trimmed.len() >= 3 && trimmed.chars().all(|c| c == '=') {
            let Some(next) = lines.next() else { break };
            let Some(name) = next.trim().strip_prefix("MSG:") else {
                return Err(format!(
                    "a section of the schema begins with `{}`, not `MSG: pkg/Type`",
                    next.trim()
                ));
            };
            sections.push((short_key(name.trim()), Vec::new()));
            continue;
        }
        if let Some(last) = sections.last_mut() {
            last.1.push(line);
        }
    }
    let index: HashMap<String, usize> = sections
        .iter()
        .enumerate()
        .map(|(k, (name, _))| (name.clone(), k))
        .collect();
    let by_short = |ty: &str| -> Vec<usize> {
        sections
            .iter()
            .enumerate()
            .filter(|(_, (name, _))| name.rsplit('/').next() == Some(ty))
            .map(|(k, _)| k)
            .collect()
    };
    let mut types = Vec::with_capacity(sections.len());
    for (owner, body) in &sections {
        let package = owner.split('/').next().unwrap_or("");
        let mut fields = Vec::new();
        for line in body {
            let code = line.split('#').next().unwrap_or("").trim();
            let mut words = code.split_whitespace();
            let (Some(ty), Some(name)) = (words.next(), words.next()) else {
                continue;
            };
            if name.contains('=') || words.next().is_some_and(|w| w.starts_with('=')) {
                continue; // a constant
            }
            let (base, arity) = match ty.split_once('[') {
                Some((b, rest)) => {
                    let inner = rest.trim_end_matches(']');
                    if inner.is_empty() || inner.starts_with("<=") {
                        (b, Arity::Sequence)
                    } else {
                        let n = inner
                            .parse()
                            .map_err(|_| format!("`{ty}`: an array size that is no number"))?;
                        (b, Arity::Fixed(n))
                    }
                }
                None => (ty, Arity::One),
            };
            let base = base.split("<=").next().unwrap_or(base);
            let kind = if let Some(p) = Prim::of(base) {
                Kind::Prim(p)
            } else if base == "string" {
                Kind::Text
            } else if base == "wstring" {
                return Err(format!("field `{name}`: wstring is not read"));
            } else {
                let key = if base.contains('/') {
                    short_key(base)
                } else if base == "Header" {
                    "std_msgs/Header".to_string()
                } else {
                    format!("{package}/{base}")
                };
                let short = key.rsplit('/').next().unwrap_or(&key).to_string();
                let k = match index.get(&key) {
                    Some(&k) => k,
                    None => match by_short(&short).as_slice() {
                        [k] => *k,
                        _ => {
                            return Err(format!(
                                "field `{name}`: its type {base} is not defined in the schema"
                            ));
                        }
                    },
                };
                Kind::Record(k)
            };
            fields.push(Field {
                name: name.to_string(),
                kind,
                arity,
            });
        }
        types.push(fields);
    }
    if types.first().is_none_or(|f| f.is_empty()) {
        return Err("the schema has no fields".into());
    }
    Ok(types)
}

/// Whether record type `k` is a position: `x`, `y` and `z` numbers first.
fn is_xyz(types: &[Vec<Field>], k: usize) -> bool {
    let f = &types[k];
    f.len() >= 3
        && ["x", "y", "z"].iter().zip(f).all(|(n, field)| {
            field.name == *n
                && matches!(field.kind, Kind::Prim(p) if p == Prim::F64 || p == Prim::F32)
                && field.arity == Arity::One
        })
}

/// The path to the first position in record type `k` (single records only,
/// by [`POSITIONS`] at each level before deeper ones).
fn find_position(types: &[Vec<Field>], k: usize, depth: usize) -> Option<Vec<usize>> {
    if depth > MAX_DEPTH {
        return None;
    }
    let fields = &types[k];
    let records = || {
        fields
            .iter()
            .enumerate()
            .filter_map(|(i, f)| match (f.kind, f.arity) {
                (Kind::Record(r), Arity::One) if !NOT_A_POSE.iter().any(|n| f.name.contains(n)) => {
                    Some((i, f, r))
                }
                _ => None,
            })
    };
    for wanted in POSITIONS {
        if let Some((i, _, _)) = records().find(|(_, f, r)| f.name == wanted && is_xyz(types, *r)) {
            return Some(vec![i]);
        }
    }
    records().find_map(|(i, _, r)| {
        let mut path = find_position(types, r, depth + 1)?;
        path.insert(0, i);
        Some(path)
    })
}

/// A sequence of named positions in the message (at its top, or in a record
/// at its top).
fn find_named(types: &[Vec<Field>]) -> Option<Target> {
    let in_record = |k: usize, prefix: Vec<usize>| -> Option<Target> {
        types[k].iter().enumerate().find_map(|(i, f)| {
            let (Kind::Record(elem), Arity::Sequence) = (f.kind, f.arity) else {
                return None;
            };
            let texts: Vec<(usize, &Field)> = types[elem]
                .iter()
                .enumerate()
                .filter(|(_, g)| g.kind == Kind::Text && g.arity == Arity::One)
                .collect();
            let name = NAMES
                .iter()
                .find_map(|n| texts.iter().find(|(_, g)| g.name == *n))
                .or(texts.first())
                .map(|(j, _)| *j)?;
            let position = find_position(types, elem, 0)?;
            let mut list = prefix.clone();
            list.push(i);
            Some(Target::Named {
                list,
                name,
                position,
            })
        })
    };
    in_record(0, Vec::new()).or_else(|| {
        types[0]
            .iter()
            .enumerate()
            .find_map(|(i, f)| match (f.kind, f.arity) {
                (Kind::Record(r), Arity::One) => in_record(r, vec![i]),
                _ => None,
            })
    })
}

/// `bodies[].pose.position` for a target.
fn describe(types: &[Vec<Field>], target: &Target) -> String {
    let names = |from: usize, path: &[usize]| -> Vec<String> {
        let mut k = from;
        path.iter()
            .map(|&i| {
                let f = &types[k][i];
                if let Kind::Record(r) = f.kind {
                    k = r;
                }
                f.name.clone()
            })
            .collect()
    };
    match target {
        Target::One(path) => names(0, path).join("."),
        Target::Named {
            list,
            name,
            position,
        } => {
            let list_names = names(0, list);
            let elem = list
                .iter()
                .try_fold(0, |k, &i| match types[k][i].kind {
                    Kind::Record(r) => Some(r),
                    _ => None,
                })
                .unwrap_or(0);
            format!(
                "{}[] named by {}, at {}",
                list_names.join("."),
                types[elem][*name].name,
                names(elem, position).join(".")
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BODIES: &str = "std_msgs/Header header\nuint16 frame_number\nBody[] bodies\nbool complete\n\
================================================================================\n\
MSG: lab_mocap_msgs/Body\nstring label\nuint8 tracked\nfloat32 residual_mm\ngeometry_msgs/Pose pose\nfloat64[3] velocity\n\
================================================================================\n\
MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
================================================================================\n\
MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n\
================================================================================\n\
MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n\
================================================================================\n\
MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n\
================================================================================\n\
MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";

    /// A CDR writer for the test: little-endian, aligned from the body.
    #[derive(Default)]
    struct W(Vec<u8>);
    impl W {
        fn pad(&mut self, n: usize) {
            while !self.0.len().is_multiple_of(n) {
                self.0.push(0);
            }
        }
        fn u8(&mut self, v: u8) {
            self.0.push(v);
        }
        fn u16(&mut self, v: u16) {
            self.pad(2);
            self.0.extend(v.to_le_bytes());
        }
        fn u32(&mut self, v: u32) {
            self.pad(4);
            self.0.extend(v.to_le_bytes());
        }
        fn f32(&mut self, v: f32) {
            self.pad(4);
            self.0.extend(v.to_le_bytes());
        }
        fn f64(&mut self, v: f64) {
            self.pad(8);
            self.0.extend(v.to_le_bytes());
        }
        fn text(&mut self, s: &str) {
            self.u32(s.len() as u32 + 1);
            self.0.extend(s.as_bytes());
            self.0.push(0);
        }
        fn message(self) -> Vec<u8> {
            let mut out = vec![0, 1, 0, 0];
            out.extend(self.0);
            out
        }
    }

    fn bodies_message(bodies: &[(&str, [f64; 3])]) -> Vec<u8> {
        let mut w = W::default();
        w.u32(17); // stamp
        w.u32(5);
        w.text("world");
        w.u16(9);
        w.u32(bodies.len() as u32);
        for (label, p) in bodies {
            w.text(label);
            w.u8(1);
            w.f32(0.4);
            for v in p {
                w.f64(*v);
            }
            for v in [0.0, 0.0, 0.0, 1.0] {
                w.f64(v);
            }
            for _ in 0..3 {
                w.f64(0.25);
            }
        }
        w.u8(1);
        w.message()
    }

    #[test]
    fn a_labs_own_array_of_named_bodies_is_read_through_its_schema() {
        let r = PoseReader::new("lab_mocap_msgs/msg/Bodies", BODIES, true).unwrap();
        assert_eq!(r.described, "bodies[] named by label, at pose.position");
        let bytes = bodies_message(&[("cf5", [0.15, -1.35, 0.5]), ("cf231", [1.2, 0.3, 0.49])]);
        assert_eq!(
            r.read(&bytes).unwrap(),
            vec![
                ("cf5".to_string(), [0.15, -1.35, 0.5]),
                ("cf231".to_string(), [1.2, 0.3, 0.49])
            ]
        );
        // Cut short: an error, never a panic.
        for n in 0..bytes.len() {
            assert!(r.read(&bytes[..n]).is_err(), "{n}");
        }
        // A sequence that claims more than the message holds.
        let mut huge = bytes.clone();
        huge[4 + 20..4 + 24].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(r.read(&huge).is_err());
    }

    #[test]
    fn one_robots_pose_skips_covariances_and_velocities() {
        let schema = "std_msgs/Header header\ngeometry_msgs/Twist twist_first\nPoseWithCovariance pose\n\
===\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
===\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n\
===\nMSG: geometry_msgs/Twist\nVector3 linear\nVector3 angular\n\
===\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n\
===\nMSG: geometry_msgs/PoseWithCovariance\nPose pose\nfloat64[36] covariance\n\
===\nMSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n\
===\nMSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n\
===\nMSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";
        let r = PoseReader::new("lab/msg/Odd", schema, false).unwrap();
        assert_eq!(r.described, "pose.pose.position");
        let mut w = W::default();
        w.u32(1);
        w.u32(2);
        w.text("map");
        for v in [9.0; 6] {
            w.f64(v);
        }
        for v in [0.3, 0.6, 0.5, 0.0, 0.0, 0.0, 1.0] {
            w.f64(v);
        }
        for _ in 0..36 {
            w.f64(0.0);
        }
        assert_eq!(
            r.read(&w.message()).unwrap(),
            vec![(String::new(), [0.3, 0.6, 0.5])]
        );
        // Asked for named bodies, it has none.
        assert!(PoseReader::new("lab/msg/Odd", schema, true).is_err());
    }

    #[test]
    fn schemas_without_poses_or_with_missing_types_are_refused() {
        assert!(PoseReader::new("std_msgs/msg/UInt32", "uint32 data\n", false).is_err());
        let e = PoseReader::new("lab/msg/A", "Missing position\n", false).unwrap_err();
        assert!(e.contains("Missing"), "{e}");
        assert!(PoseReader::new("lab/msg/A", "", false).is_err());
    }
}
