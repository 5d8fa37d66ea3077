//! Any text as a model card (`card.json`), loaded with a real actor record: the
//! card parses or is refused, its checks against every built-in scenario return
//! a list, and `PolicyModel::from_parts` returns a model or an error (a card that
//! claims other network sizes than the record holds), never panics.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swarm_learn::model::{ModelCard, PolicyModel};
use swarm_sim::Scenario;

static RECORD: &[u8] = include_bytes!("../../models/experts/aggregation/actor.bpk");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(card) = serde_json::from_str::<ModelCard>(text) else {
        return;
    };
    if let Ok(scenarios) = Scenario::builtins() {
        for s in &scenarios {
            let _ = card.mismatches(s);
        }
    }
    if let Ok(model) = PolicyModel::from_parts(card, RECORD) {
        let dim = model.card.observation.dim;
        if dim > 0 && dim <= 4096 {
            let _ = model.logits(&vec![0.0; dim], 1);
        }
    }
});
