//! `swarmtwin bench soak`: an hour of recording (`--minutes` shortens it). This
//! process publishes `--robots` PoseStamped topics at `--rate-hz` each, on a
//! private DDS domain kept on loopback, to the observer running as a separate
//! process with bag splitting on; it samples the observer's resident memory
//! every minute. Then it stops the observer and reads the bag back: messages
//! lost, files written and their size, and the longest pause in the recording
//! (log time between consecutive messages), so that a slow leak or a stall at a
//! file split shows.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use serde::Serialize;
use swarm_bags::{Bag, Damage};
use swarm_msgs::geometry_msgs::PoseStamped;
use swarm_proc::rss_mib;
use swarm_ros as ros;

use crate::bench::{publish_tick, robots_on, start_observer, stop_observer};

/// What `bench soak` measures.
#[derive(Debug, Serialize)]
pub struct SoakBench {
    /// Robots (topics).
    pub soak_robots: usize,
    /// Poses per second per robot.
    pub soak_rate_hz: f64,
    /// Minutes of publishing.
    pub soak_minutes: f64,
    /// The observer starts a new file every this many seconds.
    pub soak_split_every_s: f64,
    /// Messages published.
    pub soak_published: u64,
    /// Messages in the bag.
    pub soak_written: u64,
    /// Published but not in the bag.
    pub soak_lost: u64,
    /// The observer's resident memory once the robots are discovered, MiB.
    pub soak_rss_start_mib: f64,
    /// After the first minute of publishing, MiB.
    pub soak_rss_first_minute_mib: f64,
    /// At the end of publishing, MiB.
    pub soak_rss_end_mib: f64,
    /// `end / first minute - 1`.
    pub soak_rss_growth: f64,
    /// The resident memory at the end of every minute, MiB.
    pub soak_rss_per_minute_mib: Vec<f64>,
    /// `.mcap` files written.
    pub soak_bag_files: usize,
    /// Their total size, MB.
    pub soak_bag_mb: f64,
    /// The longest time between consecutive messages' log times, ms (a stall).
    pub soak_max_pause_ms: f64,
    /// Messages per wall second written.
    pub soak_msgs_per_s: f64,
}

/// Runs the soak: `robots` x `rate_hz` for `minutes`, a new file every
/// `split_every_s`.
pub fn bench_soak(
    robots: usize,
    rate_hz: f64,
    minutes: f64,
    split_every_s: f64,
) -> anyhow::Result<SoakBench> {
    let scratch = std::env::temp_dir().join(format!("swarmtwin-bench-soak-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    let bag_dir = scratch.join("bag");
    let domain = 170 + (std::process::id() % 30) as u16;
    let split = format!("{split_every_s}");
    let observer = start_observer(&bag_dir, domain, &["--max-bag-duration", &split])?;
    let pid = observer.id().to_string();
    let context = ros::context_on(domain, true)?;
    let (_node, pubs) = robots_on(&context, robots)?;
    let rss_start = rss_mib(&pid).context("reading the observer's memory")?;
    let run = publish(&pubs, rate_hz, minutes, &pid);
    std::thread::sleep(Duration::from_secs(2));
    stop_observer(observer)?;
    let bag = read_back(&bag_dir)?;
    let _ = std::fs::remove_dir_all(&scratch);
    let first = run.rss_per_minute.first().copied().unwrap_or(rss_start);
    let end = run.rss_per_minute.last().copied().unwrap_or(rss_start);
    Ok(SoakBench {
        soak_robots: robots,
        soak_rate_hz: rate_hz,
        soak_minutes: minutes,
        soak_split_every_s: split_every_s,
        soak_published: run.published,
        soak_written: bag.messages,
        soak_lost: run.published.saturating_sub(bag.messages),
        soak_rss_start_mib: rss_start,
        soak_rss_first_minute_mib: first,
        soak_rss_end_mib: end,
        soak_rss_growth: end / first - 1.0,
        soak_rss_per_minute_mib: run.rss_per_minute,
        soak_bag_files: bag.files,
        soak_bag_mb: bag.bytes as f64 / 1e6,
        soak_max_pause_ms: bag.max_pause_ns as f64 / 1e6,
        soak_msgs_per_s: bag.messages as f64 / run.publishing_s,
    })
}

/// What publishing measured.
struct Published {
    published: u64,
    /// The observer's resident memory at the end of each minute (and at the
    /// end of a last, partial one), MiB.
    rss_per_minute: Vec<f64>,
    publishing_s: f64,
}

/// Publishes one pose on each of `pubs` at `rate_hz` for `minutes`, reading
/// the resident memory of process `pid` at the end of every minute.
fn publish(
    pubs: &[ros2_client::Publisher<PoseStamped>],
    rate_hz: f64,
    minutes: f64,
    pid: &str,
) -> Published {
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let ticks = (minutes * 60.0 * rate_hz).round() as u64;
    let per_minute = (60.0 * rate_hz).round() as u64;
    let mut published = 0u64;
    let mut rss_per_minute = Vec::new();
    let start = Instant::now();
    for k in 0..ticks {
        let due = start + period.mul_f64(k as f64);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        published += publish_tick(pubs, k);
        if (k + 1) % per_minute.max(1) == 0 || k + 1 == ticks {
            rss_per_minute.push(rss_mib(pid).unwrap_or(f64::NAN));
        }
    }
    Published {
        published,
        rss_per_minute,
        publishing_s: start.elapsed().as_secs_f64(),
    }
}

/// What the bag holds.
struct ReadBack {
    messages: u64,
    files: usize,
    bytes: u64,
    max_pause_ns: u64,
}

/// Counts the bag at `dir`: messages, files, bytes and the longest pause
/// between consecutive log times.
fn read_back(dir: &Path) -> anyhow::Result<ReadBack> {
    let files = swarm_bags::reader::mcap_files_in(dir)?;
    let bytes = files
        .iter()
        .map(|f| std::fs::metadata(f).map(|m| m.len()).unwrap_or(0))
        .sum();
    let bag = Bag::open(dir)?;
    let (mut messages, mut last, mut max_pause_ns) = (0u64, None::<u64>, 0u64);
    bag.read(Damage::Refuse, |m| {
        messages += 1;
        if let Some(t) = last {
            max_pause_ns = max_pause_ns.max(m.log_time_ns.saturating_sub(t));
        }
        last = Some(last.map_or(m.log_time_ns, |t| t.max(m.log_time_ns)));
        Ok(())
    })?;
    Ok(ReadBack {
        messages,
        files: files.len(),
        bytes,
        max_pause_ns,
    })
}
