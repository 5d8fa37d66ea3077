//! Our publishers and subscriptions announce their type's RIHS01 hash in DDS
//! discovery (`PID_USER_DATA`, `typehash=RIHS01_...;`), where rmw reads it and
//! `ros2 topic info -v` shows it. A second DDS participant on a private domain
//! kept on loopback reads our endpoints' announcements, as rmw would.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::{Duration, Instant};

use swarm_msgs::RosMessage;
use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_msgs::std_msgs::UInt32;

/// A DDS domain of this test's own (the process id tells concurrent runs apart).
fn test_domain() -> u16 {
    100 + (11 * 13 + (std::process::id() % 97) as u16) % 130
}

/// The user data rmw expects on an endpoint of type `M`.
fn expected<M: RosMessage>() -> Vec<u8> {
    let hash = M::DEFINITION.type_hash.expect("a type hash");
    format!("typehash={hash};").into_bytes()
}

#[test]
fn endpoints_announce_their_type_hash() {
    let domain = test_domain();
    let ours = swarm_ros::context_on(domain, true).unwrap();
    let mut node = swarm_ros::node(&ours, "type_hash_test").unwrap();
    let _pose =
        swarm_ros::publisher::<PoseStamped>(&mut node, "/cf1/pose", &swarm_ros::reliable(10))
            .unwrap();
    let _episode =
        swarm_ros::publisher::<UInt32>(&mut node, "/arena/episode", &swarm_ros::latched()).unwrap();
    let _goals =
        swarm_ros::subscription::<PoseArray>(&mut node, "/twin/goals", &swarm_ros::reliable(10))
            .unwrap();

    let theirs = swarm_ros::context_on(domain, true).unwrap();
    let participant = theirs.domain_participant();
    let writer_data = |topic: &str| {
        participant
            .discovered_writers()
            .into_iter()
            .find(|w| w.publication_topic_data.topic_name == topic)
            .and_then(|w| w.publication_topic_data.qos().user_data())
    };
    let reader_data = |topic: &str| {
        participant
            .discovered_readers()
            .into_iter()
            .find(|r| r.subscription_topic_data.topic_name() == topic)
            .and_then(|r| r.subscription_topic_data.qos().user_data())
    };
    let deadline = Instant::now() + Duration::from_secs(30);
    let found = loop {
        let found = (
            writer_data("rt/cf1/pose"),
            writer_data("rt/arena/episode"),
            reader_data("rt/twin/goals"),
        );
        if let (Some(_), Some(_), Some(_)) = found {
            break found;
        }
        assert!(
            Instant::now() < deadline,
            "our endpoints were not discovered with user data in 30 s: {found:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    let value = |data: Option<ros2_client::dds::rustdds::policy::UserData>| data.unwrap().value;
    assert_eq!(value(found.0), expected::<PoseStamped>());
    assert_eq!(value(found.1), expected::<UInt32>());
    assert_eq!(value(found.2), expected::<PoseArray>());
}
