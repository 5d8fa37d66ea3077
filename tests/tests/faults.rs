//! The observer under faults (docs/reliability.md): robots that vanish, publish
//! NaN, send stamps out of order or twice, share a topic, burst at ten times
//! their rate; an observer killed with SIGKILL, restarted into the same folder,
//! or writing to a disk that fills up. The faulty robots are publishers in this
//! test process (ros2-client, through the nodes' own helpers), on a DDS domain of
//! the test's own, kept on loopback.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::time::{Duration, Instant};

use ros2_client::{Context, Node, Publisher};
use serde_json::Value;
use swarm_e2e::{
    Watched, json, node_command, one_line_error, path_str as s, spawn_watched, stderr, stdout,
    swarmtwin, temp_dir, test_domain, topic_summary as topic,
};
use swarm_msgs::geometry_msgs::PoseStamped;
use swarm_msgs::topics::pose_message;
use swarm_ros as ros;

/// Publishers posing as robots, on their own DDS participant.
struct Robots {
    pubs: Vec<Publisher<PoseStamped>>,
    _node: Node,
    _context: Context,
}

impl Robots {
    fn new(domain: u16, name: &str, topics: &[&str]) -> Self {
        let context = ros::context_on(domain, true).unwrap();
        let mut node = ros::node(&context, name).unwrap();
        let pubs = topics
            .iter()
            .map(|t| ros::publisher::<PoseStamped>(&mut node, t, &ros::reliable(10)).unwrap())
            .collect();
        Self {
            pubs,
            _node: node,
            _context: context,
        }
    }

    fn send(&self, robot: usize, stamp_ns: u64, x: f64, y: f64) {
        self.pubs[robot]
            .publish(pose_message(stamp_ns, x, y, 0.5))
            .unwrap();
    }
}

fn summary(out: &std::process::Output) -> Value {
    serde_json::from_str(stdout(out).trim())
        .unwrap_or_else(|e| panic!("{e}: {} / {}", stdout(out), stderr(out)))
}

fn n(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

/// Waits until the observer subscribed to `topic`, and a second more for the
/// publisher and the subscription to match.
fn ready(observer: &Watched, topic: &str) {
    observer.wait_for(&format!("recording {topic}"), Duration::from_secs(30));
    std::thread::sleep(Duration::from_secs(1));
}

/// Paces a loop at `period` from `start`.
fn pace(start: Instant, k: u64, period: Duration) {
    let due = start + period * k as u32;
    if let Some(wait) = due.checked_duration_since(Instant::now()) {
        std::thread::sleep(wait);
    }
}

#[test]
fn observer_records_through_robot_faults() {
    let dir = temp_dir("faults-robots");
    let bag = dir.join("bag");
    let domain = test_domain(11);
    let observer = spawn_watched(
        domain,
        &[
            "observe",
            "--out",
            s(&bag),
            "--topics",
            "/cf*/pose",
            "--json",
            "--quiet",
        ],
    );
    let robots = Robots::new(
        domain,
        "fake_mocap",
        &["/cf1/pose", "/cf2/pose", "/cf3/pose"],
    );
    let intruder = Robots::new(domain, "second_mocap", &["/cf1/pose"]);
    ready(&observer, "/cf3/pose");
    // One 303 s episode of stamps (0 to 302.5 s), 0.5 s apart, sent 10 ms apart; each robot
    // hovers over its own cell.
    let base = 1_800_000_000_000_000_000u64;
    let cells = [(0.45, 0.45), (1.05, 1.05), (1.65, 1.65)];
    let (mut nan, mut late, mut twice, mut second) = (0u64, 0u64, 0u64, 0u64);
    let mut sent = [0u64; 3];
    let start = Instant::now();
    for k in 0..606u64 {
        pace(start, k, Duration::from_millis(10));
        let stamp = base + k * 500_000_000;
        for (robot, &(x, y)) in cells.iter().enumerate() {
            if robot == 1 && k >= 300 {
                continue; // cf2 vanishes half way through the episode
            }
            if robot == 0 && k % 50 == 25 {
                robots.send(0, stamp, f64::NAN, y);
                nan += 1;
                continue;
            }
            robots.send(robot, stamp, x, y);
            sent[robot] += 1;
        }
        if k % 60 == 30 {
            robots.send(2, stamp - 1_000_000_000, 1.65, 1.65);
            late += 1;
        }
        if k % 70 == 35 {
            robots.send(2, stamp, 1.65, 1.65);
            twice += 1;
        }
        if k % 25 == 10 {
            intruder.send(0, stamp + 100_000_000, 0.45, 0.45);
            second += 1;
        }
    }
    std::thread::sleep(Duration::from_secs(1));
    let out = observer.interrupt(Duration::from_secs(20));
    assert!(out.status.success(), "{}", stderr(&out));
    let report = summary(&out);
    let cf1 = topic(&report, "/cf1/pose");
    assert_eq!(n(&cf1["publishers"]), 2, "{cf1}");
    assert_eq!(
        n(&cf1["rejected_non_finite"]),
        nan,
        "every NaN pose rejected: {cf1}"
    );
    assert_eq!(
        n(&cf1["messages"]),
        sent[0] + second,
        "both publishers recorded: {cf1}"
    );
    assert_eq!(n(&topic(&report, "/cf2/pose")["messages"]), sent[1]);
    let cf3 = topic(&report, "/cf3/pose");
    assert_eq!(
        n(&cf3["messages"]),
        sent[2] + late + twice,
        "recorded as received: {cf3}"
    );
    assert_eq!(n(&cf3["out_of_order"]), late, "{cf3}");
    assert_eq!(n(&cf3["duplicates"]), twice, "{cf3}");
    assert!(
        stderr(&out).contains("rejected a pose with a NaN"),
        "{}",
        stderr(&out)
    );
    // The bag: no NaN in it, cf2's silence is reported as gaps; its one episode
    // is incomplete, so `bag check` fails and says why (after the report).
    let out = swarmtwin(&[
        "bag",
        "check",
        s(&bag),
        "--scenario",
        "aggregation",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("no complete demonstration") && stderr(&out).contains("robot 2"),
        "{}",
        stderr(&out)
    );
    let check: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let q = &check["quality"];
    assert_eq!(q["non_finite"], 0, "{q}");
    let gaps = q["gaps"].as_array().unwrap();
    assert!(
        !gaps.is_empty() && gaps.iter().all(|g| g["robot"] == "2"),
        "{q}"
    );
    let first_gap = gaps.iter().map(|g| n(&g["step"])).min().unwrap();
    assert!(
        (24..=26).contains(&first_gap),
        "cf2 stopped at 150 s (step 25): {q}"
    );
    assert!(n(&q["out_of_order"]) >= late, "{q}");
    eprintln!(
        "measured: {nan} NaN sent, {} rejected; {late} late and {twice} repeated sent, {} and {} flagged; {second} from a second publisher; cf2 gaps from step {first_gap}",
        cf1["rejected_non_finite"], cf3["out_of_order"], cf3["duplicates"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_burst_of_ten_times_the_rate_loses_nothing_on_a_reliable_topic() {
    let dir = temp_dir("faults-burst");
    let bag = dir.join("bag");
    let domain = test_domain(12);
    let observer = spawn_watched(
        domain,
        &[
            "observe",
            "--out",
            s(&bag),
            "--topics",
            "/cf*/pose",
            "--json",
            "--quiet",
        ],
    );
    let robots = Robots::new(
        domain,
        "bursting_mocap",
        &["/cf1/pose", "/cf2/pose", "/cf3/pose"],
    );
    ready(&observer, "/cf3/pose");
    let mut sent = 0u64;
    // 1 s at 20 Hz, 10 s at 200 Hz, 1 s at 20 Hz.
    let phases = [(20u64, 1u64), (200, 10), (20, 1)];
    for (rate, seconds) in phases {
        let start = Instant::now();
        let period = Duration::from_secs(1) / rate as u32;
        for k in 0..rate * seconds {
            pace(start, k, period);
            let stamp = ros::now_ns();
            for robot in 0..3 {
                robots.send(robot, stamp, 0.3 * (robot + 1) as f64, 0.5);
            }
            sent += 1;
        }
    }
    std::thread::sleep(Duration::from_secs(1));
    let out = observer.interrupt(Duration::from_secs(20));
    let report = summary(&out);
    for name in ["/cf1/pose", "/cf2/pose", "/cf3/pose"] {
        assert_eq!(
            n(&topic(&report, name)["messages"]),
            sent,
            "{name}: {report}"
        );
    }
    eprintln!("measured: {sent} poses per robot sent in the burst test, all recorded");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Publishes 3 robots at 100 Hz (stamps = now) until `stop`.
fn keep_publishing(
    domain: u16,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let robots = Robots::new(
            domain,
            "steady_mocap",
            &["/cf1/pose", "/cf2/pose", "/cf3/pose"],
        );
        let start = Instant::now();
        let mut k = 0u64;
        while !stop.load(std::sync::atomic::Ordering::Relaxed) {
            pace(start, k, Duration::from_millis(10));
            let stamp = ros::now_ns();
            for robot in 0..3 {
                robots.send(robot, stamp, 0.3 * (robot + 1) as f64, 0.5);
            }
            k += 1;
        }
        k
    })
}

#[test]
fn a_killed_observer_loses_at_most_a_second_and_continues_in_the_same_bag() {
    let dir = temp_dir("faults-kill");
    let bag = dir.join("bag");
    let domain = test_domain(13);
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let publisher = keep_publishing(domain, stop.clone());
    let mut observer = node_command(
        domain,
        &[
            "observe",
            "--out",
            s(&bag),
            "--topics",
            "/cf*/pose",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    std::thread::sleep(Duration::from_secs(10));
    observer.kill().unwrap(); // SIGKILL
    let killed_ns = ros::now_ns();
    observer.wait().unwrap();
    // Nothing finished the bag: recover it.
    let recovered = json(&["bag", "recover", s(&bag), "--json"]);
    assert_eq!(recovered["rewritten"], true, "{recovered}");
    let kept = recovered["originals_kept_in"].as_str().unwrap().to_string();
    assert!(
        Path::new(&kept).join("bag_0.mcap").is_file(),
        "the damaged original is kept"
    );
    let info = json(&["bag", "info", s(&bag), "--json"]);
    let end = n(&info["end_ns"]);
    assert!(
        end + 1_000_000_000 >= killed_ns,
        "lost more than the last second: ended {end}, killed {killed_ns}"
    );
    // No hole before that: 100 Hz per robot over the recovered span.
    let span_s = (end - n(&info["start_ns"])) as f64 / 1e9;
    for t in info["topics"].as_array().unwrap() {
        let count = n(&t["count"]) as f64;
        assert!(
            count >= 100.0 * span_s * 0.98,
            "{t}: {count} poses over {span_s:.2} s"
        );
    }
    let before = n(&recovered["messages"]);
    eprintln!(
        "measured: killed at {killed_ns}, last recovered message {} ms before that, {before} messages recovered",
        (killed_ns - end) / 1_000_000
    );
    // A restart into the same folder continues in a new file.
    let again = node_command(
        domain,
        &[
            "observe",
            "--out",
            s(&bag),
            "--topics",
            "/cf*/pose",
            "--duration",
            "4",
            "--json",
            "--quiet",
        ],
    )
    .output()
    .unwrap();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    publisher.join().unwrap();
    assert!(again.status.success(), "{}", stderr(&again));
    let added = n(&summary(&again)["messages"]);
    assert!(added > 0);
    let info = json(&["bag", "info", s(&bag), "--json"]);
    assert_eq!(info["files"].as_array().unwrap().len(), 2, "{info}");
    assert_eq!(n(&info["messages"]), before + added);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_full_disk_is_a_clear_error_and_keeps_what_was_written() {
    let dir = temp_dir("faults-disk");
    std::fs::create_dir_all(&dir).unwrap();
    let small = dir.join("small");
    std::fs::create_dir_all(&small).unwrap();
    // A 256 KiB tmpfs, mounted in a mount namespace of the observer's own.
    let probe = std::process::Command::new("unshare")
        .args([
            "-m",
            "sh",
            "-c",
            &format!("mount -t tmpfs -o size=256k tmpfs {}", s(&small)),
        ])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: this machine cannot mount a tmpfs (needs root); CI runs it");
        return;
    }
    let domain = test_domain(14);
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let publisher = keep_publishing(domain, stop.clone());
    let bin = swarm_e2e::swarmtwin_bin();
    let script = format!(
        "mount -t tmpfs -o size=256k tmpfs {small} && \
         {bin} observe --out {small}/bag --topics '/cf*/pose' --duration 60 --json --quiet > {dir}/observe.json 2> {dir}/observe.err; \
         echo $? > {dir}/observe.rc; \
         {bin} bag recover {small}/bag --out {dir}/rescued --json > {dir}/recover.json 2> {dir}/recover.err",
        small = s(&small),
        bin = bin.display(),
        dir = s(&dir)
    );
    let started = Instant::now();
    // The observer runs in a mount namespace of its own (a tiny tmpfs), started
    // on the test's domain as every node is.
    let out = swarm_proc::node_command(
        std::path::Path::new("unshare"),
        domain,
        &["-m", "sh", "-c", &script],
    )
    .stderr(std::process::Stdio::piped())
    .output()
    .unwrap();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    publisher.join().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        started.elapsed() < Duration::from_secs(55),
        "the observer did not notice the full disk"
    );
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap_or_default();
    assert_eq!(read("observe.rc").trim(), "1", "exit status");
    let err = read("observe.err");
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.contains("No space left")
            && last.contains("everything before this message is in the bag"),
        "{err}"
    );
    let report: Value = serde_json::from_str(read("observe.json").trim()).unwrap();
    assert_eq!(report["stopped_by"], "error");
    let written = n(&report["messages"]);
    let rescued: Value = serde_json::from_str(read("recover.json").trim())
        .unwrap_or_else(|_| panic!("{}", read("recover.err")));
    let kept = n(&rescued["messages"]);
    // At most the open chunk was lost: it closes at the first message a second
    // after the last close (3 robots x 100 Hz, plus a little).
    assert!(
        kept > 0 && kept + 330 >= written,
        "rescued {kept} of {written}"
    );
    eprintln!(
        "measured: the full disk stopped the observer after {written} messages; {kept} rescued"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bag_recover_leaves_a_sound_bag_alone() {
    let dir = temp_dir("faults-sound");
    let pool = dir.join("pool");
    json(&[
        "demos",
        "--scenario",
        "homing",
        "--count",
        "2",
        "--out",
        s(&pool),
        "--json",
    ]);
    let before = std::fs::read(pool.join("pool_0.mcap")).unwrap();
    let r = json(&["bag", "recover", s(&pool), "--json"]);
    assert_eq!(r["rewritten"], false, "{r}");
    assert_eq!(std::fs::read(pool.join("pool_0.mcap")).unwrap(), before);
    let missing = swarmtwin(&["bag", "recover", s(&dir.join("nothing"))]);
    assert_eq!(missing.status.code(), Some(1));
    // A lone .mcap cut short (copied out of its folder) is recovered into a new
    // folder, and only with --out: the file itself is left as it is.
    let lone = dir.join("lone.mcap");
    std::fs::write(&lone, &before[..before.len() * 3 / 5]).unwrap();
    let err = one_line_error(&["bag", "recover", s(&lone)]);
    assert!(err.contains("add --out DIR"), "{err}");
    let out = dir.join("rescued");
    let r = json(&["bag", "recover", s(&lone), "--out", s(&out), "--json"]);
    assert_eq!(r["rewritten"], true, "{r}");
    assert!(r["messages"].as_u64().unwrap() > 0, "{r}");
    assert_eq!(std::fs::read(&lone).unwrap().len(), before.len() * 3 / 5);
    let info = json(&["bag", "info", s(&out), "--json"]);
    assert_eq!(info["messages"], r["messages"], "{info}");
    let _ = std::fs::remove_dir_all(&dir);
}
