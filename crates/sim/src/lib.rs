//! The swarmtwin simulator: the control layer of the paper (a Dec-POMDP grid world
//! with observations, cohesion features and the three scenario rewards), the
//! scripted and random swarms, a zoo of stateful controllers to reconstruct, and
//! the motion layer the twin flies.
//!
//! Pure and synchronous: no files (scenarios are parsed from text the caller reads,
//! or from the embedded copies), no sockets, no clocks; every random draw comes from
//! an explicit seed.
//!
//! ```
//! use swarm_sim::{Init, RandomPolicy, Scenario, run_episodes, scripted_for};
//!
//! let scenario = Scenario::resolve("aggregation").unwrap();
//! let random = run_episodes(&scenario, &mut RandomPolicy, 20, 7, &Init::Random, false).unwrap();
//! let scripted = run_episodes(&scenario, &mut scripted_for(&scenario), 20, 7, &Init::Random, false).unwrap();
//! let mean = |eps: &[swarm_sim::Episode]| eps.iter().map(|e| e.episode_return).sum::<f32>() / eps.len() as f32;
//! assert!(mean(&scripted) > mean(&random));
//! ```

pub mod env;
pub mod episode;
pub mod metric;
pub mod motion;
pub mod policy;
pub mod rng;
pub mod scenario;
pub mod scripted;
pub mod stats;
pub mod tracks;
pub mod zoo;

pub use env::{ACTION_DELTAS, Cell, EnvError, N_ACTIONS, VecEnv};
pub use episode::{Episode, Init, run_episodes};
pub use motion::{GridMap, MotionConfig, MotionWorld};
pub use policy::{AvoidingRandomPolicy, EpsilonPolicy, Policy, RandomPolicy, StillPolicy};
pub use rng::Rng;
pub use scenario::{EntityKind, MemoryCue, RewardSpec, Scenario, ScenarioError, Timing};
pub use scripted::scripted_for;
pub use stats::Summary;
pub use tracks::Track;
