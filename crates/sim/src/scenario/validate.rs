//! Checking a parsed scenario: every value the simulator relies on, refused
//! with the field's dotted path and what would be right.

use super::{RewardSpec, Scenario, ScenarioError};

impl Scenario {
    /// Checks every value the simulator relies on.
    pub fn validate(&self, origin: &str) -> Result<(), ScenarioError> {
        let bad = |field: &str, problem: String| ScenarioError::Invalid {
            origin: origin.to_string(),
            field: field.to_string(),
            problem,
        };
        self.check_grid_and_swarm(&bad)?;
        self.check_entities(&bad)?;
        if self.episode.steps == 0 || self.episode.steps > 1_000_000 {
            return Err(bad(
                "episode.steps",
                format!("{}; use 1 to 1000000", self.episode.steps),
            ));
        }
        self.check_reward(&bad)?;
        let (w, h) = (self.grid.width, self.grid.height);
        self.motion
            .validate(w, h)
            .map_err(|(field, problem)| bad(&format!("motion.{field}"), problem))
    }

    /// The grid's size, the swarm's size, `observe_nearest` and `memory`.
    fn check_grid_and_swarm(
        &self,
        bad: &impl Fn(&str, String) -> ScenarioError,
    ) -> Result<(), ScenarioError> {
        let (w, h) = (self.grid.width, self.grid.height);
        if !(2..=1024).contains(&w) {
            return Err(bad("grid.width", format!("{w} cells; use 2 to 1024")));
        }
        if !(2..=1024).contains(&h) {
            return Err(bad("grid.height", format!("{h} cells; use 2 to 1024")));
        }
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
        let memory = &self.agents.memory;
        if let Some(twice) = memory
            .iter()
            .enumerate()
            .find_map(|(i, c)| memory[..i].contains(c).then_some(c))
        {
            return Err(bad(
                "agents.memory",
                format!("`{}` is listed twice; list each cue once", twice.name()),
            ));
        }
        Ok(())
    }

    /// The fixed entities' cells: on the grid, distinct, and room left for the
    /// swarm.
    fn check_entities(
        &self,
        bad: &impl Fn(&str, String) -> ScenarioError,
    ) -> Result<(), ScenarioError> {
        let (w, h) = (self.grid.width, self.grid.height);
        let cells = usize::from(w) * usize::from(h);
        let n = usize::from(self.agents.count);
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
        Ok(())
    }

    /// The reward's parameters: finite, a positive aggregation threshold, and at
    /// least one home for homing.
    fn check_reward(
        &self,
        bad: &impl Fn(&str, String) -> ScenarioError,
    ) -> Result<(), ScenarioError> {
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
                if self.entities.cells.is_empty() {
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
        Ok(())
    }
}
