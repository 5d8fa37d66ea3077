//! Any bytes as an MCAP file: the reader returns messages or an error, never
//! panics; every message it yields goes through ingestion's decoders.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swarm_msgs::decode;
use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_msgs::std_msgs::UInt32;

fuzz_target!(|data: &[u8]| {
    let mut count = 0;
    let _ = swarm_bags::reader::read_stream(
        data,
        std::path::Path::new("fuzz.mcap"),
        &mut |m| {
            let _ = decode::<PoseStamped>(m.data);
            let _ = decode::<PoseArray>(m.data);
            let _ = decode::<UInt32>(m.data);
            Ok(())
        },
        &mut count,
    );
});
