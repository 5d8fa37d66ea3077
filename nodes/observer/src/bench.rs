//! `swarmtwin bench observer`: the observer as a lab runs it, a separate process
//! recording robots over DDS. This process publishes `--robots` PoseStamped
//! topics at `--rate-hz` each for `--observer-seconds` (stamped with the wall
//! clock at publication), on a private DDS domain kept on loopback; then it stops
//! the observer, reads the bag, and reports messages per second, the share lost,
//! the publish-to-write latency (log time minus stamp) and the observer's peak
//! memory.

use std::ffi::OsStr;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use serde::Serialize;
use swarm_bags::{Bag, Damage};
use swarm_msgs::geometry_msgs::PoseStamped;
use swarm_msgs::topics::pose_message;
use swarm_proc::{Node, node_command, peak_rss_mib};
use swarm_ros as ros;
use swarm_sim::stats::percentile;

/// What `bench observer` measures.
#[derive(Debug, Serialize)]
pub struct ObserverBench {
    /// Messages the observer wrote per wall second of publishing.
    pub observer_msgs_per_s: f64,
    /// `1 - written / published`.
    pub observer_drop_ratio: f64,
    /// 99th percentile of log time minus header stamp (publication), ms.
    pub observer_latency_p99_ms: f64,
    /// Median of the same, ms.
    pub observer_latency_p50_ms: f64,
    /// The observer's peak resident memory (VmHWM), MiB.
    pub observer_peak_rss_mib: f64,
    /// Messages published.
    pub observer_published: u64,
    /// Messages in the bag.
    pub observer_written: u64,
    /// Robots (topics).
    pub observer_robots: usize,
    /// Poses per second per robot.
    pub observer_rate_hz: f64,
    /// Seconds of publishing.
    pub observer_seconds: f64,
    /// QoS of the robots' publishers.
    pub observer_qos: &'static str,
}

/// Runs the benchmark.
pub fn bench_observer(robots: usize, rate_hz: f64, seconds: f64) -> anyhow::Result<ObserverBench> {
    let scratch =
        std::env::temp_dir().join(format!("swarmtwin-bench-observer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    let bag_dir = scratch.join("bag");
    let domain = 200 + (std::process::id() % 30) as u16;
    let observer = start_observer(&bag_dir, domain, &[])?;
    let pid = observer.id().to_string();
    let context = ros::context_on(domain, true)?;
    let (_node, pubs) = robots_on(&context, robots)?;
    let run = publish(&pubs, rate_hz, seconds, &pid);
    std::thread::sleep(Duration::from_secs(2));
    let peak = run.peak_rss_mib.max(peak_rss_mib(&pid).unwrap_or(0.0));
    stop_observer(observer)?;
    let latencies = latencies_ms(&bag_dir, run.published)?;
    let written = latencies.len() as u64;
    let _ = std::fs::remove_dir_all(&scratch);
    Ok(ObserverBench {
        observer_msgs_per_s: written as f64 / run.publishing_s,
        observer_drop_ratio: 1.0 - written as f64 / run.published.max(1) as f64,
        observer_latency_p99_ms: percentile(&latencies, 0.99),
        observer_latency_p50_ms: percentile(&latencies, 0.5),
        observer_peak_rss_mib: peak,
        observer_published: run.published,
        observer_written: written,
        observer_robots: robots,
        observer_rate_hz: rate_hz,
        observer_seconds: seconds,
        observer_qos: "reliable, volatile, keep last 10 (the robots'); the observer matches it",
    })
}

/// Starts this executable as the observer of the robots' topics on `domain`,
/// recording to `bag_dir` with `extra` flags, its output discarded.
pub(crate) fn start_observer(bag_dir: &Path, domain: u16, extra: &[&str]) -> anyhow::Result<Node> {
    let exe = std::env::current_exe().context("finding the swarmtwin executable")?;
    let mut args = vec![
        OsStr::new("observe"),
        OsStr::new("--out"),
        bag_dir.as_os_str(),
        OsStr::new("--topics"),
        OsStr::new("/bench/cf*/pose"),
        OsStr::new("--quiet"),
        OsStr::new("--json"),
    ];
    args.extend(extra.iter().map(OsStr::new));
    let mut cmd = node_command(&exe, domain, &args);
    cmd.stdout(Stdio::null()).stderr(Stdio::null());
    Node::spawn("the benchmark's observer", &mut cmd).context("starting the observer")
}

/// The benchmark's robots: a node on `context` with a reliable PoseStamped
/// publisher on `/bench/cf{i}/pose` for each of `robots`, once discovery has
/// had time to match them with the observer.
pub(crate) fn robots_on(
    context: &ros2_client::Context,
    robots: usize,
) -> anyhow::Result<(ros2_client::Node, Vec<ros2_client::Publisher<PoseStamped>>)> {
    let mut node = ros::node(context, "swarmtwin_bench_robots")?;
    let pubs = (0..robots)
        .map(|i| {
            ros::publisher::<PoseStamped>(
                &mut node,
                &format!("/bench/cf{}/pose", i + 1),
                &ros::reliable(10),
            )
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    // Discovery and matching, before the clock starts.
    std::thread::sleep(Duration::from_secs(4));
    Ok((node, pubs))
}

/// Publishes tick `k`'s pose on each of `pubs`, stamped with the wall clock;
/// returns how many went out.
pub(crate) fn publish_tick(pubs: &[ros2_client::Publisher<PoseStamped>], k: u64) -> u64 {
    let mut published = 0;
    for (i, p) in pubs.iter().enumerate() {
        let msg = pose_message(
            ros::now_ns(),
            0.01 * i as f64,
            0.001 * (k % 1000) as f64,
            0.5,
        );
        if p.publish(msg).is_ok() {
            published += 1;
        }
    }
    published
}

/// What publishing measured.
struct Published {
    /// Messages published.
    published: u64,
    /// The observer's peak memory seen while publishing, MiB.
    peak_rss_mib: f64,
    /// Wall seconds of publishing.
    publishing_s: f64,
}

/// Publishes one pose on each of `pubs` at `rate_hz` for `seconds`, stamped with
/// the wall clock, reading the peak memory of process `pid` once a second.
fn publish(
    pubs: &[ros2_client::Publisher<PoseStamped>],
    rate_hz: f64,
    seconds: f64,
    pid: &str,
) -> Published {
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let ticks = (seconds * rate_hz).round() as u64;
    let mut published = 0u64;
    let mut peak = 0.0f64;
    let start = Instant::now();
    for k in 0..ticks {
        let due = start + period * k as u32;
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        published += publish_tick(pubs, k);
        if k % (rate_hz as u64).max(1) == 0 {
            peak = peak.max(peak_rss_mib(pid).unwrap_or(0.0));
        }
    }
    Published {
        published,
        peak_rss_mib: peak,
        publishing_s: start.elapsed().as_secs_f64(),
    }
}

/// Stops the observer as ctrl-c would, so that it finishes its bag.
pub(crate) fn stop_observer(observer: Node) -> anyhow::Result<()> {
    let status = observer
        .interrupt(Duration::from_secs(60))
        .context("waiting for the observer")?;
    if !status.success() {
        anyhow::bail!("the benchmark's observer failed ({status})");
    }
    Ok(())
}

/// Log time minus publish time of every message in the bag at `dir`, ms, sorted.
fn latencies_ms(dir: &Path, published: u64) -> anyhow::Result<Vec<f64>> {
    let bag = Bag::open(dir)?;
    let mut latencies = Vec::with_capacity(published as usize);
    bag.read(Damage::Refuse, |m| {
        latencies.push(m.log_time_ns.saturating_sub(m.publish_time_ns) as f64 / 1e6);
        Ok(())
    })?;
    latencies.sort_by(f64::total_cmp);
    Ok(latencies)
}
