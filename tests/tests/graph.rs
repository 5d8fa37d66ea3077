//! The ROS graph our nodes make, as a ROS user sees it: the endpoints each node
//! offers and nothing it does not mean to offer. Each test starts nodes on a
//! private DDS domain kept on loopback and reads DDS discovery from the test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use swarm_e2e::{interrupt, spawn_node, stderr, test_domain};

/// The twin offers what a ROS node of its kind would: its goal readers and pose
/// writers, and no `/clock` reader (ros2-client's spinner would add one, typed
/// `builtin_interfaces/msg/Time` under no node). Its commander gating reads
/// `ros_discovery_info` itself, and still learns who wrote what: the pipeline
/// test's twin obeys replay and only replay.
#[test]
fn the_twin_opens_no_clock_reader() {
    let domain = test_domain(6);
    let twin = spawn_node(domain, &["twin", "--time-scale", "10"]);
    let context = swarm_ros::context_on(domain, true).unwrap();
    let participant = context.domain_participant();
    let topics = || -> Vec<String> {
        participant
            .discovered_readers()
            .iter()
            .map(|r| r.subscription_topic_data.topic_name().clone())
            .collect()
    };
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while !topics().iter().any(|t| t == "rt/twin/cf1/goal_pose") {
        assert!(
            std::time::Instant::now() < deadline,
            "the twin's goal reader was never discovered: {:?}",
            topics()
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    // Discovery announces a participant's readers together; give stragglers a
    // moment all the same.
    std::thread::sleep(Duration::from_secs(2));
    let readers = topics();
    assert!(
        !readers.iter().any(|t| t.contains("clock")),
        "a /clock reader: {readers:?}"
    );
    assert!(
        readers.iter().any(|t| t == "ros_discovery_info"),
        "the commander gating reads ros_discovery_info: {readers:?}"
    );
    let out = interrupt(twin, Duration::from_secs(10));
    assert!(out.status.success(), "{}", stderr(&out));
}
