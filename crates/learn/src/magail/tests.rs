//! MA-GAIL's unit tests: the schedule, the loss and reward signs, the
//! discriminator inputs, grouped against separate discriminators, demonstration
//! sharing, and the heads' blocks with the rewards scored on their threads.

use burn::optim::{AdamConfig, GradientsParams};

use super::discriminators::draw_batches;
use super::*;
use crate::backend::inference_device;
use crate::mappo::{MappoConfig, Rollout};
use crate::tensors::{scalar, values, vector};
use swarm_sim::Cell;

/// `count` episodes of the random swarm in `scenario` from `seed`, as
/// demonstrations `[episode][step][agent]`.
fn random_demos(scenario: &Scenario, count: usize, seed: u64) -> Vec<Vec<Vec<Cell>>> {
    swarm_sim::run_episodes(
        scenario,
        &mut swarm_sim::RandomPolicy,
        count,
        seed,
        &swarm_sim::Init::Random,
        true,
    )
    .unwrap()
    .into_iter()
    .filter_map(|e| e.cells)
    .collect()
}

#[test]
fn the_schedule_is_the_papers() {
    let c = MagailConfig::default();
    let due: Vec<u64> = (1..=3000)
        .filter(|&e| c.disc_update_due(e - 1, e))
        .collect();
    let mut want: Vec<u64> = (1..=20).map(|k| 50 * k).collect();
    want.extend([1500, 2000, 2500, 3000]);
    assert_eq!(due, want);
    // Batched episodes: a window that contains a scheduled episode is due.
    assert!(c.disc_update_due(32, 64));
    assert!(!c.disc_update_due(1000, 1400));
    assert!(c.disc_update_due(1480, 1512));
}

#[test]
fn the_loss_and_the_reward_have_the_right_sign() {
    let device = inference_device();
    // A discriminator sure of both (expert logit +5, learner -5) has low loss.
    let good = scalar(discriminator_loss(
        vector(vec![5.0], &device),
        vector(vec![-5.0], &device),
    ))
    .unwrap();
    let bad = scalar(discriminator_loss(
        vector(vec![-5.0], &device),
        vector(vec![5.0], &device),
    ))
    .unwrap();
    assert!(good < 0.02 && bad > 9.9, "{good} {bad}");
    // softplus(0) = ln 2 on each side.
    let even = scalar(discriminator_loss(
        vector(vec![0.0], &device),
        vector(vec![0.0], &device),
    ))
    .unwrap();
    assert!((even - 2.0 * 2f32.ln()).abs() < 1e-6);
    // The reward is the logit: positive where D believes "expert".
    for logit in [-3.0f64, 0.0, 2.5] {
        let d = 1.0 / (1.0 + (-logit).exp());
        assert!((gail_reward(d) - logit).abs() < 1e-9);
    }
}

#[test]
fn rollout_inputs_pair_each_step_with_the_one_before() {
    // Two steps, one lane, one value per step.
    let r = Rollout {
        steps: 2,
        lanes: 1,
        obs: vec![10.0, 11.0],
        final_obs: vec![12.0],
        features: vec![1.0, 2.0],
        initial_features: vec![0.0],
        ..Rollout::default()
    };
    let f = DiscInputs::Features;
    let o = DiscInputs::Observations;
    let m = DiscInputs::FeaturesAndMemory;
    assert_eq!(rollout_inputs(&r, false, f, 0), [1.0, 2.0]);
    assert_eq!(rollout_inputs(&r, true, f, 0), [0.0, 1.0, 1.0, 2.0]);
    // Observations are recorded before each step: after step t is t + 1's.
    assert_eq!(rollout_inputs(&r, false, o, 0), [11.0, 12.0]);
    assert_eq!(rollout_inputs(&r, true, o, 0), [10.0, 11.0, 11.0, 12.0]);
    // With the whole (one-value) observation as the memory cue: each step's
    // features, then the cue after it.
    assert_eq!(rollout_inputs(&r, false, m, 1), [1.0, 11.0, 2.0, 12.0]);
    assert_eq!(
        rollout_inputs(&r, true, m, 1),
        [0.0, 10.0, 1.0, 11.0, 1.0, 11.0, 2.0, 12.0]
    );
    // Without cues it is the features alone.
    assert_eq!(rollout_inputs(&r, true, m, 0), [0.0, 1.0, 1.0, 2.0]);
}

/// The grouped discriminators against `n` separate networks, each trained
/// alone with its own Adam on the same mini-batches: the same logits.
#[test]
fn grouped_discriminators_train_as_separate_ones() {
    let scenario = Scenario::resolve("aggregation").unwrap();
    let demos = random_demos(&scenario, 4, 3);
    let config = MagailConfig {
        first_update: 1,
        early_every: 1,
        disc_steps: 12,
        disc_batch: 64,
        disc_hidden: 32,
        warm_start_epochs: 0,
        select_every: 0,
        mappo: MappoConfig {
            n_envs: 2,
            ..MappoConfig::default()
        },
        ..MagailConfig::default()
    };
    let mut run = Magail::new(&scenario, &demos, config.clone(), 5).unwrap();
    let device = training_device();
    let mut heads: Vec<crate::nets::Mlp> = (0..3)
        .map(|k| run.discriminators.head(k).unwrap())
        .collect();
    let mut rng = run.rng.clone();
    let stats = run.iterate().unwrap();
    assert!(stats.disc_trained);
    // The rows the training saw: the first rollout's, and every expert's.
    let fd = run.input_dim;
    let pools: Vec<(usize, usize)> = (0..3)
        .map(|k| (run.expert[k].len() / fd, run.learner[k].len() / fd))
        .collect();
    let batches = draw_batches(&mut rng, &pools, config.disc_steps, config.disc_batch / 2);
    train_alone(&mut heads, &run, &batches, &config);
    // Score the learner's rows with both.
    let mut worst = 0.0f32;
    for (k, head) in heads.iter().enumerate() {
        let rows = run.learner[k].clone();
        let n = rows.len() / fd;
        let want =
            values(head.forward(crate::tensors::matrix(rows.clone(), n, fd, &device))).unwrap();
        let got = values(
            run.discriminators
                .head(k)
                .unwrap()
                .forward(crate::tensors::matrix(rows, n, fd, &device)),
        )
        .unwrap();
        for (a, b) in got.iter().zip(&want) {
            worst = worst.max((a - b).abs() / (1.0 + b.abs()));
        }
    }
    // Training moved the heads (the comparison is not of untrained nets).
    let first_row = |d: &Discriminators| {
        let row = crate::tensors::matrix(run.learner[0][..fd].to_vec(), 1, fd, &device);
        values(d.head(0).unwrap().forward(row)).unwrap()
    };
    let untrained = Magail::new(&scenario, &demos, config, 5).unwrap();
    let (before, after) = (
        first_row(&untrained.discriminators),
        first_row(&run.discriminators),
    );
    assert!((before[0] - after[0]).abs() > 1e-3, "{before:?} {after:?}");
    assert!(
        worst < 1e-5,
        "grouped and separate discriminators differ by {worst}"
    );
}

#[test]
fn sharing_feeds_every_discriminator_all_experts() {
    let scenario = Scenario::resolve("homing").unwrap();
    let demo: Vec<Vec<Cell>> = (0..=50)
        .map(|t| vec![Cell::new(0, t % 10), Cell::new(5, 5), Cell::new(9, 0)])
        .collect();
    let demos = vec![demo];
    // Pairs (f_t, f_{t+1}) by default: 50 steps of two feature vectors.
    let per_agent = expert_features(&scenario, &demos, true).unwrap();
    assert_eq!(per_agent[0].len(), 50 * 2 * scenario.feature_dim());
    let singles = expert_features(&scenario, &demos, false).unwrap();
    assert_eq!(singles[0].len(), 50 * scenario.feature_dim());
    // The second half of a pair is the single row of the same step.
    let fd = scenario.feature_dim();
    assert_eq!(per_agent[1][fd..2 * fd], singles[1][..fd]);
    assert_eq!(per_agent[1][2 * fd + fd..4 * fd], singles[1][fd..2 * fd]);
    // ...and its first half the row of the step before.
    assert_eq!(per_agent[1][2 * fd..3 * fd], singles[1][..fd]);
    let mut config = MagailConfig {
        mappo: MappoConfig {
            n_envs: 2,
            ..MappoConfig::default()
        },
        ..MagailConfig::default()
    };
    let shared = Magail::new(&scenario, &demos, config.clone(), 0).unwrap();
    for k in 0..3 {
        assert_eq!(shared.expert_pool(k), per_agent.concat().as_slice());
    }
    config.share_demonstrations = false;
    let apart = Magail::new(&scenario, &demos, config, 0).unwrap();
    for (k, rows) in per_agent.iter().enumerate() {
        assert_eq!(apart.expert_pool(k), rows.as_slice());
    }
}

/// Trains each of `heads` alone, with its own Adam, on the mini-batches
/// `batches` of `run`'s expert and learner rows that its grouped head saw.
fn train_alone(
    heads: &mut [crate::nets::Mlp],
    run: &Magail,
    batches: &[(Vec<u32>, Vec<u32>)],
    config: &MagailConfig,
) {
    let device = training_device();
    let (fd, half) = (run.input_dim, config.disc_batch / 2);
    for (k, head) in heads.iter_mut().enumerate() {
        let mut optim = AdamConfig::new().init();
        for step in 0..config.disc_steps {
            let (mut e_rows, mut l_rows) = (Vec::new(), Vec::new());
            for i in step * half..(step + 1) * half {
                let (e, l) = (batches[k].0[i] as usize, batches[k].1[i] as usize);
                e_rows.extend_from_slice(&run.expert[k][e * fd..(e + 1) * fd]);
                l_rows.extend_from_slice(&run.learner[k][l * fd..(l + 1) * fd]);
            }
            let e = head
                .forward(crate::tensors::matrix(e_rows, half, fd, &device))
                .squeeze_dim::<1>(1);
            let l = head
                .forward(crate::tensors::matrix(l_rows, half, fd, &device))
                .squeeze_dim::<1>(1);
            let grads = GradientsParams::from_grads(discriminator_loss(e, l).backward(), &*head);
            *head = optim.step(config.disc_lr, head.clone(), grads);
        }
    }
}

#[test]
fn heads_are_split_into_blocks_that_share_two_cores_evenly() {
    let sizes = |heads: usize| -> Vec<usize> {
        let d = Discriminators::new(heads, &[2, 4, 1], &mut Rng::new(1), &training_device());
        assert_eq!(d.heads(), heads);
        d.blocks.iter().map(|b| b.net.groups()).collect()
    };
    assert_eq!(sizes(1), [1]);
    assert_eq!(sizes(2), [1, 1]);
    // An odd count: a block more, not a thread with twice the other's work.
    assert_eq!(sizes(3), [1, 1, 1]);
    assert_eq!(sizes(5), [2, 2, 1]);
    assert_eq!(sizes(10), [5, 5]);
    assert_eq!(sizes(100), [50, 50]);
}

/// The rewards scored on the blocks' threads, after a training or without
/// one, are those of the blocks scored one after another.
#[test]
fn rewards_scored_on_the_block_threads_are_the_sequential_ones() {
    let scenario = Scenario::resolve("aggregation").unwrap();
    let demos = random_demos(&scenario, 2, 4);
    let config = MagailConfig {
        disc_steps: 3,
        disc_batch: 16,
        disc_hidden: 16,
        warm_start_epochs: 0,
        select_every: 0,
        mappo: MappoConfig {
            n_envs: 2,
            ..MappoConfig::default()
        },
        ..MagailConfig::paper()
    };
    let mut run = Magail::new(&scenario, &demos, config, 3).unwrap();
    assert_eq!(run.discriminators.blocks.len(), 3);
    let r = run.generator.collect().unwrap();
    let (steps, lanes) = (r.steps, r.lanes);
    let inputs = rollout_inputs(r, false, DiscInputs::Features, 0);
    run.remember(steps, lanes, &inputs);
    for train in [false, true, false] {
        let (accuracy, threaded) = run.train_and_reward(train, steps, lanes, &inputs).unwrap();
        assert_eq!(accuracy.is_some(), train);
        assert!(
            accuracy.is_none_or(|a| (0.0..=1.0).contains(&a)),
            "{accuracy:?}"
        );
        assert_eq!(threaded, run.rewards().unwrap(), "train {train}");
        assert!(threaded.iter().all(|v| v.is_finite()));
    }
    assert_eq!(run.disc_updates, 1);
}

/// Heads split two and one (the split before odd counts made a block more)
/// train as three blocks of one do, and a checkpoint of that split resumes in
/// it and goes on as the run would have.
#[test]
fn another_block_split_changes_nothing_and_its_checkpoint_resumes() {
    let scenario = Scenario::resolve("aggregation").unwrap();
    let demos = random_demos(&scenario, 2, 6);
    let config = MagailConfig {
        first_update: 1,
        early_every: 1,
        disc_steps: 4,
        disc_batch: 16,
        disc_hidden: 16,
        warm_start_epochs: 0,
        select_every: 0,
        mappo: MappoConfig {
            n_envs: 2,
            ..MappoConfig::default()
        },
        ..MagailConfig::default()
    };
    let mut three = Magail::new(&scenario, &demos, config.clone(), 7).unwrap();
    let mut two = Magail::new(&scenario, &demos, config.clone(), 7).unwrap();
    let (fd, h) = (two.input_dim, config.disc_hidden);
    // The same draws as `Magail::new`'s, in blocks of two heads.
    two.discriminators = Discriminators::in_blocks(
        3,
        2,
        &[fd, h, h, 1],
        &mut Rng::stream(7, u64::MAX - 1),
        &training_device(),
    );
    assert_eq!(three.discriminators.blocks.len(), 3);
    assert_eq!(two.discriminators.blocks.len(), 2);
    for _ in 0..2 {
        let (a, b) = (three.iterate().unwrap(), two.iterate().unwrap());
        assert!(a.disc_trained);
        assert_eq!(a, b);
    }
    let mut resumed = Magail::resume(&scenario, &demos, &two.checkpoint().unwrap()).unwrap();
    assert_eq!(resumed.discriminators.blocks.len(), 2);
    assert_eq!(resumed.iterate().unwrap(), three.iterate().unwrap());
}
