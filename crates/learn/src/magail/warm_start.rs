//! The behaviour-cloning warm start: before adversarial training, the shared
//! actor is cloned ([`crate::bc::fit`]) on every agent's (observation, action)
//! pairs, the actions inferred from the demonstrations' consecutive cells.

use swarm_sim::{Rng, Scenario, Track};

use crate::LearnError;
use crate::mappo::Mappo;

/// Behaviour-clones the generator's shared actor on every agent's inferred
/// (observation, action) pairs for `epochs` epochs.
pub fn warm_start(
    generator: &mut Mappo,
    scenario: &Scenario,
    demos: &[Track],
    epochs: usize,
    seed: u64,
) -> Result<(), LearnError> {
    let (mut obs, mut actions) = (Vec::new(), Vec::new());
    for agent in 0..scenario.n_agents() {
        let (o, a) = crate::bc::pairs(scenario, demos, agent)?;
        obs.extend(o);
        actions.extend(a);
    }
    let config = crate::bc::BcConfig {
        epochs,
        ..crate::bc::BcConfig::default()
    };
    let mut rng = Rng::stream(seed, 0xB0C);
    generator.reshape_actor(|actor| {
        crate::bc::fit(actor, &obs, &actions, &config, &mut rng, &mut |_, _| {}).map(|(a, _)| a)
    })
}
