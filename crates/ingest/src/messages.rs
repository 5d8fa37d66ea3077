//! Reading one message of the bag: episode markers, the fixed entities, and
//! robot poses from the configured [`PoseSource`]. Each channel's schema is
//! compared once with ours: a channel whose schema is another type's is not
//! used (a warning, and its messages counted as undecodable), one that claims
//! another type but whose schema is ours is read (a warning). Messages that do
//! not decode are counted per topic with the first error.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_msgs::motion_capture_tracking_interfaces::NamedPoseArray;
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::tf2_msgs::TFMessage;
use swarm_msgs::topics::{ENTITIES_TOPIC, EPISODE_TOPIC, TF_TOPIC};
use swarm_msgs::{RosMessage, decode};

use super::dynamic::PoseReader;
use super::report::UndecodableTopic;
use super::{Clock, PoseSource, QualityReport, match_star, schema};
use swarm_bags::BagError;
use swarm_bags::reader::{ChannelInfo, MessageRef};

/// What one message held, as ingestion reads it.
#[derive(Debug, Clone, Copy)]
pub(super) enum Seen<'a> {
    /// An `/arena/episode` marker with its episode number.
    Marker(u32),
    /// The fixed entities.
    Entities(&'a PoseArray),
    /// One robot's position, metres.
    Pose {
        /// What the pattern's `*` stood for.
        robot: &'a str,
        /// x, y, z.
        position: [f64; 3],
    },
    /// A message of a robot's topic that could not be used (its channel's
    /// schema is another type's, or it did not decode): the robot exists.
    Unusable {
        /// What the pattern's `*` stood for.
        robot: &'a str,
    },
}

/// Refuses a message on a topic ingestion reads whose type is not `M`, unless
/// its channel's schema holds `M`'s fields.
fn expect_type<M: RosMessage>(m: &MessageRef) -> Result<(), BagError> {
    let c = &m.channel;
    if c.type_name == M::TYPE_NAME
        || schema::holds::<M>(&c.schema_encoding, &c.schema) == Some(true)
    {
        Ok(())
    } else {
        Err(BagError::WrongType {
            path: m.file.to_path_buf(),
            topic: c.topic.clone(),
            found: c.type_name.clone(),
            expected: M::TYPE_NAME.into(),
        })
    }
}

/// A channel as checked: its type and schema, and why its messages are not
/// used, if they are not.
#[derive(Debug)]
struct Checked {
    type_name: String,
    schema: String,
    unused: Option<String>,
}

/// A channel met, by its address, and the type its messages are read as.
type ChannelKey = (usize, &'static str);

/// Decodes the messages ingestion reads, and keeps what was odd about them.
#[derive(Debug)]
pub(super) struct Decoder<'o> {
    source: &'o PoseSource,
    clock: Clock,
    undecodable: u64,
    undecodable_topics: BTreeMap<String, UndecodableTopic>,
    warnings: Vec<String>,
    /// Per topic, its channels as checked (one per schema met).
    checked: HashMap<String, Vec<Checked>>,
    /// What [`Decoder::unused`] said of each channel met, by the channel's
    /// address and the type it was read as: the check compares the schema text
    /// (about a kilobyte), and a bag has millions of messages on a few channels.
    /// The `Arc` held here keeps the address from being reused.
    by_channel: HashMap<ChannelKey, (Arc<ChannelInfo>, Option<String>)>,
    /// Channels of a type we have no code for, read through their stored
    /// schema (or why not), by the channel's address.
    foreign: HashMap<usize, (Arc<ChannelInfo>, Option<Arc<PoseReader>>)>,
}

impl<'o> Decoder<'o> {
    /// Reads poses from `source` on `clock`.
    pub(super) fn new(source: &'o PoseSource, clock: Clock) -> Self {
        Self {
            source,
            clock,
            undecodable: 0,
            undecodable_topics: BTreeMap::new(),
            warnings: Vec::new(),
            checked: HashMap::new(),
            by_channel: HashMap::new(),
            foreign: HashMap::new(),
        }
    }

    /// Moves the counts and warnings into `report`.
    pub(super) fn into_report(self, report: &mut QualityReport) {
        report.undecodable += self.undecodable;
        report.undecodable_topics = self.undecodable_topics;
        report.warnings.extend(self.warnings);
    }

    /// Reads one message and hands what it holds, with its time, to `seen`.
    pub(super) fn visit(
        &mut self,
        m: &MessageRef,
        mut seen: impl FnMut(u64, Seen<'_>),
    ) -> Result<(), BagError> {
        let topic = m.channel.topic.as_str();
        let t = match self.clock {
            Clock::Publish if m.publish_time_ns != 0 => m.publish_time_ns,
            _ => m.log_time_ns,
        };
        if topic == EPISODE_TOPIC {
            if let Some(marker) = self.decoded::<UInt32>(m)? {
                seen(t, Seen::Marker(marker.data));
            }
            return Ok(());
        }
        if topic == ENTITIES_TOPIC {
            if let Some(array) = self.decoded::<PoseArray>(m)? {
                seen(t, Seen::Entities(&array));
            }
            return Ok(());
        }
        match self.source {
            PoseSource::PoseTopics(pattern) => {
                if let Some(robot) = match_star(pattern, topic) {
                    if let Some(reader) = self.foreign_reader::<PoseStamped>(m, false) {
                        let p = self
                            .read_foreign(m, &reader)
                            .and_then(|p| p.first().map(|p| p.1));
                        seen(t, robot_seen(robot, p));
                        return Ok(());
                    }
                    let p = self.decoded::<PoseStamped>(m)?.map(|p| p.pose.position);
                    seen(t, robot_seen(robot, p.map(|v| [v.x, v.y, v.z])));
                }
            }
            PoseSource::Odometry(pattern) => {
                if let Some(robot) = match_star(pattern, topic) {
                    let p = self.decoded::<Odometry>(m)?.map(|o| o.pose.pose.position);
                    seen(t, robot_seen(robot, p.map(|v| [v.x, v.y, v.z])));
                }
            }
            PoseSource::NamedPoses(poses_topic) => {
                if topic != poses_topic {
                    return Ok(());
                }
                if let Some(reader) = self.foreign_reader::<NamedPoseArray>(m, true) {
                    for (name, p) in self.read_foreign(m, &reader).unwrap_or_default() {
                        seen(t, robot_seen(&name, Some(p)));
                    }
                    return Ok(());
                }
                if let Some(array) = self.decoded::<NamedPoseArray>(m)? {
                    for named in &array.poses {
                        let v = named.pose.position;
                        seen(t, robot_seen(&named.name, Some([v.x, v.y, v.z])));
                    }
                }
            }
            PoseSource::Tf(pattern) => {
                if topic == TF_TOPIC
                    && let Some(tf) = self.decoded::<TFMessage>(m)?
                {
                    for tr in &tf.transforms {
                        if let Some(robot) = match_star(pattern, &tr.child_frame_id) {
                            let v = tr.transform.translation;
                            seen(t, robot_seen(robot, Some([v.x, v.y, v.z])));
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Whether messages of `m`'s channel are used: its schema is compared with
    /// `M`'s the first time the channel is met (a warning when it is not the
    /// type's); `Some(why not)` when they are not.
    fn unused<M: RosMessage>(&mut self, m: &MessageRef) -> Option<String> {
        let key = (Arc::as_ptr(m.channel) as usize, M::TYPE_NAME);
        if let Some((_, unused)) = self.by_channel.get(&key) {
            return unused.clone();
        }
        let unused = self.check_channel::<M>(m);
        self.by_channel
            .insert(key, (Arc::clone(m.channel), unused.clone()));
        unused
    }

    /// [`Decoder::unused`] for a channel not met before: the first channel of
    /// its topic, type and schema is checked, the others find it.
    fn check_channel<M: RosMessage>(&mut self, m: &MessageRef) -> Option<String> {
        let c = &m.channel;
        let known = self.checked.get(c.topic.as_str()).and_then(|all| {
            all.iter()
                .find(|k| k.type_name == c.type_name && k.schema == c.schema)
        });
        if let Some(k) = known {
            return k.unused.clone();
        }
        let mut unused = None;
        if c.type_name != M::TYPE_NAME {
            self.warnings.push(format!(
                "{}: the channel claims {}, but its schema holds the fields of {}: its messages are read as {}",
                c.topic,
                c.type_name,
                M::TYPE_NAME,
                M::TYPE_NAME
            ));
        } else if let Some(w) =
            schema::check::<M>(&c.topic, &c.type_name, &c.schema_encoding, &c.schema)
        {
            self.warnings.push(w.warning);
            unused = Some(w.error);
        }
        self.checked
            .entry(c.topic.clone())
            .or_default()
            .push(Checked {
                type_name: c.type_name.clone(),
                schema: c.schema.clone(),
                unused: unused.clone(),
            });
        unused
    }

    /// The reader of `m`'s channel through its stored schema, where the
    /// channel's type is another than `M` and its schema does not hold `M`'s
    /// fields (a type we have no code for); `named` for a message of every
    /// rigid body. `None` where `M` is read, or where the schema holds no
    /// poses (a warning says why; `M`'s reading then refuses the type).
    fn foreign_reader<M: RosMessage>(
        &mut self,
        m: &MessageRef,
        named: bool,
    ) -> Option<Arc<PoseReader>> {
        let c = m.channel;
        if c.type_name == M::TYPE_NAME
            || schema::holds::<M>(&c.schema_encoding, &c.schema) != Some(false)
        {
            return None;
        }
        let key = Arc::as_ptr(c) as usize;
        if let Some((_, reader)) = self.foreign.get(&key) {
            return reader.clone();
        }
        let reader = match PoseReader::new(&c.type_name, &c.schema, named) {
            Ok(r) => {
                self.warnings.push(format!(
                    "{}: {} is not a type swarmtwin has code for; its poses were read through the schema stored in the bag: {}",
                    c.topic, c.type_name, r.described
                ));
                Some(Arc::new(r))
            }
            Err(why) => {
                self.warnings.push(format!(
                    "{}: {} is not a type swarmtwin has code for, and {why}",
                    c.topic, c.type_name
                ));
                None
            }
        };
        self.foreign.insert(key, (Arc::clone(c), reader.clone()));
        reader
    }

    /// The poses of `m` by `reader`; `None`, counted per topic, when they do
    /// not decode.
    fn read_foreign(
        &mut self,
        m: &MessageRef,
        reader: &PoseReader,
    ) -> Option<Vec<(String, [f64; 3])>> {
        match reader.read(m.data) {
            Ok(poses) => Some(poses),
            Err(why) => {
                self.count_undecodable(m, why);
                None
            }
        }
    }

    /// Decodes `m` as `M` (refusing a topic of another type); `None`, counted
    /// per topic, when its channel is not used or it does not decode.
    fn decoded<M: RosMessage>(&mut self, m: &MessageRef) -> Result<Option<M>, BagError> {
        expect_type::<M>(m)?;
        let why = match self.unused::<M>(m) {
            None => match decode::<M>(m.data) {
                Ok(msg) => return Ok(Some(msg)),
                Err(e) => error_chain(&e),
            },
            Some(why) => why,
        };
        self.count_undecodable(m, why);
        Ok(None)
    }

    /// Counts `m` as not used as poses, per topic with the first reason.
    fn count_undecodable(&mut self, m: &MessageRef, why: String) {
        self.undecodable += 1;
        self.undecodable_topics
            .entry(m.channel.topic.clone())
            .or_insert_with(|| UndecodableTopic {
                count: 0,
                first_error: why,
            })
            .count += 1;
    }
}

/// What a robot's message held: its position, or that it could not be used.
fn robot_seen(robot: &str, position: Option<[f64; 3]>) -> Seen<'_> {
    match position {
        Some(position) => Seen::Pose { robot, position },
        None => Seen::Unusable { robot },
    }
}

/// An error and its causes on one line.
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        out.push_str(": ");
        out.push_str(&c.to_string());
        cause = c.source();
    }
    out
}
