//! Any text as a scenario file: `Scenario::from_toml` returns a scenario or an
//! error naming the field, never panics; a scenario it accepts must build an
//! environment and step it.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swarm_sim::{Rng, Scenario, VecEnv};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(scenario) = Scenario::from_toml(text, "fuzz.toml") {
        let mut env = VecEnv::new(&scenario, 1);
        env.reset_random(&mut [Rng::new(0)]);
        let actions = vec![1u8; env.n_agents()];
        let _ = env.step(&actions);
    }
});
