//! The swarmtwin offline lab: the commands that run without a ROS graph and
//! around the runtime libraries. Demonstration pools written as bags, `bag
//! check` and `bag export`, `scenario from-bag`, expert training, evaluation,
//! the paper's experiments, sweeps and zoo, and the benchmarks of the pure
//! parts. Reconstruction itself is `swarm_reconstruction`, controllers and
//! model folders `swarm_models`, figures `swarm_figures`, ingestion
//! `swarm_ingest`; the nodes link those, never this crate.
//!
//! Every command takes a typed settings struct (the command line maps its flags
//! onto one) and either prints its report or returns it. Nothing here opens a DDS
//! socket.

pub mod bag_check;
pub mod bag_export;
pub mod bags_cmd;
pub mod bench;
pub mod eval;
pub mod experiment;
pub mod scenario_cmd;
pub mod sim;
pub mod train;
