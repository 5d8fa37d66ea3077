//! Scenarios: every number of the control layer and the motion layer, read from
//! `scenarios/*.toml`, checked once, and refused with an error that names the file,
//! the field and what is wrong.
//!
//! The tables of a file are in `spec`, the checks of their values in `validate`.

mod spec;
#[cfg(test)]
mod tests;
mod validate;

use serde::{Deserialize, Serialize};

pub use spec::{
    AgentSpec, EntityKind, EntitySpec, EpisodeSpec, FeatureSpec, GridSpec, MemoryCue, RewardSpec,
    Timing,
};

use crate::env::Cell;
use crate::motion::MotionConfig;

/// The scenarios shipped in `scenarios/`, embedded so every command works from any
/// directory without a checkout.
pub const BUILTIN: [(&str, &str); 3] = [
    (
        "aggregation",
        include_str!("../../../../scenarios/aggregation.toml"),
    ),
    ("homing", include_str!("../../../../scenarios/homing.toml")),
    (
        "obstacle_avoidance",
        include_str!("../../../../scenarios/obstacle_avoidance.toml"),
    ),
];

/// Larger swarms (scale benchmarks): aggregation with 10, 30 and 100 agents on
/// larger grids, fixed entities in proportion to the area, and observations of
/// the 6 nearest entities. Resolvable by name; not part of the paper's set.
pub const LARGE: [(&str, &str); 3] = [
    (
        "aggregation_n10",
        include_str!("../../../../scenarios/aggregation_n10.toml"),
    ),
    (
        "aggregation_n30",
        include_str!("../../../../scenarios/aggregation_n30.toml"),
    ),
    (
        "aggregation_n100",
        include_str!("../../../../scenarios/aggregation_n100.toml"),
    ),
];

/// A scenario that cannot be used, with where and why.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The name is neither a built-in scenario nor a readable file.
    #[error(
        "unknown scenario `{name}`: expected one of aggregation, homing, obstacle_avoidance (the paper's), aggregation_n10, aggregation_n30, aggregation_n100 (larger swarms), or the path of a scenario .toml file"
    )]
    Unknown {
        /// What was asked for.
        name: String,
    },
    /// The file could not be read.
    #[error("cannot read scenario file {origin}")]
    Io {
        /// The file.
        origin: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML, or a field has the wrong type or an unknown name.
    #[error("{origin}: {message}")]
    Parse {
        /// The file.
        origin: String,
        /// The parser's account, with line, column and field.
        message: String,
    },
    /// A field has a value the simulator cannot use.
    #[error("{origin}: field `{field}`: {problem}")]
    Invalid {
        /// The file.
        origin: String,
        /// Dotted path of the field, e.g. `entities.cells[2]`.
        field: String,
        /// What is wrong and what would be right.
        problem: String,
    },
}

/// A scenario file, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, e.g. `aggregation`.
    pub name: String,
    /// One line for humans.
    #[serde(default)]
    pub description: String,
    /// The grid.
    pub grid: GridSpec,
    /// The swarm.
    pub agents: AgentSpec,
    /// The fixed entities.
    pub entities: EntitySpec,
    /// Episode settings.
    pub episode: EpisodeSpec,
    /// Feature settings.
    #[serde(default)]
    pub features: FeatureSpec,
    /// The reward.
    pub reward: RewardSpec,
    /// The motion layer (defaults: the paper's 3 m x 3 m Crazyflie world).
    #[serde(default)]
    pub motion: MotionConfig,
}

impl Scenario {
    /// A built-in scenario by name, or a scenario file by path.
    pub fn resolve(name_or_path: &str) -> Result<Self, ScenarioError> {
        if let Some((name, text)) = BUILTIN
            .iter()
            .chain(LARGE.iter())
            .find(|(name, _)| *name == name_or_path)
        {
            return Self::embedded(name, text);
        }
        let path = std::path::Path::new(name_or_path);
        let looks_like_file = path.extension().is_some_and(|ext| ext == "toml")
            || name_or_path.contains(std::path::MAIN_SEPARATOR);
        if !looks_like_file {
            return Err(ScenarioError::Unknown {
                name: name_or_path.to_string(),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            origin: name_or_path.to_string(),
            source,
        })?;
        Self::from_toml(&text, name_or_path)
    }

    /// The larger swarms of [`LARGE`], in order of size.
    pub fn large() -> Result<Vec<Self>, ScenarioError> {
        LARGE
            .iter()
            .map(|(name, text)| Self::embedded(name, text))
            .collect()
    }

    /// Every built-in scenario of the paper, in a fixed order.
    pub fn builtins() -> Result<Vec<Self>, ScenarioError> {
        BUILTIN
            .iter()
            .map(|(name, text)| Self::embedded(name, text))
            .collect()
    }

    /// An embedded scenario, named in errors as the file it was copied from.
    fn embedded(name: &str, text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml(text, &format!("scenarios/{name}.toml"))
    }

    /// Parses and validates a scenario; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: origin.to_string(),
            message: one_line(&e),
        })?;
        scenario.validate(origin)?;
        Ok(scenario)
    }

    /// Number of swarm agents.
    pub fn n_agents(&self) -> usize {
        usize::from(self.agents.count)
    }

    /// Number of fixed entities.
    pub fn n_fixed(&self) -> usize {
        self.entities.cells.len()
    }

    /// The fixed entities' cells, in id order.
    pub fn entity_cells(&self) -> impl Iterator<Item = Cell> + '_ {
        self.entities
            .cells
            .iter()
            .map(|c| Cell::new(c[0] as i16, c[1] as i16))
    }

    /// Length of an observation: own (x, y), then (x, y) of every other agent and
    /// every fixed entity, or of the `observe_nearest` nearest ones; then the
    /// `memory` cues.
    pub fn obs_dim(&self) -> usize {
        self.entity_obs_dim() + self.memory_dim()
    }

    /// The observation's part before the memory cues: own (x, y) and the
    /// entities'.
    pub fn entity_obs_dim(&self) -> usize {
        match self.agents.observe_nearest {
            Some(k) => 2 + 2 * usize::from(k),
            None => 2 * (self.n_agents() + self.n_fixed()),
        }
    }

    /// The values the memory cues add to each observation.
    pub fn memory_dim(&self) -> usize {
        self.agents.memory.iter().map(|c| c.dim()).sum()
    }

    /// Length of a cohesion-feature vector: one distance per other entity.
    pub fn feature_dim(&self) -> usize {
        self.n_agents() - 1 + self.n_fixed()
    }

    /// Length of the centralised critic's global state: every agent's (x, y), every
    /// fixed entity's (x, y), and the fraction of the episode elapsed.
    pub fn state_dim(&self) -> usize {
        2 * (self.n_agents() + self.n_fixed()) + 1
    }
}

fn one_line(e: &toml::de::Error) -> String {
    // toml's message spans several lines with a source excerpt; keep its gist and
    // its position on one line.
    let message = e.message().trim().to_string();
    match e.span() {
        Some(span) => format!("{message} (at byte {})", span.start),
        None => message,
    }
}
