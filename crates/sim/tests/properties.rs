//! Property tests of the control layer over random scenarios, seeds and actions.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use swarm_sim::episode::{init_stream, policy_stream};
use swarm_sim::{
    Cell, EpsilonPolicy, Init, Policy, RandomPolicy, Rng, Scenario, VecEnv, run_episodes,
    scripted_for,
};

fn scenarios() -> Vec<Scenario> {
    Scenario::builtins().unwrap()
}

fn entities(env: &VecEnv, e: usize, i: usize) -> Vec<Cell> {
    // Other agents in id order, then fixed entities: the layout of o_i and f_i.
    (0..env.n_agents())
        .filter(|&j| j != i)
        .map(|j| env.cell(e, j))
        .chain(env.fixed_cells())
        .collect()
}

fn check_invariants(env: &VecEnv, scenario: &Scenario) {
    let (w, h) = env.grid();
    let diagonal = (f32::from(w - 1).powi(2) + f32::from(h - 1).powi(2)).sqrt();
    let range = scenario.agents.perception_range as i16;
    let (od, fd) = (env.obs_dim(), env.feature_dim());
    for e in 0..env.n_envs() {
        let cells: Vec<Cell> = (0..env.n_agents()).map(|a| env.cell(e, a)).collect();
        for (i, c) in cells.iter().enumerate() {
            assert!(env.on_grid(*c), "agent {i} off the grid at {c:?}");
            assert!(!cells[..i].contains(c), "agents share {c:?}");
            assert_eq!(env.occupant(e, *c), Some(i));
            let slot = e * env.n_agents() + i;
            let obs = &env.observations()[slot * od..(slot + 1) * od];
            let feat = &env.features()[slot * fd..(slot + 1) * fd];
            assert_eq!(obs[0], f32::from(c.x) / f32::from(w - 1));
            assert_eq!(obs[1], f32::from(c.y) / f32::from(h - 1));
            for (k, other) in entities(env, e, i).iter().enumerate() {
                let dx = f32::from(other.x - c.x);
                let dy = f32::from(other.y - c.y);
                let expect = -(dx * dx + dy * dy).sqrt() / diagonal;
                assert!(
                    (feat[k] - expect).abs() < 1e-6,
                    "feature {k}: {} vs {expect}",
                    feat[k]
                );
                let visible = (other.x - c.x).abs().max((other.y - c.y).abs()) <= range;
                let seen = &obs[2 + 2 * k..4 + 2 * k];
                if visible {
                    assert_eq!(
                        seen,
                        &[
                            f32::from(other.x) / f32::from(w - 1),
                            f32::from(other.y) / f32::from(h - 1)
                        ]
                    );
                } else {
                    assert_eq!(
                        seen,
                        &[-1.0, -1.0],
                        "entity {k} beyond range must be hidden"
                    );
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Whatever the actions: agents stay on the grid, never share a cell, and the
    /// observations and features describe the state exactly.
    #[test]
    fn invariants_hold_under_any_actions(
        which in 0usize..3,
        seed in any::<u64>(),
        range in 0u16..10,
        actions in proptest::collection::vec(0u8..5, 4 * 3 * 50),
    ) {
        let mut scenario = scenarios().swap_remove(which);
        scenario.agents.perception_range = range;
        let mut env = VecEnv::new(&scenario, 4);
        let mut rngs: Vec<Rng> = (0..4).map(|k| init_stream(seed, k)).collect();
        env.reset_random(&mut rngs);
        check_invariants(&env, &scenario);
        for step in actions.chunks_exact(12) {
            env.step(step).unwrap();
            check_invariants(&env, &scenario);
        }
        prop_assert!(env.done());
    }

    /// Random starts never put an agent on a fixed entity or on another agent.
    #[test]
    fn random_starts_are_free_cells(which in 0usize..3, seed in any::<u64>()) {
        let scenario = scenarios().swap_remove(which);
        let mut env = VecEnv::new(&scenario, 8);
        let mut rngs: Vec<Rng> = (0..8).map(|k| init_stream(seed, k)).collect();
        env.reset_random(&mut rngs);
        for e in 0..8 {
            for a in 0..env.n_agents() {
                prop_assert!(!env.is_fixed(env.cell(e, a)));
            }
        }
        check_invariants(&env, &scenario);
    }

    /// Same seed, same trajectory, whatever the batch size.
    #[test]
    fn same_seed_same_trajectory(which in 0usize..3, seed in any::<u64>(), epsilon in 0.0f32..1.0) {
        let scenario = scenarios().swap_remove(which);
        let run = |episodes: usize| {
            let mut policy = EpsilonPolicy { inner: scripted_for(&scenario), epsilon };
            run_episodes(&scenario, &mut policy, episodes, seed, &Init::Random, true).unwrap()
        };
        let a = run(70);
        let b = run(70);
        prop_assert_eq!(&a, &b);
        // Episode 3 of a run of 4 (one batch) equals episode 3 of a run of 70.
        let c = run(4);
        prop_assert_eq!(&c[3], &a[3]);
    }
}

/// Episode returns are the per-agent sums averaged over agents.
#[test]
fn returns_sum_the_rewards() {
    for scenario in scenarios() {
        let mut env = VecEnv::new(&scenario, 2);
        let mut rngs: Vec<Rng> = (0..2).map(|k| policy_stream(1, k)).collect();
        env.reset_random(&mut rngs.clone());
        let n = env.n_agents();
        let mut sums = vec![0.0f32; 2 * n];
        let mut actions = vec![0u8; 2 * n];
        while !env.done() {
            RandomPolicy.act(&env, &mut rngs, &mut actions);
            env.step(&actions).unwrap();
            for (s, r) in sums.iter_mut().zip(env.rewards()) {
                *s += r;
            }
        }
        for e in 0..2 {
            let mean = sums[e * n..(e + 1) * n].iter().sum::<f32>() / n as f32;
            assert!((env.episode_return(e) - mean).abs() < 1e-4);
        }
    }
}

/// The scripted obstacle-avoidance swarm never stands on an inactive UAV.
#[test]
fn scripted_explorer_never_steps_on_an_inactive_uav() {
    let scenario = Scenario::resolve("obstacle_avoidance").unwrap();
    let episodes = run_episodes(
        &scenario,
        &mut scripted_for(&scenario),
        200,
        3,
        &Init::Random,
        true,
    )
    .unwrap();
    let fixed: Vec<Cell> = scenario
        .entities
        .cells
        .iter()
        .map(|c| Cell::new(c[0] as i16, c[1] as i16))
        .collect();
    for ep in &episodes {
        for step in ep.cells.as_ref().unwrap() {
            assert!(step.iter().all(|c| !fixed.contains(c)), "{step:?}");
        }
    }
}

/// The scripted swarm beats the random swarm in every scenario (200 episodes).
#[test]
fn scripted_beats_random_everywhere() {
    for scenario in scenarios() {
        let mean = |policy: &mut dyn Policy| {
            let eps = run_episodes(&scenario, policy, 200, 11, &Init::Random, false).unwrap();
            eps.iter().map(|e| f64::from(e.episode_return)).sum::<f64>() / eps.len() as f64
        };
        let scripted = mean(&mut scripted_for(&scenario));
        let random = mean(&mut RandomPolicy);
        println!(
            "{}: scripted {scripted:.3}, random {random:.3}",
            scenario.name
        );
        assert!(
            scripted > random + 1.0,
            "{}: scripted {scripted} vs random {random}",
            scenario.name
        );
    }
}
