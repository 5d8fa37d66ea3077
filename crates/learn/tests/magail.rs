//! MA-GAIL on a small budget: learning from scripted homing demonstrations lifts
//! the true return far above the random swarm's, without ever seeing the reward
//! (and without the behaviour-cloning warm start, so the adversarial part alone).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use swarm_learn::magail::{Magail, MagailConfig};
use swarm_sim::{Cell, Init, RandomPolicy, Scenario, run_episodes, scripted_for};

/// 200 episodes of the scenario's scripted swarm, as cells `[episode][step][agent]`.
fn scripted_demos(scenario: &Scenario) -> Vec<Vec<Vec<Cell>>> {
    run_episodes(
        scenario,
        &mut scripted_for(scenario),
        200,
        1,
        &Init::Random,
        true,
    )
    .unwrap()
    .into_iter()
    .map(|e| e.cells.unwrap())
    .collect()
}

#[test]
fn smoke_run_beats_random_on_homing() {
    let scenario = Scenario::resolve("homing").unwrap();
    let demos = scripted_demos(&scenario);
    let config = MagailConfig {
        episodes: 1_600,
        // From a random policy: the adversarial part alone must learn.
        warm_start_epochs: 0,
        ..MagailConfig::default()
    };
    let mut magail = Magail::new(&scenario, &demos, config, 3).unwrap();
    let mut last = Vec::new();
    while !magail.done() {
        let stats = magail.iterate().unwrap();
        if stats.disc_trained {
            println!(
                "{} episodes: true return {:.1}, disc reward {:.3}, accuracy {:.2}",
                stats.episodes, stats.true_return, stats.disc_reward, stats.disc_accuracy
            );
        }
        last.push(stats.true_return);
    }
    let learned = last.iter().rev().take(5).sum::<f64>() / 5.0;
    let random = run_episodes(&scenario, &mut RandomPolicy, 200, 9, &Init::Random, false).unwrap();
    let random = random
        .iter()
        .map(|e| f64::from(e.episode_return))
        .sum::<f64>()
        / 200.0;
    println!("learned {learned:.1}, random {random:.1}");
    assert!(
        learned > random + 100.0,
        "learned {learned} vs random {random}"
    );
}

/// PS-AIRL, the baseline, on the same small budget also learns homing from the
/// scripted demonstrations (less reliably than MA-GAIL; the bar is lower).
#[test]
fn psairl_smoke_run_beats_random_on_homing() {
    use swarm_learn::psairl::{PsAirl, PsAirlConfig};
    let scenario = Scenario::resolve("homing").unwrap();
    let demos = scripted_demos(&scenario);
    let config = PsAirlConfig {
        base: MagailConfig {
            episodes: 1_600,
            warm_start_epochs: 0,
            ..MagailConfig::default()
        },
    };
    let mut airl = PsAirl::new(&scenario, &demos, config, 3).unwrap();
    let mut last = Vec::new();
    while !airl.done() {
        last.push(airl.iterate().unwrap().true_return);
    }
    let learned = last.iter().rev().take(5).sum::<f64>() / 5.0;
    println!("ps-airl learned {learned:.1}");
    assert!(learned > -244.0 + 50.0, "ps-airl {learned}");
}
