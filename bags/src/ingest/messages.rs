//! Reading one message of the bag: episode markers, the fixed entities, and
//! robot poses from the configured [`PoseSource`].

use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::tf2_msgs::TFMessage;
use swarm_msgs::{RosMessage, decode};
use swarm_sim::Cell;

use super::{Clock, Ingest, PoseSource, match_star};
use crate::error::BagError;
use crate::reader::MessageRef;
use swarm_msgs::topics::{ENTITIES_TOPIC, EPISODE_TOPIC};

/// Refuses a message on a topic ingestion reads whose type is not `M`.
fn expect_type<M: RosMessage>(m: &MessageRef) -> Result<(), BagError> {
    if m.channel.type_name == M::TYPE_NAME {
        Ok(())
    } else {
        Err(BagError::WrongType {
            path: m.file.to_path_buf(),
            topic: m.channel.topic.clone(),
            found: m.channel.type_name.clone(),
            expected: M::TYPE_NAME.into(),
        })
    }
}

impl Ingest<'_> {
    /// Reads one message: a marker, the fixed entities, a pose, or nothing of
    /// interest.
    pub(super) fn message(&mut self, m: &MessageRef) -> Result<(), BagError> {
        let topic = m.channel.topic.as_str();
        let t = match self.options.clock {
            Clock::Publish if m.publish_time_ns != 0 => m.publish_time_ns,
            _ => m.log_time_ns,
        };
        if topic == EPISODE_TOPIC {
            expect_type::<UInt32>(m)?;
            if let Some(marker) = self.decoded::<UInt32>(m) {
                self.marker(t, marker.data);
            }
            return Ok(());
        }
        if topic == ENTITIES_TOPIC {
            expect_type::<PoseArray>(m)?;
            self.open_pending(t);
            if let Some(array) = self.decoded::<PoseArray>(m) {
                self.entities(&array);
            }
            return Ok(());
        }
        self.robot_poses(m, topic, t)
    }

    /// Decodes `m` as `M`, counting it as undecodable if it is not one.
    fn decoded<M: RosMessage>(&mut self, m: &MessageRef) -> Option<M> {
        let decoded = decode::<M>(m.data).ok();
        if decoded.is_none() {
            self.report.undecodable += 1;
        }
        decoded
    }

    /// Compares `/arena/entities` with the scenario's fixed cells.
    fn entities(&mut self, array: &PoseArray) {
        let found: Vec<Option<Cell>> = array
            .poses
            .iter()
            .map(|p| self.map.cell_of(p.position.x, p.position.y))
            .collect();
        if found.iter().copied().collect::<Option<Vec<_>>>().as_deref() != Some(&self.entities[..])
        {
            self.report.entities_mismatch = true;
        }
    }

    /// The poses `m` carries (on `topic`, at `t`), if it is one of the source's.
    fn robot_poses(&mut self, m: &MessageRef, topic: &str, t: u64) -> Result<(), BagError> {
        let options = self.options;
        match &options.source {
            PoseSource::PoseTopics(pattern) => {
                if let Some(robot) = match_star(pattern, topic) {
                    expect_type::<PoseStamped>(m)?;
                    if let Some(p) = self.decoded::<PoseStamped>(m) {
                        self.pose(robot, t, p.pose.position.x, p.pose.position.y);
                    }
                }
            }
            PoseSource::Odometry(pattern) => {
                if let Some(robot) = match_star(pattern, topic) {
                    expect_type::<Odometry>(m)?;
                    if let Some(o) = self.decoded::<Odometry>(m) {
                        self.pose(robot, t, o.pose.pose.position.x, o.pose.pose.position.y);
                    }
                }
            }
            PoseSource::Tf(pattern) => {
                if topic == swarm_msgs::topics::TF_TOPIC {
                    expect_type::<TFMessage>(m)?;
                    if let Some(tf) = self.decoded::<TFMessage>(m) {
                        for tr in &tf.transforms {
                            if let Some(robot) = match_star(pattern, &tr.child_frame_id) {
                                let v = tr.transform.translation;
                                self.pose(robot, t, v.x, v.y);
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }
}
