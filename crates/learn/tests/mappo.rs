//! PS-MAPPO end to end on small budgets: it learns, it resumes exactly, and its
//! models refuse the wrong scenario.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use swarm_learn::eval::evaluate_greedy;
use swarm_learn::model::{ModelCard, PolicyModel, TrainingCard};
use swarm_learn::{LearnError, Mappo, MappoConfig};
use swarm_sim::{Init, N_ACTIONS, RandomPolicy, Scenario, run_episodes};

fn mean_return(eps: &[swarm_sim::Episode]) -> f64 {
    eps.iter().map(|e| f64::from(e.episode_return)).sum::<f64>() / eps.len() as f64
}

fn train(scenario: &Scenario, updates: usize, seed: u64) -> Mappo {
    let mut mappo = Mappo::new(scenario, MappoConfig::default(), seed).unwrap();
    for _ in 0..updates {
        let rewards = mappo.collect().unwrap().true_rewards.clone();
        mappo.update(&rewards).unwrap();
    }
    mappo
}

fn model_of(mappo: &Mappo, scenario: &Scenario) -> PolicyModel {
    let record = mappo.actor_record().unwrap();
    let card = ModelCard::new(
        "ps-mappo",
        scenario,
        vec![scenario.obs_dim(), 64, 64, N_ACTIONS],
        serde_json::to_value(mappo.config()).unwrap(),
        TrainingCard {
            seed: 0,
            episodes: mappo.episodes(),
            updates: mappo.updates(),
            wall_time_s: 0.0,
            final_return: Some(0.0),
        },
        &record,
    );
    PolicyModel::from_parts(card, &record).unwrap()
}

/// A seeded run of 640 episodes lifts aggregation far above the random swarm
/// (random: about -29; the scripted swarm: about 140).
#[test]
fn smoke_run_beats_random_on_aggregation() {
    let scenario = Scenario::resolve("aggregation").unwrap();
    let mappo = train(&scenario, 20, 5);
    assert_eq!(mappo.episodes(), 640);
    let model = model_of(&mappo, &scenario);
    let learned = mean_return(&evaluate_greedy(&model, &scenario, 100, 77, &Init::Random).unwrap());
    let random = mean_return(
        &run_episodes(&scenario, &mut RandomPolicy, 100, 77, &Init::Random, false).unwrap(),
    );
    println!("learned {learned:.2}, random {random:.2}");
    assert!(
        learned > random + 60.0,
        "learned {learned} vs random {random}"
    );
}

/// Checkpoint after 2 updates, resume, 2 more: the same network as 4 straight.
#[test]
fn resume_reaches_the_same_model() {
    let scenario = Scenario::resolve("homing").unwrap();
    let straight = train(&scenario, 4, 9);
    let mut first = train(&scenario, 2, 9);
    let checkpoint = first.checkpoint().unwrap();
    first.collect().unwrap(); // work after the checkpoint is lost with the crash
    let mut resumed = Mappo::resume(&scenario, &checkpoint).unwrap();
    for _ in 0..2 {
        let rewards = resumed.collect().unwrap().true_rewards.clone();
        resumed.update(&rewards).unwrap();
    }
    assert_eq!(resumed.episodes(), straight.episodes());
    // Records carry random parameter ids, so compare what the networks compute.
    let probe: Vec<f32> = (0..12 * 64).map(|i| (i % 10) as f32 / 9.0).collect();
    let logits = |m: &Mappo| model_of(m, &scenario).logits(&probe, 64).unwrap();
    assert!(
        logits(&resumed) == logits(&straight),
        "resumed actor differs"
    );
    // And the next rollout (critic values included) is the same too.
    let values = |m: &mut Mappo| m.collect().unwrap().values.clone();
    let mut straight = straight;
    assert!(
        values(&mut resumed) == values(&mut straight),
        "resumed critic differs"
    );
}

#[test]
fn models_round_trip_and_refuse_the_wrong_scenario() {
    let homing = Scenario::resolve("homing").unwrap();
    let aggregation = Scenario::resolve("aggregation").unwrap();
    let mappo = train(&homing, 1, 3);
    let model = model_of(&mappo, &homing);
    // Through bytes and back: the same actions.
    let record = mappo.actor_record().unwrap();
    let again = PolicyModel::from_parts(model.card.clone(), &record).unwrap();
    let obs = vec![0.5f32; 12 * 4];
    assert_eq!(
        model.logits(&obs, 4).unwrap(),
        again.logits(&obs, 4).unwrap()
    );
    model.check(&homing).unwrap();

    let err = model.check(&aggregation).unwrap_err();
    assert!(matches!(err, LearnError::CardMismatch { .. }));
    let text = err.to_string();
    assert!(text.contains("trained on scenario `homing`"), "{text}");
    assert!(
        text.contains("observations of 12 values, the scenario gives 10"),
        "{text}"
    );

    // A changed scenario definition under the same name is caught too.
    let mut moved = homing.clone();
    moved.entities.cells[0] = [1, 1];
    let text = model.check(&moved).unwrap_err().to_string();
    assert!(text.contains("definition changed"), "{text}");

    // A corrupted record is refused by its hash.
    let mut bad = record.clone();
    let last = bad.len() - 1;
    bad[last] ^= 0xFF;
    let text = PolicyModel::from_parts(model.card.clone(), &bad)
        .unwrap_err()
        .to_string();
    assert!(text.contains("hash"), "{text}");
}

#[test]
fn bad_config_and_rewards_are_refused() {
    let scenario = Scenario::resolve("homing").unwrap();
    let config = MappoConfig {
        gamma: 1.5,
        ..MappoConfig::default()
    };
    let err = Mappo::new(&scenario, config, 0).err().unwrap().to_string();
    assert!(err.contains("gamma"), "{err}");
    let mut mappo = Mappo::new(
        &scenario,
        MappoConfig {
            n_envs: 2,
            ..MappoConfig::default()
        },
        0,
    )
    .unwrap();
    let n = mappo.collect().unwrap().true_rewards.len();
    assert!(mappo.update(&vec![0.0; n - 1]).is_err());
    let mut nan = vec![0.0; n];
    nan[3] = f32::NAN;
    assert!(mappo.update(&nan).unwrap_err().to_string().contains("NaN"));
}
