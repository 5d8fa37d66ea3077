//! `bench bag`: writing, reading and ingesting bags, timed in a scratch folder
//! that is removed however the benchmark ends.

use std::time::Instant;

use anyhow::Context;
use serde::Serialize;
use swarm_sim::Scenario;

/// What `bench bag` measures.
#[derive(Debug, Serialize)]
pub struct BagBench {
    /// PoseStamped messages written per second (CDR encoding, zstd chunks of
    /// 1 MiB, indexes and summary included).
    pub bag_write_msgs_per_s: f64,
    /// Messages read, CRC-checked and decoded as PoseStamped per second.
    pub bag_read_msgs_per_s: f64,
    /// Messages in the write/read benchmark.
    pub bag_messages: u64,
    /// Seconds to ingest a pool of `bag_pool_episodes` episodes into demonstrations.
    pub bag_ingest_pool_s: f64,
    /// Episodes in that pool (scripted swarm, 20 Hz poses of 3 robots).
    pub bag_pool_episodes: u32,
    /// Messages in that pool.
    pub bag_pool_messages: u64,
    /// Bytes of that pool on disk.
    pub bag_pool_bytes: u64,
}

/// Messages in the write/read benchmark.
const BAG_MESSAGES: u64 = 2_000_000;

/// Writes [`BAG_MESSAGES`] PoseStamped messages of 3 robots to a bag in `dir`
/// and reads them back: the write and read seconds, and the messages read.
fn write_and_read(
    dir: &std::path::Path,
    options: &swarm_bags::WriterOptions,
) -> anyhow::Result<(f64, f64, u64)> {
    use swarm_bags::{Bag, BagWriter, Damage, QosProfile};
    use swarm_msgs::geometry_msgs::PoseStamped;
    let start = Instant::now();
    let mut writer = BagWriter::create(dir, options.clone())?;
    let topics: Vec<_> = (0..3)
        .map(|i| {
            writer.add_topic::<PoseStamped>(
                &swarm_msgs::topics::pose_topic(i),
                vec![QosProfile::pose()],
            )
        })
        .collect();
    let mut msg = swarm_msgs::topics::pose_message(0, 0.0, 0.0, 0.5);
    for k in 0..BAG_MESSAGES {
        let ns = swarm_ingest::pool::POOL_START_NS + k * 16_666_667;
        msg.header.stamp = swarm_msgs::builtin_interfaces::Time::from_nanos(ns);
        msg.pose.position.x = (k % 300) as f64 * 0.01;
        writer.write(topics[(k % 3) as usize], ns, ns, &msg)?;
    }
    writer.finish()?;
    let write_s = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let bag = Bag::open(dir)?;
    let mut sum = 0.0;
    let report = bag.read(Damage::Refuse, |m| {
        let p: PoseStamped =
            swarm_msgs::decode(m.data).map_err(|e| swarm_bags::BagError::Usage(e.to_string()))?;
        sum += p.pose.position.x;
        Ok(())
    })?;
    std::hint::black_box(sum);
    let read_s = start.elapsed().as_secs_f64();
    Ok((write_s, read_s, report.messages))
}

/// Records `pool_episodes` scripted homing episodes as a pool in `pool_dir`
/// and times ingesting it: the seconds, and the pool's messages and bytes.
fn ingest_pool(
    pool_dir: &std::path::Path,
    options: swarm_bags::WriterOptions,
    pool_episodes: u32,
) -> anyhow::Result<(f64, u64, u64)> {
    use swarm_bags::Bag;
    use swarm_ingest::{IngestOptions, PoolRecorder, ingest};
    let scenario = Scenario::resolve("homing")?;
    let episodes = swarm_sim::run_episodes(
        &scenario,
        &mut swarm_sim::scripted_for(&scenario),
        pool_episodes as usize,
        0,
        &swarm_sim::Init::Random,
        true,
    )?;
    let mut recorder = PoolRecorder::create(
        pool_dir,
        &scenario,
        options,
        swarm_ingest::pool::POOL_START_NS,
    )?;
    for (k, ep) in episodes.iter().enumerate() {
        recorder.record(k as u32, ep.cells.as_deref().unwrap_or_default())?;
    }
    let meta = recorder.finish()?;
    let pool_bag = Bag::open(pool_dir)?;
    let pool_bytes = pool_bag
        .files
        .iter()
        .filter_map(|f| std::fs::metadata(f).ok())
        .map(|m| m.len())
        .sum();
    let start = Instant::now();
    let (demos, _) = ingest(&pool_bag, &scenario, &IngestOptions::default())?;
    let ingest_s = start.elapsed().as_secs_f64();
    anyhow::ensure!(
        demos.len() == pool_episodes as usize,
        "ingested {} of {pool_episodes} episodes",
        demos.len()
    );
    Ok((
        ingest_s,
        meta.rosbag2_bagfile_information.message_count,
        pool_bytes,
    ))
}

/// Writes, reads and ingests bags in a scratch folder.
pub fn bench_bag(pool_episodes: u32) -> anyhow::Result<BagBench> {
    use swarm_bags::WriterOptions;
    /// Removes the scratch folder however the benchmark ends.
    struct Scratch(std::path::PathBuf);
    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
    let guard =
        Scratch(std::env::temp_dir().join(format!("swarmtwin-bench-bag-{}", std::process::id())));
    let scratch = guard.0.clone();
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch).with_context(|| format!("creating {}", scratch.display()))?;
    let options = WriterOptions {
        flush_every_ns: None,
        ..WriterOptions::default()
    };
    let (write_s, read_s, read_messages) = write_and_read(&scratch.join("write"), &options)?;
    let (ingest_s, pool_messages, pool_bytes) =
        ingest_pool(&scratch.join("pool"), options, pool_episodes)?;
    drop(guard);
    Ok(BagBench {
        bag_write_msgs_per_s: BAG_MESSAGES as f64 / write_s,
        bag_read_msgs_per_s: read_messages as f64 / read_s,
        bag_messages: BAG_MESSAGES,
        bag_ingest_pool_s: ingest_s,
        bag_pool_episodes: pool_episodes,
        bag_pool_messages: pool_messages,
        bag_pool_bytes: pool_bytes,
    })
}
