//! MA-GAIL's settings: what the discriminators see, their size and learning
//! rate, the schedule of their trainings (the paper's Algorithm 1: first after 50
//! learner episodes, then every 50th up to episode 1,000, then every 500th), the
//! learner memory, snapshot selection, the warm start and the generator.

use serde::{Deserialize, Serialize};
use swarm_sim::Scenario;

use crate::mappo::MappoConfig;
use crate::{LearnError, require_at_least_one, require_positive};

/// What a discriminator scores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiscInputs {
    /// Cohesion features: minus normalised distances to the other agents and
    /// the fixed entities (the paper's eq. 2).
    Features,
    /// The policy's raw observation (positions; an ablation).
    Observations,
    /// Cohesion features, then the memory cues the policy observes
    /// (`agents.memory`): what the swarm does together and what each agent
    /// remembers of its own track, so that a discriminator can tell, say, a
    /// robot that returns to where it has been from one that explores.
    FeaturesAndMemory,
}

impl DiscInputs {
    /// Values per agent and step.
    pub fn dim(self, scenario: &Scenario) -> usize {
        match self {
            Self::Features => scenario.feature_dim(),
            Self::Observations => scenario.obs_dim(),
            Self::FeaturesAndMemory => scenario.feature_dim() + scenario.memory_dim(),
        }
    }
}

/// MA-GAIL settings. [`Default`] is swarmtwin's choice and
/// [`MagailConfig::paper`] the paper's where it gives one (`docs/decisions.md`
/// measures what each difference buys).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MagailConfig {
    /// Learner episodes (the paper: 10,000).
    pub episodes: u64,
    /// Hidden units of each of the discriminators' two layers.
    pub disc_hidden: usize,
    /// Discriminator learning rate (Adam).
    pub disc_lr: f64,
    /// First discriminator training after this many learner episodes.
    pub first_update: u64,
    /// Then every this many episodes...
    pub early_every: u64,
    /// ...up to this episode...
    pub early_until: u64,
    /// ...and every this many after it.
    pub late_every: u64,
    /// Mini-batch steps per discriminator per training.
    pub disc_steps: usize,
    /// Rows per discriminator mini-batch (half expert, half learner).
    pub disc_batch: usize,
    /// Each discriminator sees every expert agent's features (the paper's
    /// demonstration sharing); off, `D_k` sees expert agent `k`'s only.
    pub share_demonstrations: bool,
    /// One discriminator for all agents instead of `n` (an ablation).
    pub shared_discriminator: bool,
    /// Score consecutive pairs `(f_t, f_{t+1})` of cohesion features instead of
    /// single `f_t` (still state-only: no actions). A single-step discriminator
    /// cannot tell a swarm that explores from one that sits still on the same
    /// cells; a pair can (GAIfO, Torabi et al. 2018). Off is the paper's setting.
    pub transitions: bool,
    /// Learner rows per discriminator kept across trainings (the newest); 0
    /// keeps only those since the last training. A discriminator that forgets
    /// the learner's old mistakes stops penalising them, and the learner drifts
    /// back into them.
    pub learner_buffer: usize,
    /// MiB that the learner rows of all discriminators together may hold; past
    /// it each agent keeps its newest rows. Rows grow with the swarm twice over
    /// (more agents, longer features): 100,000 rows for each of 100 agents
    /// would be 10 GB, where at 3 agents they are 10 MB.
    pub learner_budget_mib: usize,
    /// Snapshots are scored from this fraction of the budget on (0 to 1)...
    pub select_from: f64,
    /// ...every this many learner episodes (0: keep the final policy only)...
    pub select_every: u64,
    /// ...on this many episodes from the demonstrations' starts; the snapshot
    /// whose swarm flies closest to the demonstrations (greedy or sampled,
    /// [`crate::distance`]) is the result. No reward is used.
    pub select_episodes: usize,
    /// Epochs of behaviour cloning on the demonstrations' inferred actions that
    /// start the shared policy before adversarial training (0: a random start,
    /// the paper's).
    pub warm_start_epochs: usize,
    /// What the discriminators see: the cohesion features (the paper's) or the
    /// raw observations (an ablation).
    pub inputs: DiscInputs,
    /// The generator.
    pub mappo: MappoConfig,
}

impl Default for MagailConfig {
    fn default() -> Self {
        Self {
            episodes: 10_000,
            disc_hidden: 128,
            disc_lr: 1e-3,
            first_update: 50,
            early_every: 50,
            early_until: 1_000,
            late_every: 500,
            disc_steps: 300,
            disc_batch: 512,
            share_demonstrations: true,
            shared_discriminator: false,
            transitions: true,
            learner_buffer: 100_000,
            learner_budget_mib: 512,
            select_from: 0.5,
            select_every: 500,
            select_episodes: 64,
            warm_start_epochs: 10,
            // Advantages left unnormalised: near the experts' behaviour the
            // discriminator's rewards are mostly noise, and rescaling noise to
            // unit variance walks the policy away from a good start.
            mappo: MappoConfig {
                advantage_norm: false,
                ..MappoConfig::default()
            },
            inputs: DiscInputs::Features,
        }
    }
}

impl MagailConfig {
    /// Checks the settings (the generator's too); the error names the field.
    pub fn validate(&self) -> Result<(), LearnError> {
        require_positive("disc_lr", self.disc_lr)?;
        if !(0.0..=1.0).contains(&self.select_from) {
            return Err(LearnError::config(
                "select_from",
                "must be a fraction of the budget, 0 to 1",
            ));
        }
        require_at_least_one(&[
            ("episodes", self.episodes as usize),
            ("disc_hidden", self.disc_hidden),
            ("disc_steps", self.disc_steps),
            ("early_every", self.early_every as usize),
            ("late_every", self.late_every as usize),
            ("select_episodes", self.select_episodes),
            ("learner_budget_mib", self.learner_budget_mib),
        ])?;
        if self.disc_batch < 2 {
            return Err(LearnError::config(
                "disc_batch",
                "must be at least 2 (half expert, half learner)",
            ));
        }
        self.mappo.validate()
    }

    /// The paper's settings where it gives them: discriminators at lr 1e-5 on
    /// single cohesion-feature vectors, trained on the learner's newest rows only,
    /// and the final policy kept. [`Default`] is swarmtwin's: pairs of feature
    /// vectors, a remembering discriminator at lr 1e-3 with 300 steps per
    /// training, and the snapshot that flies closest to the demonstrations
    /// (`docs/decisions.md` measures what each change buys).
    pub fn paper() -> Self {
        Self {
            disc_lr: 1e-5,
            disc_steps: 100,
            transitions: false,
            learner_buffer: 0,
            select_every: 0,
            warm_start_epochs: 0,
            mappo: MappoConfig::default(),
            ..Self::default()
        }
    }

    /// Whether a discriminator training falls in `(before, after]` learner
    /// episodes: at `first_update`, every `early_every` up to `early_until`, then
    /// every `late_every`.
    pub fn disc_update_due(&self, before: u64, after: u64) -> bool {
        (before + 1..=after).any(|e| {
            e >= self.first_update
                && ((e <= self.early_until && e % self.early_every.max(1) == 0)
                    || (e > self.early_until && e % self.late_every.max(1) == 0)
                    || e == self.first_update)
        })
    }
}
