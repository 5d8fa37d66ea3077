//! Recording control-layer episodes as the observer records a live swarm: the
//! episode flown through the motion layer and written as 20 Hz `/cf{i}/pose`
//! (PoseStamped, frame `world`), `/arena/entities` (PoseArray) and
//! `/arena/episode` (UInt32, at each reset).

use std::path::Path;

use swarm_bags::metadata::Metadata;
use swarm_bags::{BagError, BagWriter, QosProfile, TopicId, WriterOptions};
use swarm_msgs::builtin_interfaces::Time;
use swarm_msgs::geometry_msgs::{Point, PoseArray, PoseStamped};
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::topics::{
    ENTITIES_TOPIC, EPISODE_TOPIC, entities_message, pose_message, pose_topic,
};
use swarm_sim::motion::{Trace, entity_positions, fly_cells};
use swarm_sim::{Cell, MotionWorld, Scenario};

/// 2026-01-01T00:00:00Z: where the simulated clock of a recorded pool starts.
pub const POOL_START_NS: u64 = 1_767_225_600_000_000_000;

/// A stamp from nanoseconds since the epoch.
pub fn stamp(ns: u64) -> Time {
    Time::from_nanos(ns)
}

/// Writes episodes into a bag, one after another on a simulated clock.
pub struct PoolRecorder {
    writer: BagWriter,
    scenario: Scenario,
    world: MotionWorld,
    poses: Vec<TopicId>,
    entities: TopicId,
    episode: TopicId,
    clock_ns: u64,
    pose: PoseStamped,
}

impl PoolRecorder {
    /// A recorder writing a new bag at `dir`; the first episode starts at
    /// `start_ns` (ns since the epoch).
    pub fn create(
        dir: &Path,
        scenario: &Scenario,
        options: WriterOptions,
        start_ns: u64,
    ) -> Result<Self, BagError> {
        let mut writer = BagWriter::create(dir, options)?;
        let episode = writer.add_topic::<UInt32>(EPISODE_TOPIC, vec![QosProfile::latched()]);
        let entities = writer.add_topic::<PoseArray>(ENTITIES_TOPIC, vec![QosProfile::latched()]);
        let poses = (0..scenario.n_agents())
            .map(|i| writer.add_topic::<PoseStamped>(&pose_topic(i), vec![QosProfile::pose()]))
            .collect();
        Ok(Self {
            writer,
            world: MotionWorld::new(scenario),
            scenario: scenario.clone(),
            poses,
            entities,
            episode,
            clock_ns: start_ns,
            pose: pose_message(0, 0.0, 0.0, 0.0),
        })
    }

    /// Flies `cells` (`[step][agent]`, the start first) and writes the episode
    /// numbered `index`. Returns the motion trace.
    pub fn record(&mut self, index: u32, cells: &[Vec<Cell>]) -> Result<Trace, BagError> {
        let t0 = self.clock_ns;
        self.writer
            .write(self.episode, t0, t0, &UInt32 { data: index })?;
        let entities = entities_message(t0, &entity_positions(&self.scenario));
        self.writer.write(self.entities, t0, t0, &entities)?;
        let trace = fly_cells(&mut self.world, cells)
            .map_err(|e| BagError::Usage(format!("episode {index}: {e}")))?;
        for (s, &t) in trace.times_s.iter().enumerate() {
            let ns = t0 + (t * 1e9).round() as u64;
            for (agent, &topic) in self.poses.iter().enumerate() {
                let p = trace.at(s, agent);
                self.pose.header.stamp = stamp(ns);
                self.pose.pose.position = Point {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                };
                self.writer.write(topic, ns, ns, &self.pose)?;
            }
        }
        let last = trace.times_s.last().copied().unwrap_or(0.0);
        // The next episode starts one pose period after this one's last sample.
        self.clock_ns = t0 + ((last + 1.0 / trace.rate_hz) * 1e9).round() as u64;
        Ok(trace)
    }

    /// Finishes the bag.
    pub fn finish(self) -> Result<Metadata, BagError> {
        self.writer.finish()
    }
}
