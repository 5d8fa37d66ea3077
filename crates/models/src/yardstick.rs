//! The yardsticks a swarm's true return is normalised against: the random swarm
//! is 0, and 1 is an expert that fits the scenario or, where none does, the
//! recorded (observed) swarm itself on the same starts. Pure: no episode is
//! flown here.

use anyhow::Context as _;
use serde::{Deserialize, Serialize};
use swarm_learn::eval::normalized;
use swarm_learn::model::PolicyModel;
use swarm_sim::stats::mean;
use swarm_sim::tracks::track_return;
use swarm_sim::{Scenario, Track};

use crate::shipped;

/// What 1 on the normalised scale stands for (0 is the random swarm).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Yardstick {
    /// An expert that fits the scenario (the shipped one, or `--expert`).
    #[default]
    Expert,
    /// The recorded (observed) swarm on the same starts.
    Observed,
}

impl Yardstick {
    /// `expert` or `observed`, as the reports say it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Expert => "expert",
            Self::Observed => "observed",
        }
    }

    /// The expert where one fits (its mean return is known), else the observed
    /// swarm.
    pub fn choose(expert_mean: Option<f64>) -> Self {
        if expert_mean.is_some() {
            Self::Expert
        } else {
            Self::Observed
        }
    }
}

impl std::fmt::Display for Yardstick {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One mean return normalised against both yardsticks, and which of them the
/// report leads with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalized {
    /// The yardstick [`Normalized::chosen`] is measured against.
    pub yardstick: Yardstick,
    /// `(value - random) / (expert - random)`; `None` without a fitting expert
    /// or where expert and random score the same.
    pub expert: Option<f64>,
    /// `(value - random) / (observed - random)`; `None` without an observed
    /// swarm or where it and random score the same.
    pub observed: Option<f64>,
}

impl Normalized {
    /// `value` on both scales that start at `random`; the yardstick is the expert
    /// where `expert` is known, else the observed swarm.
    pub fn of(value: f64, random: f64, expert: Option<f64>, observed: Option<f64>) -> Self {
        Self {
            yardstick: Yardstick::choose(expert),
            expert: expert.and_then(|e| normalized(value, random, e)),
            observed: observed.and_then(|o| normalized(value, random, o)),
        }
    }

    /// The score against the yardstick.
    pub fn chosen(&self) -> Option<f64> {
        match self.yardstick {
            Yardstick::Expert => self.expert,
            Yardstick::Observed => self.observed,
        }
    }
}

/// The shipped expert named after `scenario` if it fits it (a scenario file may
/// carry a shipped scenario's name and describe another world): the model and
/// its name, or why none fits.
pub fn fitting_expert(scenario: &Scenario) -> Result<(PolicyModel, String), String> {
    let Ok((expert, name)) = shipped::expert(&scenario.name) else {
        return Err(format!("none is shipped for `{}`", scenario.name));
    };
    match expert.card.mismatches(scenario) {
        m if m.is_empty() => Ok((expert, name)),
        m => Err(format!("{name} does not fit it: {}", m.join("; "))),
    }
}

/// The true return of every demonstration that has a start, in order: the
/// demonstrations `Init::Dataset` takes its starts from.
pub fn demonstration_returns(scenario: &Scenario, demos: &[Track]) -> anyhow::Result<Vec<f64>> {
    demos
        .iter()
        .filter(|d| !d.is_empty())
        .enumerate()
        .map(|(k, d)| {
            track_return(scenario, d)
                .with_context(|| format!("scoring demonstration {k} in scenario {}", scenario.name))
        })
        .collect()
}

/// The observed swarm's mean return on the starts of episodes `0..episodes`
/// flown from dataset starts: episode `k` starts from demonstration
/// `k % returns.len()` (as `swarm_sim::run_episodes` takes them), so its
/// observed return is that demonstration's. `None` for no demonstrations.
pub fn observed_on_starts(returns: &[f64], episodes: usize) -> Option<f64> {
    if returns.is_empty() || episodes == 0 {
        return None;
    }
    let per_episode: Vec<f64> = (0..episodes).map(|k| returns[k % returns.len()]).collect();
    Some(mean(&per_episode))
}

/// The observed swarm's mean return over its own starts: every demonstration
/// once. `None` for none.
pub fn observed_over_all(returns: &[f64]) -> Option<f64> {
    (!returns.is_empty()).then(|| mean(returns))
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_sim::{Init, RandomPolicy, run_episodes};

    #[test]
    fn the_expert_is_the_yardstick_where_one_fits_else_the_observed_swarm() {
        let with = Normalized::of(40.0, -20.0, Some(100.0), Some(80.0));
        assert_eq!(with.yardstick, Yardstick::Expert);
        assert_eq!(with.chosen(), Some(0.5));
        assert_eq!(with.observed, Some(0.6));
        let without = Normalized::of(40.0, -20.0, None, Some(80.0));
        assert_eq!(without.yardstick, Yardstick::Observed);
        assert_eq!((without.chosen(), without.expert), (Some(0.6), None));
        // The observed swarm scores 1 against itself, the random swarm 0.
        assert_eq!(
            Normalized::of(80.0, -20.0, None, Some(80.0)).chosen(),
            Some(1.0)
        );
        assert_eq!(
            Normalized::of(-20.0, -20.0, None, Some(80.0)).chosen(),
            Some(0.0)
        );
        // A yardstick that scores as the random swarm gives no scale.
        assert_eq!(Normalized::of(1.0, 3.0, None, Some(3.0)).chosen(), None);
        assert_eq!(
            serde_json::to_string(&[Yardstick::Expert, Yardstick::Observed]).unwrap(),
            r#"["expert","observed"]"#
        );
    }

    #[test]
    fn episode_k_is_measured_against_the_demonstration_it_starts_from() {
        // Five episodes from three starts: 0, 1, 2, 0, 1.
        let returns = [1.0, 2.0, 6.0];
        assert_eq!(observed_on_starts(&returns, 5), Some(12.0 / 5.0));
        assert_eq!(observed_on_starts(&returns, 3), Some(3.0));
        assert_eq!(observed_over_all(&returns), Some(3.0));
        assert_eq!(observed_on_starts(&[], 5), None);
        assert_eq!(observed_over_all(&[]), None);
    }

    /// The demonstrations' returns are their episodes' true returns, an empty
    /// one skipped as `Init::Dataset` skips it.
    #[test]
    fn demonstration_returns_are_the_flown_returns() {
        let scenario = Scenario::resolve("homing").unwrap();
        let eps = run_episodes(&scenario, &mut RandomPolicy, 3, 5, &Init::Random, true).unwrap();
        let mut demos: Vec<Track> = eps.iter().filter_map(|e| e.cells.clone()).collect();
        demos.insert(1, Vec::new());
        let returns = demonstration_returns(&scenario, &demos).unwrap();
        assert_eq!(returns.len(), 3);
        for (r, e) in returns.iter().zip(&eps) {
            assert!((r - f64::from(e.episode_return)).abs() < 1e-4, "{r} {e:?}");
        }
    }

    /// A scenario file named `aggregation` on another grid is not the world the
    /// shipped expert learned: it does not fit, and the reason names the grid.
    #[test]
    fn the_shipped_expert_fits_only_its_own_world() {
        let builtin = Scenario::resolve("aggregation").unwrap();
        assert!(fitting_expert(&builtin).is_ok());
        let text = swarm_sim::scenario::BUILTIN
            .iter()
            .find(|(n, _)| *n == "aggregation")
            .unwrap()
            .1
            .replace("width = 10", "width = 12");
        let other = Scenario::from_toml(&text, "my_aggregation.toml").unwrap();
        assert_eq!(other.name, "aggregation");
        let why = fitting_expert(&other).unwrap_err();
        assert!(why.contains("grid"), "{why}");
        let mut unshipped = builtin.clone();
        unshipped.name = "my_swarm".into();
        assert_eq!(
            fitting_expert(&unshipped).unwrap_err(),
            "none is shipped for `my_swarm`"
        );
    }
}
