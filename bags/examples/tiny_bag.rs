//! Writes a tiny bag (one robot, 30 poses, an episode marker): a seed for the
//! bag-reader fuzz target and the smallest example of the writer.
//!
//! `cargo run -p swarm_bags --example tiny_bag -- OUT_DIR`

use swarm_bags::{BagWriter, QosProfile, WriterOptions};
use swarm_msgs::geometry_msgs::PoseStamped;
use swarm_msgs::std_msgs::UInt32;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).ok_or("usage: tiny_bag OUT_DIR")?;
    let mut writer = BagWriter::create(std::path::Path::new(&out), WriterOptions::default())?;
    let marker = writer.add_topic::<UInt32>(
        swarm_msgs::topics::EPISODE_TOPIC,
        vec![QosProfile::latched()],
    );
    let pose = writer
        .add_topic::<PoseStamped>(&swarm_msgs::topics::pose_topic(0), vec![QosProfile::pose()]);
    // 2026-01-01T00:00:00Z, where a recorded pool's clock starts.
    let t0 = 1_767_225_600_000_000_000;
    writer.write(marker, t0, t0, &UInt32 { data: 0 })?;
    for k in 0..30u64 {
        let t = t0 + k * 50_000_000;
        writer.write(
            pose,
            t,
            t,
            &swarm_msgs::topics::pose_message(t, 0.15 + 0.01 * k as f64, 0.45, 0.5),
        )?;
    }
    writer.finish()?;
    Ok(())
}
