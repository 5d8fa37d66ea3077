//! The experts shipped under `models/experts/`, embedded in the binary so that
//! `eval` and `demos` work from any directory.

use anyhow::Context;
use swarm_learn::model::{ModelCard, PolicyModel};

struct Shipped {
    scenario: &'static str,
    card: &'static str,
    actor: &'static [u8],
}

const SHIPPED: [Shipped; 3] = [
    Shipped {
        scenario: "aggregation",
        card: include_str!("../../../models/experts/aggregation/card.json"),
        actor: include_bytes!("../../../models/experts/aggregation/actor.bpk"),
    },
    Shipped {
        scenario: "homing",
        card: include_str!("../../../models/experts/homing/card.json"),
        actor: include_bytes!("../../../models/experts/homing/actor.bpk"),
    },
    Shipped {
        scenario: "obstacle_avoidance",
        card: include_str!("../../../models/experts/obstacle_avoidance/card.json"),
        actor: include_bytes!("../../../models/experts/obstacle_avoidance/actor.bpk"),
    },
];

/// The shipped expert of `scenario`, and a name for it.
pub fn expert(scenario: &str) -> anyhow::Result<(PolicyModel, String)> {
    let shipped = SHIPPED.iter().find(|s| s.scenario == scenario).with_context(|| {
        format!("no expert is shipped for scenario `{scenario}`: pass one with --expert DIR (train it with `swarmtwin train-expert`)")
    })?;
    let card: ModelCard =
        serde_json::from_str(shipped.card).context("the shipped expert's card")?;
    let model = PolicyModel::from_parts(card, shipped.actor).context("the shipped expert")?;
    Ok((model, format!("models/experts/{scenario}")))
}
