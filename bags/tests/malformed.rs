//! Malformed MCAP files found by fuzzing are refused with the file named, and
//! without the allocations their lying lengths ask for.
#![allow(clippy::unwrap_used, clippy::expect_used)]

/// A fuzz case: a channel record whose topic string claims 3.4 GB. It is
/// refused as malformed, without the allocation.
#[test]
fn a_lying_length_is_refused_without_allocating_it() {
    let err = stream_error(include_bytes!("data/oom_channel_string.mcap"), "oom.mcap");
    assert!(err.contains("oom.mcap"), "{err}");
}

/// A fuzz case: an uncompressed chunk whose inner record runs past the
/// chunk's end (the mcap crate's chunk walker overflows on it). Refused as
/// malformed.
#[test]
fn a_record_overrunning_its_chunk_is_refused() {
    let err = stream_error(
        include_bytes!("data/overflow_uncompressed_chunk.mcap"),
        "overflow.mcap",
    );
    assert!(err.contains("overflow.mcap"), "{err}");
}

/// The error reading `data` as one MCAP file named `name`.
fn stream_error(data: &[u8], name: &str) -> String {
    let mut count = 0;
    swarm_bags::reader::read_stream(
        data,
        std::path::Path::new(name),
        &mut |_| Ok(()),
        &mut count,
    )
    .unwrap_err()
    .to_string()
}
