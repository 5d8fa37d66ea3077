//! swarmtwin's bags: rosbag2-compatible MCAP folders that `ros2 bag info`,
//! `ros2 bag play`, Foxglove, the Python `mcap` and `rosbags` libraries open, and
//! that bags from those tools can be read from. This crate is the format alone:
//! writer, reader, `metadata.yaml`, QoS profiles and recovery of a bag cut off
//! mid-write. What a swarm's bag means (robots, episodes, cells) is
//! `swarm_ingest`'s.
//!
//! ```
//! use swarm_bags::{Bag, BagWriter, Damage, QosProfile, WriterOptions};
//! use swarm_msgs::{decode, std_msgs::UInt32};
//!
//! let dir = std::env::temp_dir().join(format!("swarm_bags_doc_{}", std::process::id()));
//! let _ = std::fs::remove_dir_all(&dir);
//! let mut writer = BagWriter::create(&dir, WriterOptions::default()).unwrap();
//! let topic = writer.add_topic::<UInt32>("/arena/episode", vec![QosProfile::latched()]);
//! writer.write(topic, 1_000, 1_000, &UInt32 { data: 7 }).unwrap();
//! writer.finish().unwrap();
//!
//! let mut seen = Vec::new();
//! Bag::open(&dir).unwrap().read(Damage::Refuse, |m| {
//!     seen.push(decode::<UInt32>(m.data).unwrap().data);
//!     Ok(())
//! }).unwrap();
//! assert_eq!(seen, [7]);
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

pub mod error;
pub mod metadata;
pub mod qos;
pub mod reader;
pub mod recover;
pub mod writer;

pub use error::BagError;
pub use qos::QosProfile;
pub use reader::{Bag, BagSummary, ChannelInfo, Damage, MessageRef, ReadReport};
pub use recover::{RecoverReport, recover, recover_into};
pub use writer::{BagWriter, TopicId, WriterOptions};
