//! swarmtwin's learners, on burn's `flex` CPU backend: PS-MAPPO for the experts
//! and as the MA-GAIL generator ([`mappo`]), evaluation ([`eval`]) and model files
//! with their cards ([`model`]), and MA-GAIL with demonstration sharing
//! ([`magail`]), with the paper's baselines BC ([`bc`]) and PS-AIRL ([`psairl`]).
//!
//! Like `swarm_sim`, this crate is synchronous, seeded and touches no files or
//! clocks: models and checkpoints come and go as bytes, and the binary times,
//! saves and reports.

pub mod advantage;
pub mod backend;
pub mod bc;
pub mod behaviour;
pub mod distance;
pub mod eval;
pub mod magail;
pub mod mappo;
pub mod model;
pub mod nets;
pub mod psairl;
pub mod tensors;

pub use mappo::{Mappo, MappoConfig};

/// What can go wrong while learning or loading a model.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// A setting is out of range.
    #[error("config field `{field}`: {problem}")]
    Config {
        /// The field.
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// Inputs of the wrong size or with non-finite values.
    #[error("{0}")]
    Shape(String),
    /// The tensor backend refused an operation.
    #[error("tensor backend: {0}")]
    Backend(String),
    /// A checkpoint or model record that cannot be read.
    #[error("{0}")]
    Checkpoint(String),
    /// A model that does not fit the scenario it is used with.
    #[error("model card does not match scenario `{scenario}`: {mismatches}")]
    CardMismatch {
        /// The scenario asked for.
        scenario: String,
        /// Every mismatch, `; `-separated.
        mismatches: String,
    },
    /// The environment refused a step.
    #[error(transparent)]
    Env(#[from] swarm_sim::EnvError),
}

impl LearnError {
    /// A [`LearnError::Config`]: `field` is `problem`.
    pub(crate) fn config(field: &str, problem: impl Into<String>) -> Self {
        Self::Config {
            field: field.into(),
            problem: problem.into(),
        }
    }
}

/// Refuses the first of `fields`, `(name, value)` in the order given, that is 0.
pub(crate) fn require_at_least_one(fields: &[(&str, usize)]) -> Result<(), LearnError> {
    match fields.iter().find(|&&(_, value)| value == 0) {
        Some(&(field, _)) => Err(LearnError::config(field, "must be at least 1")),
        None => Ok(()),
    }
}

/// Refuses a learning rate (or any such setting) `value` of `field` that is not
/// a positive number.
pub(crate) fn require_positive(field: &str, value: f64) -> Result<(), LearnError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(LearnError::config(field, "must be a positive number"))
    }
}
