//! The swarmtwin offline lab: everything that runs without a ROS graph.
//! Demonstration pools written as bags, expert training, evaluation,
//! reconstruction (MA-GAIL, BC, PS-AIRL) with checkpoints, the paper's
//! experiments and sweeps, figures and plots, model folders, the shipped experts,
//! and the benchmarks of these pure parts.
//!
//! Every command takes a typed settings struct (the command line maps its flags
//! onto one) and either prints its report or returns it. Nothing here opens a DDS
//! socket; the nodes under `nodes/` build on these functions.

pub mod bag_check;
pub mod bag_export;
pub mod bags_cmd;
pub mod bench;
pub mod controller;
pub mod eval;
pub mod experiment;
pub mod figures;
pub mod model_io;
pub mod plot;
mod progress;
pub mod reconstruct;
pub mod scenario_cmd;
pub mod shipped;
pub mod sim;
pub mod train;

pub use controller::Controller;
