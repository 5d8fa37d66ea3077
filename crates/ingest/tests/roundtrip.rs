//! Episodes recorded as the observer records a swarm ingest back into the same
//! cells, and bad bags are refused with the file named.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use swarm_bags::{Bag, BagError, Damage, WriterOptions};
use swarm_ingest::{IngestOptions, PoolRecorder, ingest};
use swarm_sim::{Init, Scenario, run_episodes, scripted_for};

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("swarm_ingest_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn record(dir: &std::path::Path, scenario: &Scenario, episodes: usize) -> Vec<swarm_sim::Episode> {
    let eps = run_episodes(
        scenario,
        &mut scripted_for(scenario),
        episodes,
        2,
        &Init::Random,
        true,
    )
    .unwrap();
    let mut rec = PoolRecorder::create(
        dir,
        scenario,
        WriterOptions::default(),
        1_767_225_600_000_000_000,
    )
    .unwrap();
    for (k, ep) in eps.iter().enumerate() {
        rec.record(k as u32, ep.cells.as_ref().unwrap()).unwrap();
    }
    rec.finish().unwrap();
    eps
}

#[test]
fn recorded_episodes_ingest_to_the_same_cells() {
    for scenario in Scenario::builtins().unwrap() {
        let dir = temp(&format!("rt_{}", scenario.name));
        let eps = record(&dir, &scenario, 8);
        let bag = Bag::open(&dir).unwrap();
        let (demos, report) = ingest(&bag, &scenario, &IngestOptions::default()).unwrap();
        assert_eq!(demos.len(), 8, "{report:?}");
        for (demo, ep) in demos.iter().zip(&eps) {
            assert_eq!(&demo.cells, ep.cells.as_ref().unwrap(), "{}", scenario.name);
        }
        assert_eq!(report.robots, ["1", "2", "3"]);
        assert!(report.gaps.is_empty() && report.jumps == 0 && report.non_finite == 0);
        assert!(!report.entities_mismatch && report.used_markers);
        let summary = bag.summary().unwrap();
        // 8 episodes x (1 marker + 1 entities + 3 robots x (303 s x 20 Hz + 1)).
        assert_eq!(summary.messages, 8 * (2 + 3 * (303 * 20 + 1)));
        assert_eq!(summary.topics.len(), 5);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn split_bags_read_in_order() {
    let scenario = Scenario::resolve("homing").unwrap();
    let dir = temp("split");
    let eps = run_episodes(
        &scenario,
        &mut scripted_for(&scenario),
        4,
        5,
        &Init::Random,
        true,
    )
    .unwrap();
    let options = WriterOptions {
        max_bag_duration_ns: Some(400_000_000_000),
        ..WriterOptions::default()
    };
    let mut rec =
        PoolRecorder::create(&dir, &scenario, options, 1_000_000_000_000_000_000).unwrap();
    for (k, ep) in eps.iter().enumerate() {
        rec.record(k as u32, ep.cells.as_ref().unwrap()).unwrap();
    }
    let meta = rec.finish().unwrap();
    assert!(meta.rosbag2_bagfile_information.files.len() >= 2);
    let bag = Bag::open(&dir).unwrap();
    assert_eq!(
        bag.files.len(),
        meta.rosbag2_bagfile_information.files.len()
    );
    let (demos, _) = ingest(&bag, &scenario, &IngestOptions::default()).unwrap();
    assert_eq!(demos.len(), 4);
    assert_eq!(demos[3].cells, *eps[3].cells.as_ref().unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_existing_bag_is_never_overwritten() {
    let scenario = Scenario::resolve("homing").unwrap();
    let dir = temp("exists");
    record(&dir, &scenario, 1);
    let err = PoolRecorder::create(&dir, &scenario, WriterOptions::default(), 0)
        .err()
        .unwrap();
    assert!(matches!(err, BagError::Exists { .. }), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_bags_are_refused_with_the_file_named() {
    let scenario = Scenario::resolve("homing").unwrap();
    let dir = temp("bad");
    record(&dir, &scenario, 1);
    let file = dir.join(format!(
        "{}_0.mcap",
        dir.file_name().unwrap().to_str().unwrap()
    ));
    let bytes = std::fs::read(&file).unwrap();
    let read =
        |path: &std::path::Path| Bag::open(path).and_then(|b| b.read(Damage::Refuse, |_| Ok(())));

    // Truncated.
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let err = read(&cut).unwrap_err().to_string();
    assert!(err.contains("cut.mcap"), "{err}");
    // A truncated file still yields what came before the damage.
    let report = Bag::open(&cut)
        .unwrap()
        .read(Damage::ReadUpTo, |_| Ok(()))
        .unwrap();
    assert!(report.messages > 0 && report.damaged.len() == 1);

    // A flipped byte, in the first chunk or among the indexes: a CRC catches it.
    for k in [200, bytes.len() / 3] {
        let mut flipped = bytes.clone();
        flipped[k] ^= 0x55;
        let flip = dir.join("flip.mcap");
        std::fs::write(&flip, &flipped).unwrap();
        let err = read(&flip).unwrap_err().to_string();
        assert!(err.contains("flip.mcap"), "byte {k}: {err}");
    }

    // Not a bag.
    let text = dir.join("notes.mcap");
    std::fs::write(&text, b"hello, I am not an MCAP file at all").unwrap();
    assert!(read(&text).unwrap_err().to_string().contains("notes.mcap"));
    let err = Bag::open(&dir.join("nothing")).unwrap_err().to_string();
    assert!(err.contains("no such file"), "{err}");

    // A broken metadata.yaml.
    std::fs::write(dir.join("metadata.yaml"), "rosbag2_bagfile_information: [").unwrap();
    let err = Bag::open(&dir).unwrap_err().to_string();
    assert!(
        err.contains("metadata.yaml") && err.contains("broken"),
        "{err}"
    );

    // An empty folder.
    let empty = temp("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let err = Bag::open(&empty).unwrap_err().to_string();
    assert!(err.contains("neither metadata.yaml nor any .mcap"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&empty).unwrap();
}

#[test]
fn a_pose_topic_of_the_wrong_type_is_named() {
    use swarm_bags::{BagWriter, QosProfile};
    use swarm_msgs::std_msgs::StringMsg;
    let scenario = Scenario::resolve("homing").unwrap();
    let dir = temp("wrongtype");
    let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    let t = w.add_topic::<StringMsg>("/cf1/pose", vec![QosProfile::pose()]);
    w.write(
        t,
        1,
        1,
        &StringMsg {
            data: "not a pose".into(),
        },
    )
    .unwrap();
    w.finish().unwrap();
    let err = ingest(
        &Bag::open(&dir).unwrap(),
        &scenario,
        &IngestOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("/cf1/pose carries std_msgs/msg/String"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A live recorder can hear a few poses before the first `/arena/episode` (it
/// travels on its own topic): those poses open the marker's episode, so the bag
/// ingests as if the marker had come first.
#[test]
fn poses_just_before_the_first_marker_belong_to_its_episode() {
    let scenario = Scenario::resolve("aggregation").unwrap();
    let first = temp("marker-first");
    let eps = record(&first, &scenario, 2);
    let late = temp("marker-late");
    let bag = Bag::open(&first).unwrap();
    let mut messages = Vec::new();
    bag.read(Damage::Refuse, |m| {
        messages.push((
            m.channel.clone(),
            m.log_time_ns,
            m.publish_time_ns,
            m.data.to_vec(),
        ));
        Ok(())
    })
    .unwrap();
    // Move the first marker behind the first nine poses.
    let marker = messages
        .iter()
        .position(|m| m.0.topic == "/arena/episode")
        .unwrap();
    let moved = messages.remove(marker);
    let ninth = messages
        .iter()
        .enumerate()
        .filter(|(_, m)| m.0.topic.ends_with("/pose"))
        .nth(8)
        .map(|(i, _)| i)
        .unwrap();
    messages.insert(ninth + 1, moved);
    let mut writer = swarm_bags::BagWriter::create(&late, WriterOptions::default()).unwrap();
    for (c, log, publish, data) in &messages {
        let id = writer.add_topic_raw(&c.topic, &c.type_name, &c.schema, &c.type_hash, Vec::new());
        writer.write_raw(id, *log, *publish, data).unwrap();
    }
    writer.finish().unwrap();
    let options = IngestOptions::default();
    let (a, qa) = ingest(&Bag::open(&first).unwrap(), &scenario, &options).unwrap();
    let (b, qb) = ingest(&Bag::open(&late).unwrap(), &scenario, &options).unwrap();
    assert_eq!(a.len(), eps.len());
    assert_eq!(qb.episodes_found, qa.episodes_found, "{qb:?}");
    assert_eq!(a, b);
    let _ = std::fs::remove_dir_all(&first);
    let _ = std::fs::remove_dir_all(&late);
}

/// A lab keeps one bag per run in a folder: the folder stands for its bags,
/// in name order, and a bag named directly stays as it is.
#[test]
fn a_folder_of_runs_loads_every_bag_in_name_order() {
    let scenario = Scenario::resolve("homing").unwrap();
    let root = temp("runs");
    let first = record(&root.join("run_a"), &scenario, 2);
    let second = record(&root.join("run_b"), &scenario, 1);
    std::fs::write(root.join("notes.txt"), "flown on Tuesday").unwrap();
    let source = swarm_ingest::PoseSource::PoseTopics(swarm_msgs::topics::POSE_PATTERN.into());
    let loaded =
        swarm_ingest::load_recordings(std::slice::from_ref(&root), &scenario, &source).unwrap();
    let want: Vec<_> = first
        .iter()
        .chain(&second)
        .map(|e| e.cells.clone().unwrap())
        .collect();
    assert_eq!(loaded.tracks, want);
    let bags: Vec<&str> = loaded.timing.iter().map(|(b, _)| b.as_str()).collect();
    assert!(
        bags[0].ends_with("run_a") && bags[1].ends_with("run_b"),
        "{bags:?}"
    );
    assert_eq!(
        swarm_ingest::load::expand_bags(&[root.join("run_b")]),
        [root.join("run_b")]
    );
    // A folder with no bag in it stays, for Bag::open to say so.
    let empty = temp("no_runs");
    std::fs::create_dir_all(&empty).unwrap();
    let alone = std::slice::from_ref(&empty);
    assert_eq!(swarm_ingest::load::expand_bags(alone), alone);
    std::fs::remove_dir_all(&root).unwrap();
    std::fs::remove_dir_all(&empty).unwrap();
}
