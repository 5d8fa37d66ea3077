//! Scenarios: every number of the control layer and the motion layer, read from
//! `scenarios/*.toml`, checked once, and refused with an error that names the file,
//! the field and what is wrong.

use serde::{Deserialize, Serialize};

use crate::motion::MotionConfig;

/// The scenarios shipped in `scenarios/`, embedded so every command works from any
/// directory without a checkout.
pub const BUILTIN: [(&str, &str); 3] = [
    (
        "aggregation",
        include_str!("../../../scenarios/aggregation.toml"),
    ),
    ("homing", include_str!("../../../scenarios/homing.toml")),
    (
        "obstacle_avoidance",
        include_str!("../../../scenarios/obstacle_avoidance.toml"),
    ),
];

/// Larger swarms (scale benchmarks): aggregation with 10, 30 and 100 agents on
/// larger grids, fixed entities in proportion to the area, and observations of
/// the 6 nearest entities. Resolvable by name; not part of the paper's set.
pub const LARGE: [(&str, &str); 3] = [
    (
        "aggregation_n10",
        include_str!("../../../scenarios/aggregation_n10.toml"),
    ),
    (
        "aggregation_n30",
        include_str!("../../../scenarios/aggregation_n30.toml"),
    ),
    (
        "aggregation_n100",
        include_str!("../../../scenarios/aggregation_n100.toml"),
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

/// What the fixed entities of a scenario are. The control layer treats them all as
/// observable cells that never block a move; the kind says how the motion layer
/// and the bags show them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EntityKind {
    /// UAVs hovering at fixed cells (aggregation): obstacles in the motion layer.
    ActiveUav,
    /// Home cells on the ground (homing): markers only.
    Home,
    /// Landed, inactive UAVs (obstacle avoidance): on the ground, below flying drones.
    InactiveUav,
}

impl EntityKind {
    /// Whether flying drones must keep their distance from this entity.
    pub fn blocks_flight(self) -> bool {
        matches!(self, EntityKind::ActiveUav)
    }

    /// Height of the entity's body centre, metres, given the hover height.
    pub fn height_m(self, hover_height_m: f64) -> f64 {
        match self {
            EntityKind::ActiveUav => hover_height_m,
            EntityKind::Home | EntityKind::InactiveUav => 0.0,
        }
    }
}

/// The grid of the control layer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Cells along x (`0..width`).
    pub width: u16,
    /// Cells along y (`0..height`).
    pub height: u16,
}

/// The swarm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentSpec {
    /// Number of swarm agents.
    pub count: u16,
    /// Perception range, cells, Chebyshev: entities farther away read (-1, -1).
    pub perception_range: u16,
    /// Observe only the `k` nearest entities (other agents and fixed ones) within
    /// the perception range, nearest first, instead of every entity by id: an
    /// observation of `2 + 2k` numbers whatever the swarm's size, so one policy
    /// shape serves any swarm. Unset: every entity by id (the paper's layout).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observe_nearest: Option<u16>,
}

/// The fixed entities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntitySpec {
    /// What they are.
    pub kind: EntityKind,
    /// Their cells, `[x, y]`, in id order.
    pub cells: Vec<[u16; 2]>,
}

/// Episode settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeSpec {
    /// Control steps per episode.
    pub steps: u32,
}

/// Cohesion-feature settings.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// Sort the other agents' part of each feature vector nearest first (agents are
    /// homogeneous, so their order by id carries no meaning). Off by default, as in
    /// the paper.
    #[serde(default)]
    pub sort_agents: bool,
}

/// The per-agent, per-step reward.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RewardSpec {
    /// `k = 1 + #{other agents within threshold}`; `r = k c` if `k > 1`, else `-c`.
    Aggregation {
        /// Cells (Euclidean); an agent at exactly this distance counts.
        threshold: f32,
        /// Reward scale.
        #[serde(default = "one")]
        c: f32,
    },
    /// `r = c * max over homes h of (-dist(i, h))`.
    Homing {
        /// Reward scale.
        #[serde(default = "one")]
        c: f32,
    },
    /// `-collision_penalty` on an inactive UAV's cell, else `-revisit_penalty` on a
    /// cell the agent already visited this episode (the start cell counts), else 0.
    ObstacleAvoidance {
        /// Penalty for standing on an inactive UAV's cell.
        collision_penalty: f32,
        /// Penalty for standing on an already visited cell.
        revisit_penalty: f32,
    },
}

fn one() -> f32 {
    1.0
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
        if let Some((_, text)) = BUILTIN
            .iter()
            .chain(LARGE.iter())
            .find(|(name, _)| *name == name_or_path)
        {
            return Self::from_toml(text, &format!("scenarios/{name_or_path}.toml"));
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
            .map(|(name, text)| Self::from_toml(text, &format!("scenarios/{name}.toml")))
            .collect()
    }

    /// Every built-in scenario of the paper, in a fixed order.
    pub fn builtins() -> Result<Vec<Self>, ScenarioError> {
        BUILTIN
            .iter()
            .map(|(name, text)| Self::from_toml(text, &format!("scenarios/{name}.toml")))
            .collect()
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

    /// Checks every value the simulator relies on.
    pub fn validate(&self, origin: &str) -> Result<(), ScenarioError> {
        let bad = |field: &str, problem: String| ScenarioError::Invalid {
            origin: origin.to_string(),
            field: field.to_string(),
            problem,
        };
        let (w, h) = (self.grid.width, self.grid.height);
        if !(2..=1024).contains(&w) {
            return Err(bad("grid.width", format!("{w} cells; use 2 to 1024")));
        }
        if !(2..=1024).contains(&h) {
            return Err(bad("grid.height", format!("{h} cells; use 2 to 1024")));
        }
        let cells = usize::from(w) * usize::from(h);
        let n = usize::from(self.agents.count);
        if n == 0 {
            return Err(bad(
                "agents.count",
                "0 agents; a swarm needs at least 1".into(),
            ));
        }
        if n > 4096 {
            return Err(bad("agents.count", format!("{n} agents; at most 4096")));
        }
        if let Some(k) = self.agents.observe_nearest
            && !(1..=256).contains(&k)
        {
            return Err(bad(
                "agents.observe_nearest",
                format!("{k} entities; observe 1 to 256 nearest, or leave it out to observe all"),
            ));
        }
        let fixed = &self.entities.cells;
        for (i, [x, y]) in fixed.iter().enumerate() {
            if *x >= w || *y >= h {
                return Err(bad(
                    &format!("entities.cells[{i}]"),
                    format!("[{x}, {y}] is off the {w} x {h} grid (cells are 0..{w} by 0..{h})"),
                ));
            }
            if let Some(j) = fixed[..i].iter().position(|c| c == &[*x, *y]) {
                return Err(bad(
                    &format!("entities.cells[{i}]"),
                    format!(
                        "[{x}, {y}] repeats entities.cells[{j}]; each entity needs its own cell"
                    ),
                ));
            }
        }
        if n + fixed.len() > cells {
            return Err(bad(
                "agents.count",
                format!(
                    "{n} agents and {} entities do not fit on {cells} cells",
                    fixed.len()
                ),
            ));
        }
        if self.episode.steps == 0 || self.episode.steps > 1_000_000 {
            return Err(bad(
                "episode.steps",
                format!("{}; use 1 to 1000000", self.episode.steps),
            ));
        }
        let finite = |field: &str, v: f32| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(bad(field, format!("{v} is not a finite number")))
            }
        };
        match &self.reward {
            RewardSpec::Aggregation { threshold, c } => {
                finite("reward.threshold", *threshold)?;
                finite("reward.c", *c)?;
                if *threshold <= 0.0 {
                    return Err(bad(
                        "reward.threshold",
                        format!("{threshold}; the aggregation threshold must be > 0 cells"),
                    ));
                }
            }
            RewardSpec::Homing { c } => {
                finite("reward.c", *c)?;
                if fixed.is_empty() {
                    return Err(bad(
                        "entities.cells",
                        "homing needs at least one home cell".into(),
                    ));
                }
            }
            RewardSpec::ObstacleAvoidance {
                collision_penalty,
                revisit_penalty,
            } => {
                finite("reward.collision_penalty", *collision_penalty)?;
                finite("reward.revisit_penalty", *revisit_penalty)?;
            }
        }
        self.motion
            .validate(w, h)
            .map_err(|(field, problem)| bad(&format!("motion.{field}"), problem))
    }

    /// Number of swarm agents.
    pub fn n_agents(&self) -> usize {
        usize::from(self.agents.count)
    }

    /// Number of fixed entities.
    pub fn n_fixed(&self) -> usize {
        self.entities.cells.len()
    }

    /// Length of an observation: own (x, y), then (x, y) of every other agent and
    /// every fixed entity, or of the `observe_nearest` nearest ones.
    pub fn obs_dim(&self) -> usize {
        match self.agents.observe_nearest {
            Some(k) => 2 + 2 * usize::from(k),
            None => 2 * (self.n_agents() + self.n_fixed()),
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_load_with_the_paper_sizes() {
        let all = Scenario::builtins().unwrap();
        let dims: Vec<_> = all.iter().map(|s| (s.name.as_str(), s.obs_dim())).collect();
        assert_eq!(
            dims,
            [
                ("aggregation", 10),
                ("homing", 12),
                ("obstacle_avoidance", 12)
            ]
        );
        for s in &all {
            assert_eq!((s.grid.width, s.grid.height, s.n_agents()), (10, 10, 3));
            assert_eq!(s.episode.steps, 50);
            assert_eq!(s.agents.perception_range, 6);
        }
    }

    #[test]
    fn unknown_name_lists_the_choices() {
        let err = Scenario::resolve("flocking").unwrap_err().to_string();
        assert!(err.contains("unknown scenario `flocking`"), "{err}");
        assert!(err.contains("obstacle_avoidance"), "{err}");
    }

    fn with(edit: impl Fn(&str) -> String) -> String {
        let base = BUILTIN[0].1;
        Scenario::from_toml(&edit(base), "bad.toml")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn off_grid_entity_is_named() {
        let err = with(|s| s.replace("[2, 7]", "[12, 7]"));
        assert!(
            err.starts_with("bad.toml: field `entities.cells[0]`"),
            "{err}"
        );
        assert!(err.contains("off the 10 x 10 grid"), "{err}");
    }

    #[test]
    fn unknown_field_is_named() {
        let err = with(|s| s.replace("steps = 50", "steps = 50\nlength = 3"));
        assert!(err.starts_with("bad.toml:"), "{err}");
        assert!(err.contains("length"), "{err}");
    }

    #[test]
    fn wrong_type_is_named() {
        let err = with(|s| s.replace("count = 3", "count = \"three\""));
        assert!(err.contains("bad.toml"), "{err}");
        assert!(err.contains("invalid type"), "{err}");
    }

    #[test]
    fn negative_threshold_is_refused() {
        let err = with(|s| s.replace("threshold = 1.5", "threshold = -1.0"));
        assert!(err.contains("field `reward.threshold`"), "{err}");
    }

    #[test]
    fn too_many_agents_is_refused() {
        let err = with(|s| s.replace("count = 3", "count = 99"));
        assert!(err.contains("do not fit"), "{err}");
    }

    #[test]
    fn missing_file_is_named() {
        let err = Scenario::resolve("/nonexistent/x.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("/nonexistent/x.toml"), "{err}");
    }
}
