//! motion_capture_tracking's `/poses`: one NamedPoseArray holding every rigid
//! body by name, published here by this test process (posing as the motion
//! capture node) at 100 Hz of stamps. The observer records it with its default
//! topics, and ingestion reads its names as the robots (`--poses /poses`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::{Duration, Instant};

use swarm_e2e::{
    centred_scenario, path_str as s, spawn_watched, stdout, swarmtwin, temp_dir, test_domain,
};
use swarm_msgs::geometry_msgs::{Point, Pose};
use swarm_msgs::motion_capture_tracking_interfaces::{NamedPose, NamedPoseArray};
use swarm_msgs::topics::world_header;
use swarm_ros as ros;

#[test]
fn the_observer_records_named_poses_and_ingestion_names_the_robots() {
    let dir = temp_dir("named-poses");
    let bag = dir.join("bag");
    let domain = test_domain(51);
    let observer = spawn_watched(domain, &["observe", "--out", s(&bag), "--json", "--quiet"]);
    let context = ros::context_on(domain, true).unwrap();
    let mut node = ros::node(&context, "motion_capture_tracking").unwrap();
    let poses = ros::publisher::<NamedPoseArray>(&mut node, "/poses", &ros::reliable(10)).unwrap();
    observer.wait_for("recording /poses", Duration::from_secs(30));
    std::thread::sleep(Duration::from_secs(1));
    // Three Crazyflies by radio id, hovering over their cells of the centred
    // 3 m arena, one of them moving a cell along x after 4 s; 100 Hz stamps,
    // sent 2 ms apart.
    let cells = [
        ("cf231", -1.35, -1.35),
        ("cf5", 0.15, 0.45),
        ("cf17", 1.05, -0.75),
    ];
    let base = 1_800_000_000_000_000_000u64;
    let start = Instant::now();
    let samples = 1200u64;
    for k in 0..samples {
        let due = start + Duration::from_millis(2 * k);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let stamp = base + k * 10_000_000;
        let shift = if k >= 400 { 0.3 } else { 0.0 };
        let msg = NamedPoseArray {
            header: world_header(stamp),
            poses: cells
                .iter()
                .enumerate()
                .map(|(i, &(name, x, y))| NamedPose {
                    name: name.into(),
                    pose: Pose {
                        position: Point {
                            x: x + if i == 1 { shift } else { 0.0 },
                            y,
                            z: 0.5,
                        },
                        ..Pose::default()
                    },
                })
                .collect(),
        };
        poses.publish(msg).unwrap();
    }
    std::thread::sleep(Duration::from_secs(1));
    let out = observer.interrupt(Duration::from_secs(20));
    let summary: serde_json::Value = serde_json::from_str(stdout(&out).trim()).unwrap();
    let recorded = summary["topics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["topic"] == "/poses")
        .unwrap_or_else(|| panic!("/poses not recorded: {summary}"));
    assert_eq!(
        recorded["type"],
        "motion_capture_tracking_interfaces/msg/NamedPoseArray"
    );
    assert!(
        recorded["messages"].as_u64().unwrap() >= samples - 5,
        "{recorded}"
    );

    // Without --poses, the hint names it; with it, the names are the robots,
    // in the order of their numbers.
    let plain = swarmtwin(&["scenario", "from-bag", s(&bag)]);
    assert!(!plain.status.success());
    let err = String::from_utf8_lossy(&plain.stderr).to_string();
    assert!(err.contains("try --poses /poses"), "{err}");
    let scenario = centred_scenario(&dir);
    let check = swarmtwin(&[
        "bag",
        "check",
        s(&bag),
        "--scenario",
        s(&scenario),
        "--poses",
        "/poses",
        "--json",
    ]);
    let report: serde_json::Value = serde_json::from_str(stdout(&check).trim())
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&check.stderr)));
    let q = &report["quality"];
    assert_eq!(
        q["robots"],
        serde_json::json!(["cf5", "cf17", "cf231"]),
        "{q}"
    );
    for robot in ["cf5", "cf17", "cf231"] {
        assert!(
            q["poses_per_robot"][robot].as_u64().unwrap() >= samples - 5,
            "{q}"
        );
    }
    assert_eq!(q["off_arena"], 0, "{q}");
    let _ = std::fs::remove_dir_all(&dir);
}
