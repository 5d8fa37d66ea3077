//! swarmtwin's bags: a rosbag2-compatible MCAP writer and reader, `metadata.yaml`,
//! and ingestion of recorded poses into demonstrations (issue 4). Nothing is built
//! here yet: the foundation (issue 2) only lays out the crate.
