//! The node stack end to end: swarm, observer, reconstruct, twin and replay, each
//! its own process, talking DDS on a private domain kept on loopback
//! (`ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`; CI also runs the suite in a
//! loopback-only network namespace).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::time::Duration;

use serde_json::Value;
use swarm_e2e::stdout_json as parse;
use swarm_e2e::{
    interrupt, json, node_command, one_line_error, path_str as s, spawn_node, stderr, swarmtwin,
    temp_dir, test_domain, topic_summary as topic,
};

fn count(summary: &Value, name: &str) -> u64 {
    topic(summary, name)["messages"].as_u64().unwrap()
}

#[test]
fn swarm_to_observer_to_model_to_twin_and_replay() {
    let dir = temp_dir("pipeline");
    std::fs::create_dir_all(&dir).unwrap();
    let domain = test_domain(1);
    let (bag, pool, model) = (dir.join("bag"), dir.join("pool"), dir.join("model"));

    // 1. The observer records the black-box swarm flying three episodes 100x
    // faster than real time: 6,000 reliable poses a second, which the observer
    // keeps up with even while the other tests of this file share the cores
    // (at 200x a busy machine cost it a few, and `bag check` below is strict).
    let observer = spawn_node(
        domain,
        &[
            "observe",
            "--out",
            s(&bag),
            "--topics",
            "/cf*/pose,/arena/*",
            "--json",
            "--quiet",
        ],
    );
    let swarm = node_command(
        domain,
        &[
            "swarm",
            "--episodes",
            "3",
            "--time-scale",
            "100",
            "--seed",
            "5",
            "--delay",
            "4",
            "--quiet",
        ],
    )
    .output()
    .unwrap();
    assert!(swarm.status.success(), "{}", stderr(&swarm));
    std::thread::sleep(Duration::from_secs(1));
    let recorded = parse(&interrupt(observer, Duration::from_secs(20)));
    assert_eq!(recorded["stopped_by"], "signal");
    assert_eq!(topic(&recorded, "/cf1/pose")["reliability"], "reliable");
    assert_eq!(topic(&recorded, "/arena/episode")["transient_local"], true);

    // The same episodes written offline by `demos`: the live bag holds (nearly)
    // every pose, and ingests to exactly the same demonstrations.
    json(&[
        "demos",
        "--scenario",
        "aggregation",
        "--count",
        "3",
        "--seed",
        "5",
        "--out",
        s(&pool),
        "--json",
    ]);
    let offline = json(&["bag", "info", s(&pool), "--json"]);
    for robot in ["/cf1/pose", "/cf2/pose", "/cf3/pose"] {
        let sent = offline["topics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["topic"] == robot)
            .and_then(|t| t["count"].as_u64())
            .unwrap_or_else(|| panic!("{robot} in {offline}"));
        let got = count(&recorded, robot);
        assert!(
            got <= sent && got * 1000 >= sent * 999,
            "{robot}: {got} of {sent}"
        );
        assert_eq!(topic(&recorded, robot)["rejected_non_finite"], 0);
    }
    let live = json(&[
        "bag",
        "check",
        s(&bag),
        "--scenario",
        "aggregation",
        "--json",
    ]);
    let made = json(&[
        "bag",
        "check",
        s(&pool),
        "--scenario",
        "aggregation",
        "--json",
    ]);
    assert_eq!(live["demonstrations"], 3, "{live}");
    assert_eq!(live["demonstrations_digest"], made["demonstrations_digest"]);

    // 2. Reconstruct from the live bag (a small budget).
    let trained = json(&[
        "reconstruct",
        "--bag",
        s(&bag),
        "--scenario",
        "aggregation",
        "--episodes",
        "200",
        "--out",
        s(&model),
        "--json",
    ]);
    assert_eq!(trained["demos"], 3);
    assert!(model.join("card.json").is_file());

    // 3. The twin, a second observer recording what replay publishes, and replay.
    let twin = spawn_node(domain, &["twin", "--time-scale", "200"]);
    let session = dir.join("session");
    let recorder = spawn_node(
        domain,
        &[
            "observe",
            "--out",
            s(&session),
            "--topics",
            "/compare/metrics,/viz/markers,/twin/cf1/*",
            "--json",
            "--quiet",
        ],
    );
    std::thread::sleep(Duration::from_secs(2));
    let report_dir = dir.join("report");
    let replay = node_command(
        domain,
        &[
            "replay",
            "--model",
            s(&model),
            "--bag",
            s(&bag),
            "--episodes",
            "1",
            "--time-scale",
            "200",
            // The topics the observer above records, one per drone.
            "--goals",
            "per-drone",
            "--out",
            s(&report_dir),
            "--json",
            "--quiet",
        ],
    )
    .output()
    .unwrap();
    let report = parse(&replay);
    assert_eq!(report["episodes"], 1);
    assert_eq!(
        report["metrics"].as_array().unwrap().len(),
        50,
        "one row per control step"
    );
    assert_eq!(report["per_episode"][0]["start_matched"], true, "{report}");
    assert!(report["twin_normalized"].is_number(), "{report}");
    assert!(report["feature_distance_twin"].is_number(), "{report}");
    assert!(report["goals_published"].as_u64().unwrap() >= 150);
    for file in ["report.json", "traces.png", "coverage.png", "metrics.png"] {
        let len = std::fs::metadata(report_dir.join(file))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 1000, "{file}: {len} bytes");
    }
    std::thread::sleep(Duration::from_secs(1));
    let heard = parse(&interrupt(recorder, Duration::from_secs(20)));
    assert!(count(&heard, "/compare/metrics") >= 40, "{heard}");
    assert!(count(&heard, "/viz/markers") >= 40, "{heard}");
    assert!(count(&heard, "/twin/cf1/goal_pose") >= 40, "{heard}");
    assert!(count(&heard, "/twin/cf1/pose") > 1000, "{heard}");
    let twin_out = interrupt(twin, Duration::from_secs(10));
    assert!(twin_out.status.success(), "{}", stderr(&twin_out));
    assert!(
        stderr(&twin_out).contains("0 rejected"),
        "{}",
        stderr(&twin_out)
    );

    // 4. Bad input: a model for another scenario is refused before anything is
    // sent; a bag without poses is one clear line.
    let err = one_line_error(&[
        "replay",
        "--model",
        s(&model),
        "--scenario",
        "homing",
        "--bag",
        s(&bag),
        "--out",
        s(&dir.join("r2")),
    ]);
    assert!(
        err.contains("refusing") && err.contains("nothing was sent"),
        "{err}"
    );
    let err = one_line_error(&[
        "replay",
        "--model",
        s(&model),
        "--bag",
        s(&session),
        "--out",
        s(&dir.join("r3")),
    ]);
    assert!(err.contains("no robot poses"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn observer_says_when_no_topic_matches() {
    let dir = temp_dir("observe-nothing");
    let bag = dir.join("bag");
    let out = node_command(
        test_domain(2),
        &[
            "observe",
            "--out",
            s(&bag),
            "--topics",
            "/nothing/*",
            "--duration",
            "2",
            "--quiet",
        ],
    )
    .output()
    .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("no topic matched /nothing/*"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // The (empty) bag is finished all the same.
    assert!(bag.join("metadata.yaml").is_file());
    let info = swarmtwin(&["bag", "info", s(&bag)]);
    assert!(info.status.success(), "{}", stderr(&info));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn replay_flies_beside_the_live_swarm() {
    let dir = temp_dir("replay-live");
    std::fs::create_dir_all(&dir).unwrap();
    let domain = test_domain(3);
    let expert = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/experts/aggregation");
    let swarm = spawn_node(
        domain,
        &[
            "swarm",
            "--episodes",
            "50",
            "--time-scale",
            "200",
            "--quiet",
        ],
    );
    let twin = spawn_node(domain, &["twin", "--time-scale", "200", "--seed", "4"]);
    let report_dir = dir.join("report");
    let replay = node_command(
        domain,
        &[
            "replay",
            "--model",
            s(&expert),
            "--live",
            "--episodes",
            "1",
            "--time-scale",
            "200",
            "--goals",
            "swarm",
            "--out",
            s(&report_dir),
            "--json",
            "--quiet",
        ],
    )
    .output()
    .unwrap();
    let report = parse(&replay);
    assert_eq!(report["against"], "live");
    assert_eq!(report["episodes"], 1);
    assert_eq!(report["metrics"].as_array().unwrap().len(), 50);
    // Every tick after the first goals was timed; the goals went out as one
    // PoseArray a tick, and the twin flew them (few steps off plan).
    assert_eq!(report["ticks"], 49, "{report}");
    assert!(report["tick_p99_ms"].as_f64().unwrap() > 0.0);
    let off_plan = report["per_episode"][0]["off_plan_steps"].as_u64().unwrap();
    assert!(off_plan < 10, "{off_plan} of 50 steps off plan: {report}");
    assert_eq!(
        report["per_episode"][0]["start"].as_array().unwrap().len(),
        3
    );
    assert!(report["feature_distance_twin"].is_number(), "{report}");
    assert!(report_dir.join("metrics.png").is_file());
    let twin_out = interrupt(twin, Duration::from_secs(10));
    assert!(twin_out.status.success(), "{}", stderr(&twin_out));
    let said = stderr(&twin_out);
    let goals: u64 = said
        .split("stopped: ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    // 49 ticks of 3 goals, and the heartbeats between them.
    assert!(goals >= 147, "the twin took {goals} goals: {said}");
    let out = interrupt(swarm, Duration::from_secs(10));
    assert!(out.status.success(), "{}", stderr(&out));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Replay keeps sending the start cells (every 100 ms) until the twin is there,
/// even when the flight to them outlasts the twin's watchdog many times over:
/// at 10x real time a 6 s control period is 0.6 s of wall time, and the watchdog
/// here holds a drone after 0.2 s without a goal.
#[test]
fn the_twin_reaches_start_cells_farther_than_its_watchdog() {
    let dir = temp_dir("replay-start");
    std::fs::create_dir_all(&dir).unwrap();
    let pool = dir.join("pool");
    json(&[
        "demos",
        "--scenario",
        "aggregation",
        "--policy",
        "random",
        "--count",
        "1",
        "--seed",
        "5",
        "--out",
        s(&pool),
        "--json",
    ]);
    let domain = test_domain(5);
    let twin = spawn_node(
        domain,
        &[
            "twin",
            "--time-scale",
            "10",
            "--watchdog",
            "0.2",
            "--seed",
            "8",
        ],
    );
    let expert = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/experts/aggregation");
    let report_dir = dir.join("report");
    let replay = node_command(
        domain,
        &[
            "replay",
            "--model",
            s(&expert),
            "--bag",
            s(&pool),
            "--time-scale",
            "10",
            "--out",
            s(&report_dir),
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    // The flight to the start (9 s at most at 10x), then a few steps.
    std::thread::sleep(Duration::from_secs(14));
    let out = interrupt(replay, Duration::from_secs(20));
    assert!(out.status.success(), "{}", stderr(&out));
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(report_dir.join("report.json")).unwrap())
            .unwrap();
    assert_eq!(report["interrupted"], true);
    let episode = &report["per_episode"][0];
    assert_eq!(episode["start_matched"], true, "{}", stderr(&out));
    let twin_out = interrupt(twin, Duration::from_secs(10));
    assert!(twin_out.status.success(), "{}", stderr(&twin_out));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_twin_holds_within_a_second_when_replay_dies() {
    use swarm_msgs::geometry_msgs::PoseStamped;
    let dir = temp_dir("twin-holds");
    std::fs::create_dir_all(&dir).unwrap();
    let domain = test_domain(4);
    let pool = dir.join("pool");
    json(&[
        "demos",
        "--scenario",
        "aggregation",
        "--count",
        "2",
        "--seed",
        "9",
        "--out",
        s(&pool),
        "--json",
    ]);
    let expert = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/experts/aggregation");
    let twin = swarm_e2e::spawn_watched(domain, &["twin", "--time-scale", "5"]);
    let context = swarm_ros::context_on(domain, true).unwrap();
    let mut node = swarm_ros::node(&context, "hold_watcher").unwrap();
    let poses: Vec<_> = (1..=3)
        .map(|i| {
            swarm_ros::subscription::<PoseStamped>(
                &mut node,
                &format!("/twin/cf{i}/pose"),
                &swarm_ros::reliable(10),
            )
            .unwrap()
        })
        .collect();
    let replay = swarm_e2e::spawn_watched(
        domain,
        &[
            "replay",
            "--model",
            s(&expert),
            "--bag",
            s(&pool),
            "--episodes",
            "1",
            "--time-scale",
            "5",
            "--out",
            s(&dir.join("report")),
        ],
    );
    // Let it fly a few control steps (6 s of simulated time is 1.2 s here).
    std::thread::sleep(Duration::from_secs(8));
    replay.kill(); // SIGKILL: no goodbye
    // The watchdog holds every drone within a second...
    twin.wait_for("holding", Duration::from_secs(1));
    // ...and from then on they stay put.
    let read = |latest: &mut [Option<(f64, f64)>; 3]| {
        for (i, sub) in poses.iter().enumerate() {
            while let Ok(Some((m, _))) = sub.take() {
                latest[i] = Some((m.pose.position.x, m.pose.position.y));
            }
        }
    };
    let mut latest = [None; 3];
    std::thread::sleep(Duration::from_millis(200));
    read(&mut latest);
    let before = latest;
    let watched = std::time::Instant::now();
    while watched.elapsed() < Duration::from_millis(1500) {
        read(&mut latest);
        std::thread::sleep(Duration::from_millis(20));
    }
    for (a, b) in before.iter().zip(&latest) {
        let ((x0, y0), (x1, y1)) = (a.unwrap(), b.unwrap());
        let moved = (x1 - x0).hypot(y1 - y0);
        assert!(moved < 0.02, "a held drone moved {moved:.3} m");
    }
    let out = twin.interrupt(Duration::from_secs(10));
    assert!(out.status.success(), "{}", stderr(&out));
    let _ = std::fs::remove_dir_all(&dir);
}
