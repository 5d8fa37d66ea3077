//! What flies a swarm, and how it is judged: the [`Controller`] a command names
//! (scripted, random, a zoo member, a shipped expert or a model folder), the
//! experts shipped in the binary ([`shipped`]), model folders and training
//! checkpoints on disk ([`model_io`]), episodes with action noise and their
//! return statistics ([`returns`]), and the [`yardstick`] that normalised
//! returns are measured against. The nodes and the lab share it.

pub mod controller;
pub mod model_io;
pub mod returns;
pub mod shipped;
pub mod yardstick;

pub use controller::Controller;
pub use returns::{ReturnStats, episode_returns, noisy_episodes};
pub use yardstick::{Normalized, Yardstick, fitting_expert};
