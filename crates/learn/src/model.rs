//! Model files: a burn record of the shared actor plus a card that says what the
//! model was trained on and how, so that loading it against the wrong scenario is
//! refused with every mismatch named.

use burn::module::Module;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use swarm_sim::{GridMap, MemoryCue, N_ACTIONS, Scenario};

use crate::LearnError;
use crate::backend::{BACKEND_NAME, inference_device};
use crate::mappo::load_record;
use crate::nets::Mlp;

/// The card's format version.
pub const CARD_VERSION: u32 = 1;

/// What one input vector holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LayoutCard {
    /// Number of values.
    pub dim: usize,
    /// Their order and scaling.
    pub layout: String,
    /// The memory cues the values end with, in order (`agents.memory` of the
    /// scenario it was trained in); none for features.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub memory: Vec<MemoryCue>,
}

/// How grid cells map to the motion layer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridCard {
    /// Cells along x.
    pub width: u16,
    /// Cells along y.
    pub height: u16,
    /// Cell size along x, metres.
    pub cell_x_m: f64,
    /// Cell size along y, metres.
    pub cell_y_m: f64,
    /// Hover height, metres.
    pub hover_height_m: f64,
}

/// The network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkCard {
    /// Layer sizes, input first.
    pub sizes: Vec<usize>,
    /// Hidden activation.
    pub activation: String,
    /// The burn backend it was trained on.
    pub backend: String,
    /// One network per agent (agent `k` flies network `k`, as BC trains them)
    /// instead of one shared by all; the record then holds `n_agents` of them.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub per_agent: bool,
}

/// How training went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingCard {
    /// Seed of the run.
    pub seed: u64,
    /// Learner episodes.
    pub episodes: u64,
    /// Updates.
    pub updates: u64,
    /// Wall time, seconds.
    pub wall_time_s: f64,
    /// Mean true return of the last updates' rollouts (sampled actions); none
    /// for a learner that never flies while it learns (BC).
    pub final_return: Option<f64>,
}

/// Everything a model file says about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelCard {
    /// Card format version.
    pub card_version: u32,
    /// `ps-mappo`, `ma-gail`, `bc` or `ps-airl`.
    pub algorithm: String,
    /// Scenario name.
    pub scenario: String,
    /// Digest of the scenario's control-layer definition.
    pub scenario_fingerprint: String,
    /// Swarm agents.
    pub n_agents: usize,
    /// The policy's input.
    pub observation: LayoutCard,
    /// The cohesion features (discriminator input).
    pub features: LayoutCard,
    /// Grid mapping.
    pub grid: GridCard,
    /// The actor network.
    pub network: NetworkCard,
    /// How actions are chosen when the model flies: `greedy` (most likely) or
    /// `sample` (drawn from the policy; chosen on validation episodes when the
    /// greedy policy deadlocks, e.g. agents contending for one cell).
    pub action_selection: String,
    /// The algorithm's settings.
    pub config: serde_json::Value,
    /// Training summary.
    pub training: TrainingCard,
    /// `sha256:` of the actor record.
    pub content_hash: String,
}

/// `sha256:<hex>` of `bytes`.
pub fn content_hash(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    format!("sha256:{hex}")
}

/// A digest of everything in a scenario that changes what a policy sees or earns
/// (not its name, description or motion settings).
pub fn scenario_fingerprint(scenario: &Scenario) -> String {
    let relevant = serde_json::json!({
        "grid": scenario.grid,
        "agents": scenario.agents,
        "entities": scenario.entities,
        // `[episode] timing` only says how bags are read: the fingerprint keeps
        // `{"steps": steps}` alone, as every shipped model's card was made with.
        "episode": { "steps": scenario.episode.steps },
        "features": scenario.features,
        "reward": scenario.reward,
    });
    let hash = content_hash(relevant.to_string().as_bytes());
    hash.chars().take(7 + 16).collect()
}

/// The observation layout of a scenario, in words.
pub fn observation_card(scenario: &Scenario) -> LayoutCard {
    let entities = match scenario.agents.observe_nearest {
        Some(k) => format!(
            "own (x, y); then (x, y) of the {k} nearest other agents or fixed entities within {} cells (Chebyshev), nearest first, ties by id (agents before fixed entities); each / (grid - 1); (-1, -1) for empty slots",
            scenario.agents.perception_range
        ),
        None => format!(
            "own (x, y); then (x, y) of the {} other agents by id and the {} fixed entities by id; each / (grid - 1); (-1, -1) beyond {} cells (Chebyshev)",
            scenario.n_agents() - 1,
            scenario.n_fixed(),
            scenario.agents.perception_range
        ),
    };
    let cues: Vec<&str> = scenario
        .agents
        .memory
        .iter()
        .map(|c| match c {
            MemoryCue::Visited => "visited: for the cells right, left, forward and backward, 1 if this agent stood there this episode, 0 if not, -1 off the grid",
            MemoryCue::Time => "time: the fraction of the episode elapsed",
            MemoryCue::LastMove => "last_move: the action that made this agent's last move, one-hot over stop, right, left, forward, backward (stop when blocked or at the start)",
        })
        .collect();
    let layout = if cues.is_empty() {
        entities
    } else {
        format!("{entities}; then memory cues: {}", cues.join("; "))
    };
    LayoutCard {
        dim: scenario.obs_dim(),
        layout,
        memory: scenario.agents.memory.clone(),
    }
}

/// The feature layout of a scenario, in words.
pub fn feature_card(scenario: &Scenario) -> LayoutCard {
    LayoutCard {
        memory: Vec::new(),
        dim: scenario.feature_dim(),
        layout: format!(
            "-dist(i, j) / grid diagonal for the {} other agents ({}) then the {} fixed entities by id",
            scenario.n_agents() - 1,
            if scenario.features.sort_agents {
                "nearest first"
            } else {
                "by id"
            },
            scenario.n_fixed()
        ),
    }
}

/// The grid mapping of a scenario.
pub fn grid_card(scenario: &Scenario) -> GridCard {
    let map = GridMap::of(scenario);
    GridCard {
        width: scenario.grid.width,
        height: scenario.grid.height,
        cell_x_m: map.cell_x_m,
        cell_y_m: map.cell_y_m,
        hover_height_m: scenario.motion.hover_height_m,
    }
}

impl ModelCard {
    /// A card for an actor of `sizes` trained by `algorithm` on `scenario`.
    pub fn new(
        algorithm: &str,
        scenario: &Scenario,
        sizes: Vec<usize>,
        config: serde_json::Value,
        training: TrainingCard,
        record: &[u8],
    ) -> Self {
        Self {
            card_version: CARD_VERSION,
            algorithm: algorithm.into(),
            scenario: scenario.name.clone(),
            scenario_fingerprint: scenario_fingerprint(scenario),
            n_agents: scenario.n_agents(),
            observation: observation_card(scenario),
            features: feature_card(scenario),
            grid: grid_card(scenario),
            network: NetworkCard {
                sizes,
                activation: "relu".into(),
                backend: BACKEND_NAME.into(),
                per_agent: false,
            },
            action_selection: crate::eval::GREEDY.into(),
            config,
            training,
            content_hash: content_hash(record),
        }
    }

    /// `scenario` as this model observes it: with the memory cues it was
    /// trained with (what a model remembers is its own, not the world's).
    pub fn observed(&self, scenario: &Scenario) -> Scenario {
        let mut seen = scenario.clone();
        seen.agents.memory.clone_from(&self.observation.memory);
        seen
    }

    /// Every way this card disagrees with `scenario` (its world; the memory
    /// cues are the card's); empty when it fits.
    pub fn mismatches(&self, scenario: &Scenario) -> Vec<String> {
        let scenario = &self.observed(scenario);
        let mut out = Vec::new();
        if self.card_version != CARD_VERSION {
            out.push(format!(
                "card version {} (this swarmtwin reads {CARD_VERSION})",
                self.card_version
            ));
        }
        if self.scenario != scenario.name {
            out.push(format!("trained on scenario `{}`", self.scenario));
        }
        if self.n_agents != scenario.n_agents() {
            out.push(format!(
                "{} agents, the scenario has {}",
                self.n_agents,
                scenario.n_agents()
            ));
        }
        if self.observation.dim != scenario.obs_dim() {
            out.push(format!(
                "observations of {} values, the scenario gives {}",
                self.observation.dim,
                scenario.obs_dim()
            ));
        }
        if self.features.dim != scenario.feature_dim() {
            out.push(format!(
                "features of {} values, the scenario gives {}",
                self.features.dim,
                scenario.feature_dim()
            ));
        }
        let grid = grid_card(scenario);
        if (self.grid.width, self.grid.height) != (grid.width, grid.height) {
            out.push(format!(
                "a {} x {} grid, the scenario's is {} x {}",
                self.grid.width, self.grid.height, grid.width, grid.height
            ));
        }
        if self.network.sizes.first() != Some(&scenario.obs_dim())
            || self.network.sizes.last() != Some(&N_ACTIONS)
        {
            out.push(format!("a network of sizes {:?}", self.network.sizes));
        }
        let fp = scenario_fingerprint(scenario);
        if out.is_empty() && self.scenario_fingerprint != fp {
            out.push(format!(
                "the scenario's definition changed since training: its grid, agents, fixed entities, episode length, features or reward differ from the one the model learned in (fingerprint {} vs {fp}); evaluate with the scenario file it was trained with, or retrain",
                self.scenario_fingerprint
            ));
        }
        out
    }
}

/// A trained policy, ready to fly: its card and its actor.
#[derive(Debug, Clone)]
pub struct PolicyModel {
    /// The card.
    pub card: ModelCard,
    /// One shared actor, or one per agent.
    actors: Vec<Mlp>,
}

/// Several networks in one burn record (BC's per-agent actors).
#[derive(Module, Debug)]
pub struct AgentNets {
    /// Agent `k`'s network.
    pub nets: Vec<Mlp>,
}

impl PolicyModel {
    /// Rebuilds a model from its card and actor record, checking the record
    /// against the card's content hash.
    pub fn from_parts(card: ModelCard, record: &[u8]) -> Result<Self, LearnError> {
        let hash = content_hash(record);
        if hash != card.content_hash {
            return Err(LearnError::Checkpoint(format!(
                "the actor record's hash {hash} is not the card's {}: the file is corrupt or from another model",
                card.content_hash
            )));
        }
        if card.network.sizes.len() < 2 {
            return Err(LearnError::Checkpoint(format!(
                "the card's network sizes {:?} name no layers",
                card.network.sizes
            )));
        }
        let device = inference_device();
        let template = Mlp::new(
            &card.network.sizes,
            1.0,
            &mut swarm_sim::Rng::new(0),
            &device,
        );
        let actors = if card.network.per_agent {
            let nets = AgentNets {
                nets: vec![template; card.n_agents],
            };
            load_record(nets, record, "actors")?.nets
        } else {
            vec![load_record(template, record, "actor")?]
        };
        // A record loads whatever shapes it holds: the card must describe them,
        // or inference would fail deep inside the backend.
        for (k, actor) in actors.iter().enumerate() {
            let found = actor.sizes();
            if found != card.network.sizes {
                return Err(LearnError::Checkpoint(format!(
                    "the card says the network has sizes {:?}, but actor {k} of the record has {found:?}",
                    card.network.sizes
                )));
            }
        }
        if card.network.sizes.first() != Some(&card.observation.dim) {
            return Err(LearnError::Checkpoint(format!(
                "the card's observation dim {} is not its network's input size {:?}",
                card.observation.dim,
                card.network.sizes.first()
            )));
        }
        Ok(Self { card, actors })
    }

    /// A model straight from a trained actor (no files involved).
    pub fn from_actor(card: ModelCard, actor: Mlp) -> Self {
        Self {
            card,
            actors: vec![actor],
        }
    }

    /// Refuses the model for `scenario` unless its card fits, naming every mismatch.
    pub fn check(&self, scenario: &Scenario) -> Result<(), LearnError> {
        let mismatches = self.card.mismatches(scenario);
        if mismatches.is_empty() {
            Ok(())
        } else {
            Err(LearnError::CardMismatch {
                scenario: scenario.name.clone(),
                mismatches: mismatches.join("; "),
            })
        }
    }

    /// Action logits for `rows` observations, `[row][action]`.
    pub fn logits(&self, observations: &[f32], rows: usize) -> Result<Vec<f32>, LearnError> {
        crate::eval::policy_logits(&self.actors, observations, rows, self.card.observation.dim)
    }

    /// The actor networks: one shared, or one per agent.
    pub fn actors(&self) -> &[Mlp] {
        &self.actors
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fingerprint every shipped model's card was made with: a scenario's
    /// `[episode]` enters it as `{"steps": steps}` alone, so settings that only
    /// change how bags are read leave it as it was.
    #[test]
    fn fingerprint_of_the_builtin_aggregation_is_unchanged() {
        let mut scenario = Scenario::resolve("aggregation").unwrap();
        assert_eq!(scenario_fingerprint(&scenario), "sha256:0de23280654d894d");
        scenario.episode.timing = swarm_sim::Timing::Pinned;
        assert_eq!(scenario_fingerprint(&scenario), "sha256:0de23280654d894d");
        scenario.episode.steps = 51;
        assert_ne!(scenario_fingerprint(&scenario), "sha256:0de23280654d894d");
    }
    /// A model trained with memory cues carries them to any copy of its world:
    /// the card fits the scenario without cues (as `eval` and `replay` are given
    /// it) and says which cues to observe; a different world is still refused.
    #[test]
    fn a_card_brings_its_memory_cues_to_its_world() {
        let plain = Scenario::resolve("obstacle_avoidance").unwrap();
        let mut remembering = plain.clone();
        remembering.agents.memory = vec![MemoryCue::Visited, MemoryCue::Time];
        let card_for = |scenario: &Scenario| {
            let training = TrainingCard {
                seed: 0,
                episodes: 0,
                updates: 0,
                wall_time_s: 0.0,
                final_return: None,
            };
            let sizes = vec![scenario.obs_dim(), 8, N_ACTIONS];
            ModelCard::new("bc", scenario, sizes, serde_json::json!({}), training, b"x")
        };
        let card = card_for(&remembering);
        assert_eq!(card.observation.dim, plain.obs_dim() + 5);
        assert_eq!(card.observation.memory, remembering.agents.memory);
        assert!(
            card.observation.layout.contains("visited"),
            "{}",
            card.observation.layout
        );
        assert!(
            card.mismatches(&plain).is_empty(),
            "{:?}",
            card.mismatches(&plain)
        );
        assert!(card.mismatches(&remembering).is_empty());
        assert_eq!(card.observed(&plain), remembering);
        let mut moved = plain.clone();
        moved.entities.cells[0] = [0, 0];
        assert!(!card.mismatches(&moved).is_empty());
        // A card without cues (every shipped expert's) flies without them,
        // whatever the scenario file asks of its own learners.
        let shipped_like = card_for(&plain);
        assert!(shipped_like.mismatches(&remembering).is_empty());
        assert_eq!(shipped_like.observed(&remembering), plain);
        let text = serde_json::to_string(&shipped_like).unwrap();
        assert!(!text.contains("memory"), "{text}");
    }
}
