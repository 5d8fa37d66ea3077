//! Who flies a swarm: the one parser of the controller choice that `swarm
//! --controller`, `demos --policy` and `sim --policy` share, and the controller
//! as a control-layer policy.
//!
//! A name wins over a folder of the same name: `patrol` is the zoo's member,
//! `./patrol` the model folder.

use std::path::{Path, PathBuf};

use anyhow::bail;
use swarm_learn::eval::NeuralPolicy;
use swarm_learn::model::PolicyModel;
use swarm_sim::zoo::{self, Goal};
use swarm_sim::{Policy, RandomPolicy, Scenario, scripted_for};

use crate::model_io::load_model;
use crate::shipped;

/// A swarm's controller.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Controller {
    /// The shipped expert of the scenario.
    Expert,
    /// The hand-written reference controller of the scenario.
    Scripted,
    /// Uniformly random actions.
    Random,
    /// A member of the zoo of stateful controllers ([`swarm_sim::zoo`]), by name.
    Zoo(String),
    /// A model folder (`reconstruct --out`, `train-expert --out`).
    Model(PathBuf),
}

impl Controller {
    /// `expert`, `scripted`, `random`, a zoo member's name, or else a model
    /// folder's path.
    pub fn parse(text: &str) -> Self {
        match text {
            "expert" => Self::Expert,
            "scripted" => Self::Scripted,
            "random" => Self::Random,
            name if zoo::member(name).is_some() => Self::Zoo(name.to_owned()),
            dir => Self::Model(PathBuf::from(dir)),
        }
    }

    /// The name on the command line.
    pub fn name(&self) -> String {
        match self {
            Self::Expert => "expert".into(),
            Self::Scripted => "scripted".into(),
            Self::Random => "random".into(),
            Self::Zoo(name) => name.clone(),
            Self::Model(dir) => dir.display().to_string(),
        }
    }

    /// Every controller name `scenario` takes, `expert` first.
    pub fn names_for(scenario: &Scenario) -> Vec<&'static str> {
        let mut names = vec!["expert", "random"];
        names.extend(zoo::names_for(scenario));
        names
    }

    /// The network behind the controller, checked against `scenario` (none for
    /// the scripted, random and zoo swarms); an error for a zoo member written
    /// for another goal and for a word that names neither a controller nor a
    /// folder.
    pub fn model(&self, scenario: &Scenario) -> anyhow::Result<Option<PolicyModel>> {
        let model = match self {
            Self::Scripted | Self::Random => return Ok(None),
            Self::Zoo(name) => {
                zoo_member(name, scenario)?;
                return Ok(None);
            }
            Self::Expert => shipped::expert(&scenario.name)?.0,
            Self::Model(dir) => {
                if !dir.exists() && is_bare_word(dir) {
                    bail!(
                        "`{}` is neither a controller for scenario {} nor a model folder: choose {}, or the path of a model folder",
                        dir.display(),
                        scenario.name,
                        Self::names_for(scenario).join(", ")
                    );
                }
                load_model(Path::new(dir))?
            }
        };
        model.check(scenario)?;
        Ok(Some(model))
    }

    /// The controller as a control-layer policy; `model` is what
    /// [`Controller::model`] loaded.
    pub fn policy<'a>(
        &self,
        scenario: &Scenario,
        model: Option<&'a PolicyModel>,
    ) -> anyhow::Result<Box<dyn Policy + 'a>> {
        Ok(match (self, model) {
            (Self::Scripted, _) => scripted_for(scenario),
            (Self::Random, _) => Box::new(RandomPolicy),
            (Self::Zoo(name), _) => zoo_member(name, scenario)?,
            (_, Some(m)) => Box::new(NeuralPolicy::as_carded(m)),
            (other, None) => anyhow::bail!("controller `{}` has no model loaded", other.name()),
        })
    }
}

/// Whether `path` is one plain word (no folder part, nothing to say it is a path).
fn is_bare_word(path: &Path) -> bool {
    let text = path.to_string_lossy();
    !text.is_empty() && !text.contains(['/', '\\', '.'])
}

/// The zoo's member `name` for `scenario`, or why it does not fly there.
fn zoo_member(name: &str, scenario: &Scenario) -> anyhow::Result<Box<dyn Policy + Send>> {
    if let Some(policy) = zoo::by_name(name, scenario) {
        return Ok(policy);
    }
    let written_for = zoo::member(name)
        .map(|m| {
            m.goals
                .iter()
                .map(|g| g.name())
                .collect::<Vec<_>>()
                .join(", ")
        })
        .unwrap_or_else(|| "no scenario".into());
    bail!(
        "controller `{name}` is written for {written_for}, and scenario {} rewards {}: choose {}, or a model folder (`./{name}` for a folder of that name)",
        scenario.name,
        Goal::of(scenario).name(),
        Controller::names_for(scenario).join(", ")
    )
}

impl std::str::FromStr for Controller {
    type Err = std::convert::Infallible;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        Ok(Self::parse(text))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for text in [
            "expert", "scripted", "random", "patrol", "models/x", "./patrol",
        ] {
            assert_eq!(Controller::parse(text).name(), text);
        }
        assert_eq!(
            Controller::parse("runs/homing"),
            Controller::Model(PathBuf::from("runs/homing"))
        );
        assert_eq!(
            Controller::parse("sweeper"),
            Controller::Zoo("sweeper".into())
        );
        assert_eq!(
            Controller::parse("./sweeper"),
            Controller::Model(PathBuf::from("./sweeper"))
        );
    }

    #[test]
    fn scripted_random_and_zoo_need_no_model() {
        let scenario = Scenario::resolve("homing").unwrap();
        let mut choices = vec![Controller::Scripted, Controller::Random];
        choices.extend(
            zoo::names_for(&scenario)
                .iter()
                .map(|n| Controller::parse(n)),
        );
        for c in choices {
            assert!(c.model(&scenario).unwrap().is_none(), "{c:?}");
            assert!(c.policy(&scenario, None).is_ok(), "{c:?}");
        }
        assert!(Controller::Expert.policy(&scenario, None).is_err());
        let expert = Controller::Expert.model(&scenario).unwrap();
        assert!(
            Controller::Expert
                .policy(&scenario, expert.as_ref())
                .is_ok()
        );
    }

    #[test]
    fn every_scenario_takes_scripted_and_its_zoo() {
        for name in ["aggregation", "homing", "obstacle_avoidance"] {
            let scenario = Scenario::resolve(name).unwrap();
            let names = Controller::names_for(&scenario);
            assert!(names.contains(&"scripted") && names.len() >= 5, "{names:?}");
            for n in names.iter().filter(|n| **n != "expert") {
                let c = Controller::parse(n);
                assert!(!matches!(c, Controller::Model(_)), "{n}");
                assert!(c.policy(&scenario, None).is_ok(), "{name} {n}");
            }
        }
    }

    #[test]
    fn a_wrong_or_unknown_name_lists_the_valid_ones() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let valid = Controller::names_for(&scenario);
        for (text, says) in [
            ("sweeper", "written for obstacle_avoidance"),
            ("patrolz", "neither a controller"),
        ] {
            let c = Controller::parse(text);
            let err = c.model(&scenario).unwrap_err().to_string();
            assert!(err.contains(says), "{err}");
            for name in &valid {
                assert!(err.contains(name), "{name} missing from: {err}");
            }
            assert!(c.policy(&scenario, None).is_err());
        }
        // A path keeps the folder's own error.
        let err = Controller::parse("runs/none").model(&scenario).unwrap_err();
        assert!(err.to_string().contains("does not exist"), "{err}");
    }
}
