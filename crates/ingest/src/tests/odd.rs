//! Odd recordings: a channel whose schema is not the type it claims, messages
//! that do not decode, a swarm that hardly moves; and the survey of a foreign
//! recording.

use swarm_msgs::RosMessage;
use swarm_msgs::geometry_msgs::PoseStamped;
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::topics::{EPISODE_TOPIC, pose_message};

use super::foreign::{Foreign, temp};
use crate::{IngestOptions, PoseSource, TimingOrigin, ingest, survey};
use swarm_bags::{Bag, BagWriter, QosProfile, WriterOptions};

/// Three robots hovering at fixed cells of the foreign grid for `seconds`,
/// one move of robot 0 at 10 s; `/cf{i}/pose` at 10 Hz, one episode marker.
fn hovering(dir: &std::path::Path, seconds: u64, extra: impl FnOnce(&mut BagWriter)) {
    let mut w = BagWriter::create(dir, WriterOptions::default()).unwrap();
    let marker = w.add_topic::<UInt32>(EPISODE_TOPIC, vec![QosProfile::latched()]);
    let topics: Vec<_> = (1..=3)
        .map(|i| w.add_topic::<PoseStamped>(&format!("/cf{i}/pose"), vec![QosProfile::pose()]))
        .collect();
    let t0 = 1_000_000_000_000u64;
    w.write(marker, t0, t0, &UInt32 { data: 0 }).unwrap();
    for k in 0..=seconds * 10 {
        let ns = t0 + k * 100_000_000;
        for (i, &topic) in topics.iter().enumerate() {
            let y = 0.45 + if i == 0 && k >= 100 { 0.3 } else { 0.0 };
            w.write(
                topic,
                ns,
                ns,
                &pose_message(ns, 0.15 + 0.3 * i as f64, y, 0.5),
            )
            .unwrap();
        }
    }
    extra(&mut w);
    w.finish().unwrap();
}

#[test]
fn too_few_moves_fall_back_to_the_scenarios_timing() {
    let dir = temp("few_moves");
    hovering(&dir, 40, |_| {});
    let scenario = Foreign::default().scenario(10, "control_period_s = 4.0\ntakeoff_s = 0.0");
    let (demos, report) = ingest(
        &Bag::open(&dir).unwrap(),
        &scenario,
        &IngestOptions::default(),
    )
    .unwrap();
    assert_eq!(
        report.timing.origin,
        TimingOrigin::ScenarioFallback,
        "{report:?}"
    );
    assert_eq!(report.timing.inferred, None);
    assert_eq!(
        (report.timing.control_period_s, report.timing.steps),
        (4.0, 10)
    );
    assert!(
        report.warnings.iter().any(|w| w.contains("too few moves")),
        "{:?}",
        report.warnings
    );
    assert_eq!(demos.len(), 1, "{report:?}");
    assert_eq!(demos[0].cells.len(), 11);
    // Robots 2 and 3 hovered all along: reported; robot 1 (one move) not.
    assert_eq!(report.never_moved, ["2", "3"], "{report:?}");
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.contains("robot 2, 3 never moved")),
        "{:?}",
        report.warnings
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A channel of [`raw_mcap`]: its topic, claimed type and schema text, and its
/// messages as (ns, CDR bytes).
type RawChannel<'a> = (&'a str, &'a str, &'a str, Vec<(u64, Vec<u8>)>);

/// One `.mcap` file written with the `mcap` crate directly (one schema per
/// channel, as foreign tools write them).
fn raw_mcap(path: &std::path::Path, channels: &[RawChannel<'_>]) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .create(file)
        .unwrap();
    let meta = std::collections::BTreeMap::from([("offered_qos_profiles".into(), String::new())]);
    for (topic, type_name, schema, messages) in channels {
        let schema = w
            .add_schema(type_name, "ros2msg", schema.as_bytes())
            .unwrap();
        let id = w.add_channel(schema, topic, "cdr", &meta).unwrap();
        for (k, (ns, data)) in messages.iter().enumerate() {
            let header = mcap::records::MessageHeader {
                channel_id: id,
                sequence: k as u32,
                log_time: *ns,
                publish_time: *ns,
            };
            w.write_to_known_channel(&header, data).unwrap();
        }
    }
    w.finish().unwrap();
}

/// `/cf1/pose` claiming PoseStamped but whose schema and messages are
/// Odometry's, `/cf2/pose` PoseStamped with the schema text Python `rosbags`
/// writes, `/cf3/pose` with ours: 4 s of poses at 10 Hz.
fn mixed_schemas(path: &std::path::Path) {
    let times: Vec<u64> = (0..40u64)
        .map(|k| 1_000_000_000_000 + k * 100_000_000)
        .collect();
    let poses = |x: f64| -> Vec<(u64, Vec<u8>)> {
        let at = |&ns: &u64| {
            (
                ns,
                swarm_msgs::encode(&pose_message(ns, x, 0.15, 0.5)).unwrap(),
            )
        };
        times.iter().map(at).collect()
    };
    let mut odom = Odometry {
        child_frame_id: "cf1".into(),
        ..Odometry::default()
    };
    odom.pose.pose.position.x = 0.15;
    let odom_data = swarm_msgs::encode(&odom).unwrap();
    let ps = PoseStamped::TYPE_NAME;
    let odom_schema = Odometry::schema();
    let ours = PoseStamped::schema();
    raw_mcap(
        path,
        &[
            (
                "/cf1/pose",
                ps,
                &odom_schema,
                times.iter().map(|&ns| (ns, odom_data.clone())).collect(),
            ),
            (
                "/cf2/pose",
                ps,
                include_str!("rosbags_schemas/PoseStamped.txt"),
                poses(0.45),
            ),
            ("/cf3/pose", ps, &ours, poses(0.75)),
        ],
    );
}

#[test]
fn a_channel_whose_schema_is_another_type_is_not_used() {
    let dir = temp("schema_mismatch");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mixed.mcap");
    mixed_schemas(&path);
    // One episode of the scenario's one step of 4 s.
    let scenario = Foreign::default().scenario(1, "control_period_s = 4.0\ntakeoff_s = 0.0");
    let ingested = |scenario: &swarm_sim::Scenario| {
        ingest(
            &Bag::open(&path).unwrap(),
            scenario,
            &IngestOptions::default(),
        )
        .unwrap()
    };
    let (demos, report) = ingested(&scenario);
    // Only the lying channel is warned about (the others are about timing).
    let about: Vec<&String> = report
        .warnings
        .iter()
        .filter(|w| w.contains("/cf"))
        .collect();
    assert_eq!(about.len(), 1, "{:?}", report.warnings);
    let w = about[0];
    assert!(
        w.starts_with("/cf1/pose: the channel claims geometry_msgs/msg/PoseStamped"),
        "{w}"
    );
    assert!(
        w.contains("nav_msgs/msg/Odometry") && w.contains("not used"),
        "{w}"
    );
    assert!(w.contains("--odom"), "{w}");
    // Its messages are counted, not read; the robot exists but has no pose.
    let unused = &report.undecodable_topics["/cf1/pose"];
    assert_eq!(unused.count, 40);
    assert!(unused.first_error.contains("schema"), "{unused:?}");
    assert_eq!(report.undecodable, 40);
    assert_eq!(report.undecodable_topics.len(), 1, "{report:?}");
    assert_eq!(report.robots, ["1", "2", "3"]);
    assert_eq!(report.poses_per_robot["1"], 0);
    assert_eq!(report.poses_per_robot["2"], 40);
    assert_eq!(report.missing_robots, [(0, "1".to_string())]);
    assert!(demos.is_empty() && report.episodes_kept == 0, "{report:?}");
    // With two agents the others still make no demonstration of the wrong
    // robots: agent 0 is the unusable one.
    let two = Foreign {
        robots: 2,
        ..Foreign::default()
    }
    .scenario(1, "control_period_s = 4.0\ntakeoff_s = 0.0");
    assert!(ingested(&two).0.is_empty());
    // Read as what its schema holds (--odom), the lying channel is used.
    let odom_only = dir.join("odom_only.mcap");
    let mut odom = Odometry::default();
    odom.pose.pose.position.x = 0.15;
    let data = swarm_msgs::encode(&odom).unwrap();
    let schema = Odometry::schema();
    let messages = (0..5u64).map(|k| (1_000 + k, data.clone())).collect();
    let channel = (
        "/cf1/pose",
        PoseStamped::TYPE_NAME,
        schema.as_str(),
        messages,
    );
    raw_mcap(&odom_only, &[channel]);
    let options = IngestOptions {
        source: PoseSource::Odometry("/cf*/pose".into()),
        ..IngestOptions::default()
    };
    let (_, report) = ingest(&Bag::open(&odom_only).unwrap(), &scenario, &options).unwrap();
    assert_eq!(report.poses_per_robot["1"], 5, "{report:?}");
    assert_eq!(report.undecodable, 0);
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.starts_with("/cf1/pose") && w.contains("read as nav_msgs/msg/Odometry")),
        "{:?}",
        report.warnings
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn undecodable_messages_are_counted_per_topic() {
    let dir = temp("undecodable");
    hovering(&dir, 5, |w| {
        let topic = w.add_topic::<PoseStamped>("/cf2/pose", vec![QosProfile::pose()]);
        for k in 0..3u64 {
            let ns = 1_000_000_000_000 + k;
            w.write_raw(topic, ns, ns, &[0, 1, 0, 0, 7]).unwrap();
        }
    });
    let scenario = Foreign::default().scenario(1, "control_period_s = 4.0\ntakeoff_s = 0.0");
    let (_, report) = ingest(
        &Bag::open(&dir).unwrap(),
        &scenario,
        &IngestOptions::default(),
    )
    .unwrap();
    assert_eq!(report.undecodable, 3);
    let per = &report.undecodable_topics["/cf2/pose"];
    assert_eq!(per.count, 3);
    assert!(per.first_error.contains("PoseStamped"), "{per:?}");
    assert_eq!(report.undecodable_topics.len(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_survey_tells_robots_grid_timing_and_rate() {
    let f = Foreign::default();
    let dir = temp("survey");
    f.write(&dir);
    let s = survey(
        &Bag::open(&dir).unwrap(),
        &PoseSource::PoseTopics("/robot_*/pose".into()),
    )
    .unwrap();
    eprintln!("foreign survey: {s:?}");
    assert_eq!(s.robots, ["0", "1", "2"]);
    assert_eq!((s.episodes, s.used_markers), (f.episodes as usize, true));
    let timing = s.timing.clone().unwrap();
    assert!(
        (timing.control_period_s - f.period_s).abs() < 0.01 * f.period_s,
        "{timing:?}"
    );
    assert_eq!(timing.steps, Some(f.steps));
    let lattice = s.lattice.clone().unwrap();
    assert!((lattice.cell_x_m - f.cell_m).abs() < 0.003, "{lattice:?}");
    assert!((lattice.cell_y_m - f.cell_m).abs() < 0.003, "{lattice:?}");
    assert!(lattice.width <= 10 && lattice.width >= 5, "{lattice:?}");
    assert_eq!(s.entities, None);
    assert!(
        s.hover_height_m.is_some_and(|h| (h - 0.8).abs() < 0.01),
        "{s:?}"
    );
    assert!(
        s.pose_rate_hz.is_some_and(|r| (r - 10.0).abs() < 0.3),
        "{s:?}"
    );
    assert!(s.extent_m[0] > 0.0 && s.extent_m[1] < 3.0, "{s:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
