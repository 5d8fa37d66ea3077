//! A zoo of black-box swarm controllers that keep state between steps: hidden
//! swarms for a reconstruction to imitate, each written for its scenario's goal.
//!
//! Each member remembers something per environment or per agent (a phase, a
//! clock, a heading, a claimed home, the cells it stood on) and forgets it when
//! an episode starts. Like the scripted controllers they see the whole state;
//! environment `e` draws randomness only from `rngs[e]`, so every member is
//! deterministic given the random streams, whatever runs beside it.
//!
//! `scripted` names the scenario's scripted controller ([`crate::scripted_for`]),
//! a member of every goal.
//!
//! ```
//! use swarm_sim::{Init, Scenario, run_episodes, zoo};
//!
//! let scenario = Scenario::resolve("homing").unwrap();
//! assert!(zoo::names_for(&scenario).contains(&"convoy"));
//! let mut convoy = zoo::by_name("convoy", &scenario).unwrap();
//! let episodes = run_episodes(&scenario, &mut convoy, 4, 7, &Init::Random, false).unwrap();
//! assert_eq!(episodes.len(), 4);
//! assert!(zoo::by_name("sweeper", &scenario).is_none());
//! ```

mod convoy;
mod memory;
mod moves;
mod patrol;
mod persistent;
mod sweeper;
#[cfg(test)]
mod tests;
mod timer;
mod wanderer;

pub use convoy::Convoy;
pub use patrol::{PATIENCE, Patrol};
pub use persistent::{GIVE_WAY, Persistent};
pub use sweeper::Sweeper;
pub use timer::{Timer, gather_at};
pub use wanderer::{RECALL, Wanderer};

use crate::policy::Policy;
use crate::scenario::{RewardSpec, Scenario};
use crate::scripted::scripted_for;

/// What a scenario's reward asks of the swarm; each member serves one or more.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Goal {
    /// Gather into one cluster.
    Aggregation,
    /// Reach a home cell and stay.
    Homing,
    /// Explore new cells, never onto an inactive UAV.
    ObstacleAvoidance,
}

impl Goal {
    /// The goal of `scenario`'s reward.
    pub fn of(scenario: &Scenario) -> Self {
        match scenario.reward {
            RewardSpec::Aggregation { .. } => Self::Aggregation,
            RewardSpec::Homing { .. } => Self::Homing,
            RewardSpec::ObstacleAvoidance { .. } => Self::ObstacleAvoidance,
        }
    }

    /// The reward kind's name, as scenario files write it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Aggregation => "aggregation",
            Self::Homing => "homing",
            Self::ObstacleAvoidance => "obstacle_avoidance",
        }
    }
}

/// One controller of the zoo.
#[derive(Debug, Clone, Copy)]
pub struct Member {
    /// Its name on the command line.
    pub name: &'static str,
    /// The goals it is written for.
    pub goals: &'static [Goal],
    /// What it does and what it remembers, in a line.
    pub about: &'static str,
}

const ALL: &[Goal] = &[Goal::Aggregation, Goal::Homing, Goal::ObstacleAvoidance];

/// Every member, `scripted` first.
pub const MEMBERS: &[Member] = &[
    Member {
        name: "scripted",
        goals: ALL,
        about: "the scenario's scripted reference controller",
    },
    Member {
        name: "patrol",
        goals: &[Goal::Aggregation],
        about: "agent 0 patrols a rectangle, the others hold formation slots behind and beside it",
    },
    Member {
        name: "timer",
        goals: &[Goal::Aggregation],
        about: "persistent random scouting for a fifth of the episode, then a block beside the central agent",
    },
    Member {
        name: "convoy",
        goals: &[Goal::Homing],
        about: "the agent nearest home leads, each other follows the cell its predecessor left, then peels off to a free home",
    },
    Member {
        name: "persistent",
        goals: &[Goal::Homing],
        about: "homes given at the start, reached in two straight legs; blocked twice, an agent switches legs",
    },
    Member {
        name: "sweeper",
        goals: &[Goal::ObstacleAvoidance],
        about: "boustrophedon lanes, rows for even agents and columns for odd ones, shifting a lane early at obstacles",
    },
    Member {
        name: "wanderer",
        goals: &[Goal::ObstacleAvoidance],
        about: "keeps a heading for 2 to 5 steps, never turns back, avoids its last 16 cells",
    },
];

/// The member called `name`, if there is one.
pub fn member(name: &str) -> Option<&'static Member> {
    MEMBERS.iter().find(|m| m.name == name)
}

/// The names of the members written for `scenario`'s goal, `scripted` first.
pub fn names_for(scenario: &Scenario) -> Vec<&'static str> {
    let goal = Goal::of(scenario);
    MEMBERS
        .iter()
        .filter(|m| m.goals.contains(&goal))
        .map(|m| m.name)
        .collect()
}

/// The member called `name` as a fresh policy for `scenario`; `None` for an
/// unknown name or a member written for another goal.
pub fn by_name(name: &str, scenario: &Scenario) -> Option<Box<dyn Policy + Send>> {
    let m = member(name)?;
    if !m.goals.contains(&Goal::of(scenario)) {
        return None;
    }
    Some(match m.name {
        "patrol" => Box::new(Patrol::default()),
        "timer" => Box::new(Timer::default()),
        "convoy" => Box::new(Convoy::default()),
        "persistent" => Box::new(Persistent::default()),
        "sweeper" => Box::new(Sweeper::default()),
        "wanderer" => Box::new(Wanderer::default()),
        "scripted" => scripted_for(scenario),
        _ => return None,
    })
}
