//! The zoo's members: competent for their goals, deterministic, and keeping
//! state that persists between steps and resets with each episode.

use super::*;
use crate::env::{Cell, VecEnv};
use crate::episode::{Init, run_episodes};
use crate::policy::RandomPolicy;
use crate::rng::Rng;

const GOALS: [&str; 3] = ["aggregation", "homing", "obstacle_avoidance"];

fn scenario(name: &str) -> Scenario {
    Scenario::resolve(name).unwrap()
}

fn mean_return(s: &Scenario, policy: &mut dyn Policy, episodes: usize, seed: u64) -> f32 {
    let eps = run_episodes(s, policy, episodes, seed, &Init::Random, false).unwrap();
    eps.iter().map(|e| e.episode_return).sum::<f32>() / eps.len() as f32
}

fn cells(list: &[(i16, i16)]) -> Vec<Cell> {
    list.iter().map(|&(x, y)| Cell::new(x, y)).collect()
}

/// A whole episode of `policy` in a one-environment world from `start`, its
/// random choices drawn from `rng`: every step's actions.
fn episode_actions(s: &Scenario, policy: &mut dyn Policy, start: &[Cell], rng: Rng) -> Vec<u8> {
    let mut env = VecEnv::new(s, 1);
    env.reset_with(&[start.to_vec()]).unwrap();
    let mut rngs = [rng];
    let mut actions = vec![0; s.n_agents()];
    let mut all = Vec::new();
    while !env.done() {
        policy.act(&env, &mut rngs, &mut actions);
        all.extend_from_slice(&actions);
        env.step(&actions).unwrap();
    }
    all
}

/// Flies `moves` (every agent's action, one row per step) from `start`, asking
/// `policy` at every step and ignoring its answer; returns what it answers in
/// the state reached, and that state (cells and step).
fn actions_after(
    s: &Scenario,
    policy: &mut dyn Policy,
    start: &[(i16, i16)],
    moves: &[[u8; 3]],
) -> (Vec<u8>, Vec<Cell>, u32) {
    let mut env = VecEnv::new(s, 1);
    env.reset_with(&[cells(start)]).unwrap();
    let mut rngs = [Rng::new(17)];
    let mut actions = vec![0; 3];
    for row in moves {
        policy.act(&env, &mut rngs, &mut actions);
        env.step(row).unwrap();
    }
    policy.act(&env, &mut rngs, &mut actions);
    let at = (0..3).map(|i| env.cell(0, i)).collect();
    (actions, at, env.t())
}

#[test]
fn the_registry_lists_scripted_and_two_new_members_per_goal() {
    for name in GOALS {
        let s = scenario(name);
        let names = names_for(&s);
        assert_eq!(names[0], "scripted");
        assert!(names.len() >= 3, "{name}: {names:?}");
        for m in MEMBERS {
            assert_eq!(by_name(m.name, &s).is_some(), names.contains(&m.name));
        }
    }
    let mut all: Vec<&str> = MEMBERS.iter().map(|m| m.name).collect();
    all.sort_unstable();
    all.dedup();
    assert_eq!(all.len(), MEMBERS.len(), "names are unique");
    assert!(by_name("no-such-member", &scenario("homing")).is_none());
    assert!(by_name("sweeper", &scenario("homing")).is_none());
    assert!(names_for(&scenario("aggregation_n10")).contains(&"patrol"));
}

/// Every member closes at least half the gap from the random swarm to the
/// scripted one (a competent swarm, not merely better than noise), also on a
/// larger aggregation.
#[test]
fn every_member_is_far_above_random() {
    for name in GOALS.iter().chain(&["aggregation_n10"]) {
        let s = scenario(name);
        let random = mean_return(&s, &mut RandomPolicy, 64, 3);
        let scripted = mean_return(&s, &mut scripted_for(&s), 64, 3);
        for m in names_for(&s) {
            let r = mean_return(&s, &mut by_name(m, &s).unwrap(), 64, 3);
            assert!(
                r - random >= 0.5 * (scripted - random),
                "{name} {m}: {r} (random {random}, scripted {scripted})"
            );
        }
    }
}

/// An environment's actions depend only on its own state and random stream:
/// the same episode beside others or alone, run twice.
#[test]
fn members_are_deterministic_whatever_runs_beside_them() {
    for name in GOALS {
        let s = scenario(name);
        for m in names_for(&s) {
            let mut batch = VecEnv::new(&s, 3);
            let mut init: Vec<Rng> = (0..3).map(|k| Rng::stream(5, k)).collect();
            batch.reset_random(&mut init);
            let start: Vec<Cell> = (0..s.n_agents()).map(|i| batch.cell(1, i)).collect();
            let mut rngs: Vec<Rng> = (0..3).map(|k| Rng::stream(6, k)).collect();
            let mut policy = by_name(m, &s).unwrap();
            let n = s.n_agents();
            let mut actions = vec![0; 3 * n];
            let mut middle = Vec::new();
            while !batch.done() {
                policy.act(&batch, &mut rngs, &mut actions);
                middle.extend_from_slice(&actions[n..2 * n]);
                batch.step(&actions).unwrap();
            }
            let alone =
                || episode_actions(&s, &mut by_name(m, &s).unwrap(), &start, Rng::stream(6, 1));
            assert_eq!(middle, alone(), "{name} {m}: alone vs beside others");
            assert_eq!(alone(), alone(), "{name} {m}: run again");
        }
    }
}

/// The state resets at each episode's start: after an episode from elsewhere,
/// an episode from the first start repeats the first episode's actions.
#[test]
fn a_new_episode_forgets_the_last() {
    for name in GOALS {
        let s = scenario(name);
        let a = cells(&[(1, 1), (8, 2), (5, 9)]);
        let b = cells(&[(9, 0), (0, 5), (4, 4)]);
        for m in names_for(&s) {
            let mut policy = by_name(m, &s).unwrap();
            let first = episode_actions(&s, &mut policy, &a, Rng::new(2));
            let other = episode_actions(&s, &mut policy, &b, Rng::new(2));
            let again = episode_actions(&s, &mut policy, &a, Rng::new(2));
            assert_eq!(first, again, "{name} {m}");
            assert_ne!(first, other, "{name} {m}");
        }
    }
}

/// Asserts that two histories reach the same cells and answer differently.
fn differ(what: &str, a: (Vec<u8>, Vec<Cell>, u32), b: (Vec<u8>, Vec<Cell>, u32)) {
    assert_eq!(a.1, b.1, "{what}: the histories must meet");
    assert_ne!(a.0, b.0, "{what}: the same cells, the same answer");
}

#[test]
fn patrol_remembers_which_corner_it_heads_for() {
    let s = scenario("aggregation");
    let wait = [0, 0, 0];
    let mut moves_b = vec![[4, 0, 0]; 3];
    moves_b.extend([wait; PATIENCE as usize - 3]);
    // Starting at (8, 5) the leader heads for corner (8, 8); starting on that
    // corner, it heads on for (1, 8).
    let start_a = [(8, 5), (2, 2), (3, 2)];
    let a = actions_after(
        &s,
        &mut Patrol::default(),
        &start_a,
        &[wait; PATIENCE as usize],
    );
    let b = actions_after(
        &s,
        &mut Patrol::default(),
        &[(8, 8), (2, 2), (3, 2)],
        &moves_b,
    );
    assert_eq!((a.0[0], b.0[0]), (3, 2), "+y to (8, 8), -x to (1, 8)");
    assert_eq!(a.2, b.2);
    differ("patrol", a, b);
}

#[test]
fn timer_scouts_then_gathers_from_the_same_cells() {
    let s = scenario("aggregation");
    let start = [(1, 1), (5, 5), (8, 8)];
    let early = actions_after(&s, &mut Timer::default(), &start, &[[0; 3]; 2]);
    let switch = gather_at(s.episode.steps) as usize;
    let late = actions_after(&s, &mut Timer::default(), &start, &vec![[0; 3]; switch]);
    assert!(
        early.0.iter().all(|&a| a != 0),
        "scouts keep moving: {:?}",
        early.0
    );
    assert_eq!(late.0[1], 0, "the central agent anchors: {:?}", late.0);
    differ("timer", early, late);
}

#[test]
fn convoy_remembers_its_leader() {
    let s = scenario("homing");
    // Agent 0 starts nearest a home and leads; in the other history agent 1 does.
    let a = actions_after(
        &s,
        &mut Convoy::default(),
        &[(5, 5), (5, 3), (0, 9)],
        &[[0, 3, 0]],
    );
    let b = actions_after(
        &s,
        &mut Convoy::default(),
        &[(4, 5), (6, 4), (0, 9)],
        &[[1, 2, 0]],
    );
    differ("convoy", a, b);
}

#[test]
fn persistent_keeps_its_leg() {
    let s = scenario("homing");
    // Both reach (4, 4), three cells from home (7, 7) along each axis.
    let a = actions_after(
        &s,
        &mut Persistent::default(),
        &[(3, 4), (9, 9), (0, 0)],
        &[[1, 0, 0]],
    );
    let b = actions_after(
        &s,
        &mut Persistent::default(),
        &[(4, 3), (9, 9), (0, 0)],
        &[[3, 0, 0]],
    );
    assert_eq!((a.0[0], b.0[0]), (1, 3), "on along x, on along y");
    differ("persistent", a, b);
}

#[test]
fn sweeper_keeps_its_lane_direction() {
    let s = scenario("obstacle_avoidance");
    let a = actions_after(
        &s,
        &mut Sweeper::default(),
        &[(3, 5), (0, 0), (9, 9)],
        &[[0; 3]; 3],
    );
    let b = actions_after(
        &s,
        &mut Sweeper::default(),
        &[(6, 5), (0, 0), (9, 9)],
        &[[2, 0, 0]; 3],
    );
    assert_eq!(
        (a.0[0], b.0[0]),
        (1, 2),
        "on toward the farther wall it set off for"
    );
    differ("sweeper", a, b);
}

#[test]
fn wanderer_avoids_the_cell_it_came_from() {
    let s = scenario("obstacle_avoidance");
    // Boxed in at (5, 5) between agents 1 and 2, with one way back and one on.
    let a = actions_after(
        &s,
        &mut Wanderer::default(),
        &[(6, 5), (5, 4), (5, 6)],
        &[[2, 0, 0]],
    );
    let b = actions_after(
        &s,
        &mut Wanderer::default(),
        &[(4, 5), (5, 4), (5, 6)],
        &[[1, 0, 0]],
    );
    assert_eq!((a.0[0], b.0[0]), (2, 1));
    differ("wanderer", a, b);
}
