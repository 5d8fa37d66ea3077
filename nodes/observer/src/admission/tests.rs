//! Unit tests of admission: what is rejected, what is counted, what is kept.

use super::*;
use swarm_msgs::topics::pose_message;

fn topic() -> TopicState {
    TopicState::new(TopicReport::new(
        "/cf1/pose",
        Kind::Pose.ros_type(),
        "reliable",
        false,
        1,
    ))
}

fn pose(log_ns: u64, stamp_ns: u64, writer: Option<([u8; 16], i64)>) -> Received {
    Received {
        topic: 0,
        log_ns,
        sample: Sample::Pose(pose_message(stamp_ns, 1.0, 2.0, 0.5)),
        writer,
    }
}

const GID: [u8; 16] = [7; 16];

#[test]
fn a_sample_is_written_at_its_stamp() {
    let mut t = topic();
    assert_eq!(t.admit(&pose(5_000, 3_000, Some((GID, 1)))), Some(3_000));
    let episode = Received {
        topic: 0,
        log_ns: 6_000,
        sample: Sample::Episode(UInt32 { data: 2 }),
        writer: Some((GID, 2)),
    };
    assert_eq!(t.admit(&episode), Some(6_000), "no stamp: the log time");
    assert_eq!(t.report.messages, 2);
    assert_eq!(t.report.duplicates + t.report.out_of_order, 0);
}

#[test]
fn a_nan_pose_is_rejected_and_counted() {
    let mut t = topic();
    let mut r = pose(1_000, 1_000, Some((GID, 1)));
    if let Sample::Pose(p) = &mut r.sample {
        p.pose.position.y = f64::NAN;
    }
    assert_eq!(t.admit(&r), None);
    let mut array = PoseArray::default();
    array
        .poses
        .push(pose_message(0, f64::INFINITY, 0.0, 0.0).pose);
    r.sample = Sample::Array(array);
    assert_eq!(t.admit(&r), None);
    assert_eq!(t.report.rejected_non_finite, 2);
    assert_eq!(t.report.messages, 0);
}

#[test]
fn a_repeated_sequence_number_or_stamp_is_a_duplicate() {
    let mut t = topic();
    assert!(t.admit(&pose(1_000, 1_000, Some((GID, 5)))).is_some());
    assert!(t.admit(&pose(2_000, 2_000, Some((GID, 5)))).is_some());
    assert_eq!(t.report.duplicates, 1, "sequence number 5 again");
    assert!(t.admit(&pose(3_000, 2_000, Some((GID, 6)))).is_some());
    assert_eq!(t.report.duplicates, 2, "the previous stamp again");
    // Another writer counts its own sequence numbers.
    assert!(t.admit(&pose(4_000, 4_000, Some(([8; 16], 5)))).is_some());
    assert_eq!(t.report.duplicates, 2);
    assert_eq!(t.report.messages, 4, "repeats are written");
}

#[test]
fn an_earlier_stamp_is_out_of_order() {
    let mut t = topic();
    assert!(t.admit(&pose(1_000, 2_000_000, Some((GID, 1)))).is_some());
    assert_eq!(
        t.admit(&pose(2_000, 1_000_000, Some((GID, 2)))),
        Some(1_000_000)
    );
    assert_eq!(t.report.out_of_order, 1);
    assert!(t.admit(&pose(3_000, 1_500_000, Some((GID, 3)))).is_some());
    assert_eq!(t.report.out_of_order, 2, "still before the latest stamp");
    assert_eq!(t.report.duplicates, 0);
}

#[test]
fn a_long_silence_is_a_gap() {
    let mut t = topic();
    let ms = 1_000_000u64;
    for k in 0..12 {
        t.admit(&pose(k * 10 * ms, k * 10 * ms + 1, Some((GID, k as i64))));
    }
    assert_eq!(t.report.gaps, 0);
    t.admit(&pose(1_110 * ms, 1_110 * ms + 1, Some((GID, 12))));
    assert_eq!(t.report.gaps, 1);
    assert!((t.report.longest_gap_s - 1.0).abs() < 1e-9);
    let r = t.final_report();
    assert_eq!(r.messages, 13);
    assert!((r.rate_hz - 12.0 / 1.11).abs() < 1e-9);
}

#[test]
fn an_undecodable_sample_is_counted_not_written() {
    let mut t = topic();
    let r = Received {
        topic: 0,
        log_ns: 1_000,
        sample: Sample::Undecodable("bad CDR".into()),
        writer: None,
    };
    assert_eq!(t.admit(&r), None);
    assert_eq!(t.report.undecodable, 1);
    assert_eq!(t.report.messages, 0);
    let line = t.status_line(Duration::from_secs(1), Duration::from_secs(1), 0);
    assert!(
        line.ends_with("0 msgs, 0.0/s, 0 gaps, 1 rejected"),
        "{line}"
    );
}

#[test]
fn dds_type_names_map_to_kinds() {
    assert_eq!(
        Kind::of_dds("geometry_msgs::msg::dds_::PoseStamped_"),
        Some(Kind::Pose)
    );
    assert_eq!(
        Kind::of_dds("std_msgs::msg::dds_::UInt32_"),
        Some(Kind::Episode)
    );
    assert_eq!(Kind::of_dds("std_msgs::msg::dds_::String_"), None);
}
