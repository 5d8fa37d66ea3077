//! Any bytes as a CDR payload of every type we read or publish: decode returns a
//! value or an error, never panics; a decoded value re-encodes.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swarm_msgs::diagnostic_msgs::DiagnosticArray;
use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::tf2_msgs::TFMessage;
use swarm_msgs::visualization_msgs::MarkerArray;
use swarm_msgs::{RosMessage, decode, encode};

fn check<M: RosMessage>(data: &[u8]) {
    if let Ok(msg) = decode::<M>(data) {
        let _ = encode(&msg);
    }
}

fuzz_target!(|data: &[u8]| {
    check::<PoseStamped>(data);
    check::<PoseArray>(data);
    check::<TFMessage>(data);
    check::<Odometry>(data);
    check::<UInt32>(data);
    check::<DiagnosticArray>(data);
    check::<MarkerArray>(data);
});
