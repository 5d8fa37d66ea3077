//! PS-MAPPO's settings, with the defaults of the MAPPO paper's code.

use serde::{Deserialize, Serialize};

use crate::{LearnError, require_at_least_one};

/// PS-MAPPO settings. Every field has the MAPPO paper's default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MappoConfig {
    /// Episodes rolled out side by side per update.
    pub n_envs: usize,
    /// Actor learning rate (Adam).
    pub actor_lr: f64,
    /// Critic learning rate (Adam).
    pub critic_lr: f64,
    /// Adam's epsilon.
    pub adam_eps: f64,
    /// PPO epochs per update.
    pub ppo_epochs: usize,
    /// Mini-batches per epoch.
    pub num_mini_batches: usize,
    /// PPO clip range.
    pub clip: f64,
    /// Discount.
    pub gamma: f64,
    /// GAE lambda.
    pub gae_lambda: f64,
    /// Entropy bonus coefficient.
    pub entropy_coef: f64,
    /// Value-loss coefficient.
    pub value_loss_coef: f64,
    /// Huber delta of the value loss.
    pub huber_delta: f64,
    /// Clip the value update like the policy (MAPPO's `use_clipped_value_loss`).
    pub clipped_value_loss: bool,
    /// Global gradient-norm limit (each network separately).
    pub max_grad_norm: f64,
    /// Normalise value targets with running statistics (MAPPO's ValueNorm).
    pub value_norm: bool,
    /// Standardise advantages over each update's batch.
    pub advantage_norm: bool,
    /// Hidden units per layer (two hidden layers).
    pub hidden: usize,
    /// Gain of the actor's output layer at initialisation.
    pub actor_output_gain: f64,
}

impl Default for MappoConfig {
    fn default() -> Self {
        Self {
            n_envs: 32,
            actor_lr: 5e-4,
            critic_lr: 5e-4,
            adam_eps: 1e-5,
            ppo_epochs: 15,
            num_mini_batches: 1,
            clip: 0.2,
            gamma: 0.99,
            gae_lambda: 0.95,
            entropy_coef: 0.01,
            value_loss_coef: 1.0,
            huber_delta: 10.0,
            clipped_value_loss: true,
            max_grad_norm: 10.0,
            value_norm: true,
            advantage_norm: true,
            hidden: 64,
            actor_output_gain: 0.01,
        }
    }
}

impl MappoConfig {
    /// Checks the settings; the error names the field.
    pub fn validate(&self) -> Result<(), LearnError> {
        require_at_least_one(&[
            ("n_envs", self.n_envs),
            ("ppo_epochs", self.ppo_epochs),
            ("num_mini_batches", self.num_mini_batches),
            ("hidden", self.hidden),
        ])?;
        for (field, v) in [("actor_lr", self.actor_lr), ("critic_lr", self.critic_lr)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(LearnError::config(field, format!("{v}; must be > 0")));
            }
        }
        for (field, v, lo, hi) in [
            ("gamma", self.gamma, 0.0, 1.0),
            ("gae_lambda", self.gae_lambda, 0.0, 1.0),
            ("clip", self.clip, 0.0, 10.0),
        ] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(LearnError::config(
                    field,
                    format!("{v}; must be in [{lo}, {hi}]"),
                ));
            }
        }
        Ok(())
    }
}
