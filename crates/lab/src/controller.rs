//! Who flies a swarm: the one parser of the controller choice that `swarm
//! --controller` and `demos --policy` share, and the controller `sim` runs
//! (its `--policy` offers only the scripted and the random swarm).

use std::path::{Path, PathBuf};

use swarm_learn::eval::NeuralPolicy;
use swarm_learn::model::PolicyModel;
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
    /// A model folder (`reconstruct --out`, `train-expert --out`).
    Model(PathBuf),
}

impl Controller {
    /// `expert`, `scripted`, `random`, or else a model folder's path.
    pub fn parse(text: &str) -> Self {
        match text {
            "expert" => Self::Expert,
            "scripted" => Self::Scripted,
            "random" => Self::Random,
            dir => Self::Model(PathBuf::from(dir)),
        }
    }

    /// The name on the command line.
    pub fn name(&self) -> String {
        match self {
            Self::Expert => "expert".into(),
            Self::Scripted => "scripted".into(),
            Self::Random => "random".into(),
            Self::Model(dir) => dir.display().to_string(),
        }
    }

    /// The network behind the controller, checked against `scenario` (none for
    /// the scripted and random swarms).
    pub fn model(&self, scenario: &Scenario) -> anyhow::Result<Option<PolicyModel>> {
        let model = match self {
            Self::Scripted | Self::Random => return Ok(None),
            Self::Expert => shipped::expert(&scenario.name)?.0,
            Self::Model(dir) => load_model(Path::new(dir))?,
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
            (_, Some(m)) => Box::new(NeuralPolicy::as_carded(m)),
            (other, None) => anyhow::bail!("controller `{}` has no model loaded", other.name()),
        })
    }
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
        for text in ["expert", "scripted", "random", "models/x"] {
            assert_eq!(Controller::parse(text).name(), text);
        }
        assert_eq!(
            Controller::parse("runs/homing"),
            Controller::Model(PathBuf::from("runs/homing"))
        );
    }

    #[test]
    fn scripted_and_random_need_no_model() {
        let scenario = Scenario::resolve("homing").unwrap();
        for c in [Controller::Scripted, Controller::Random] {
            assert!(c.model(&scenario).unwrap().is_none());
            assert!(c.policy(&scenario, None).is_ok());
        }
        assert!(Controller::Expert.policy(&scenario, None).is_err());
        let expert = Controller::Expert.model(&scenario).unwrap();
        assert!(
            Controller::Expert
                .policy(&scenario, expert.as_ref())
                .is_ok()
        );
    }
}
