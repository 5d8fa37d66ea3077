//! Unit tests of the grid world: moves, rewards, observations and features worked out by hand.

use super::*;
use crate::rng::Rng;
use crate::scenario::Scenario;

fn scenario(name: &str) -> Scenario {
    Scenario::resolve(name).unwrap()
}

#[test]
fn nearest_observations_list_the_closest_entities_first() {
    let mut s = scenario("aggregation");
    s.agents.observe_nearest = Some(2);
    assert_eq!(s.obs_dim(), 6);
    let mut env = VecEnv::new(&s, 1);
    env.reset_with(&[vec![Cell::new(0, 0), Cell::new(1, 0), Cell::new(5, 5)]])
        .unwrap();
    let o = env.observations();
    let g = 1.0 / 9.0;
    // Agent 0: agent 1 (1 cell) then agent 2 (5 cells); the UAVs are 7 away.
    assert_eq!(&o[0..6], &[0.0, 0.0, g, 0.0, 5.0 * g, 5.0 * g]);
    // Agent 2: both UAVs are 3 cells away, nearer than the agents (5).
    assert_eq!(
        &o[12..18],
        &[5.0 * g, 5.0 * g, 2.0 * g, 7.0 * g, 7.0 * g, 2.0 * g]
    );
    // Agent 1 at (1, 0): agent 0 (1), agent 2 (5); UAV (2, 7) is 7 away, (7, 2) 6.
    assert_eq!(&o[6..12], &[g, 0.0, 0.0, 0.0, 5.0 * g, 5.0 * g]);
    // Fewer entities in range than slots read (-1, -1).
    s.agents.observe_nearest = Some(5);
    let mut env = VecEnv::new(&s, 1);
    env.reset_with(&[vec![Cell::new(0, 0), Cell::new(1, 0), Cell::new(9, 9)]])
        .unwrap();
    let o = &env.observations()[0..12];
    assert_eq!(&o[2..4], &[g, 0.0]);
    assert!(o[4..].iter().all(|&v| v == -1.0), "{o:?}");
}

#[test]
fn the_larger_swarms_step() {
    for s in Scenario::large().unwrap() {
        let mut env = VecEnv::new(&s, 2);
        env.reset_random(&mut [Rng::new(1), Rng::new(2)]);
        assert_eq!(env.observations().len(), 2 * s.n_agents() * 14);
        let actions = vec![1u8; 2 * s.n_agents()];
        env.step(&actions).unwrap();
        assert!(env.rewards().iter().all(|r| r.is_finite()));
    }
}

fn env_at(name: &str, cells: &[(i16, i16)]) -> VecEnv {
    let s = scenario(name);
    let mut env = VecEnv::new(&s, 1);
    let starts = vec![cells.iter().map(|&(x, y)| Cell::new(x, y)).collect()];
    env.reset_with(&starts).unwrap();
    env
}

#[test]
fn moves_are_blocked_by_agents_and_walls() {
    let mut env = env_at("aggregation", &[(0, 0), (1, 0), (5, 5)]);
    // Agent 0 left (off grid), agent 1 left (into agent 0), agent 2 right.
    env.step(&[2, 2, 1]).unwrap();
    assert_eq!(env.cell(0, 0), Cell::new(0, 0));
    assert_eq!(env.cell(0, 1), Cell::new(1, 0));
    assert_eq!(env.cell(0, 2), Cell::new(6, 5));
}

#[test]
fn moves_resolve_in_id_order() {
    // Agent 0 moves right into the cell agent 1 leaves only after agent 0 tried:
    // it stays; agent 1 moves on.
    let mut env = env_at("aggregation", &[(0, 0), (1, 0), (5, 5)]);
    env.step(&[1, 1, 0]).unwrap();
    assert_eq!(env.cell(0, 0), Cell::new(0, 0));
    assert_eq!(env.cell(0, 1), Cell::new(2, 0));
    // Agent 1 leaves first, then agent 0 can follow it.
    let mut env = env_at("aggregation", &[(1, 0), (0, 0), (5, 5)]);
    env.step(&[1, 1, 0]).unwrap();
    assert_eq!(env.cell(0, 0), Cell::new(2, 0));
    assert_eq!(env.cell(0, 1), Cell::new(1, 0));
}

#[test]
fn aggregation_reward_by_hand() {
    // (0,0), (1,1) within 1.5 of each other (sqrt 2); (5,5) alone.
    let mut env = env_at("aggregation", &[(0, 0), (1, 1), (5, 5)]);
    env.step(&[0, 0, 0]).unwrap();
    assert_eq!(env.rewards(), &[2.0, 2.0, -1.0]);
    // An L of three: everyone within 1.5 of both others.
    let mut env = env_at("aggregation", &[(0, 0), (1, 0), (0, 1)]);
    env.step(&[0, 0, 0]).unwrap();
    assert_eq!(env.rewards(), &[3.0, 3.0, 3.0]);
    // A row of three: the ends are 2 apart.
    let mut env = env_at("aggregation", &[(0, 0), (1, 0), (2, 0)]);
    env.step(&[0, 0, 0]).unwrap();
    assert_eq!(env.rewards(), &[2.0, 3.0, 2.0]);
    assert!((env.episode_return(0) - 7.0 / 3.0).abs() < 1e-6);
}

#[test]
fn homing_reward_by_hand() {
    // Homes at (7,7), (8,7), (7,8).
    let mut env = env_at("homing", &[(7, 7), (0, 0), (8, 9)]);
    env.step(&[0, 0, 0]).unwrap();
    let r = env.rewards();
    assert_eq!(r[0], 0.0);
    assert!((r[1] - -(98f32).sqrt()).abs() < 1e-6);
    assert!((r[2] - -(2f32).sqrt()).abs() < 1e-6);
}

#[test]
fn obstacle_reward_by_hand() {
    // Inactive UAVs at (3,3), (6,4), (4,7). Agent 0 steps onto (3,3); agent 1
    // stops (its start cell counts as visited); agent 2 steps onto a new cell.
    let mut env = env_at("obstacle_avoidance", &[(2, 3), (0, 0), (9, 9)]);
    env.step(&[1, 0, 2]).unwrap();
    assert_eq!(env.rewards(), &[-10.0, -0.1, 0.0]);
    // Back to where agent 2 came from: visited.
    env.step(&[2, 3, 1]).unwrap();
    assert_eq!(env.rewards(), &[-0.1, 0.0, -0.1]);
}

#[test]
fn observations_and_features_by_hand() {
    let s = scenario("aggregation");
    let mut env = VecEnv::new(&s, 1);
    env.reset_with(&[vec![Cell::new(0, 0), Cell::new(9, 9), Cell::new(3, 4)]])
        .unwrap();
    let obs = &env.observations()[..10];
    let n = 1.0 / 9.0;
    // Own (0,0); agent 1 at (9,9) is 9 cells away (> 6): hidden; agent 2 seen;
    // active UAVs at (2,7) seen (7 > 6? Chebyshev max(2,7) = 7: hidden) and (7,2)
    // (max(7,2) = 7: hidden).
    assert_eq!(
        obs,
        &[
            0.0,
            0.0,
            -1.0,
            -1.0,
            3.0 * n,
            4.0 * n,
            -1.0,
            -1.0,
            -1.0,
            -1.0
        ]
    );
    let diag = (2.0f32 * 81.0).sqrt();
    let f = &env.features()[..4];
    let expect = [
        -(162f32).sqrt() / diag,
        -5.0 / diag,
        -(53f32).sqrt() / diag,
        -(53f32).sqrt() / diag,
    ];
    for (a, b) in f.iter().zip(expect) {
        assert!((a - b).abs() < 1e-6, "{f:?} vs {expect:?}");
    }
}

#[test]
fn bad_actions_are_refused() {
    let mut env = env_at("aggregation", &[(0, 0), (1, 0), (2, 0)]);
    assert!(matches!(
        env.step(&[0, 0]),
        Err(EnvError::ActionCount {
            expected: 3,
            got: 2
        })
    ));
    assert!(matches!(
        env.step(&[0, 5, 0]),
        Err(EnvError::BadAction {
            agent: 1,
            action: 5,
            ..
        })
    ));
    for _ in 0..50 {
        env.step(&[0, 0, 0]).unwrap();
    }
    assert!(env.done());
    assert!(matches!(
        env.step(&[0, 0, 0]),
        Err(EnvError::EpisodeOver { .. })
    ));
}

#[test]
fn bad_starts_are_refused() {
    let s = scenario("homing");
    let mut env = VecEnv::new(&s, 1);
    let err = env
        .reset_with(&[vec![Cell::new(0, 0), Cell::new(0, 0), Cell::new(1, 1)]])
        .unwrap_err();
    assert!(err.to_string().contains("share cell (0, 0)"), "{err}");
    let err = env
        .reset_with(&[vec![Cell::new(0, 0), Cell::new(10, 0), Cell::new(1, 1)]])
        .unwrap_err();
    assert!(err.to_string().contains("off the grid"), "{err}");
}

#[test]
fn sorted_features_put_the_nearest_agent_first() {
    let mut s = scenario("aggregation");
    s.features.sort_agents = true;
    let mut env = VecEnv::new(&s, 1);
    env.reset_with(&[vec![Cell::new(0, 0), Cell::new(9, 9), Cell::new(1, 0)]])
        .unwrap();
    let f = &env.features()[..2];
    assert!(f[0] > f[1], "{f:?}");
}

#[test]
fn action_to_inverts_the_deltas() {
    let c = Cell::new(4, 4);
    for (a, (dx, dy)) in ACTION_DELTAS.iter().enumerate() {
        assert_eq!(c.action_to(Cell::new(4 + dx, 4 + dy)), Some(a as u8));
    }
    assert_eq!(c.action_to(Cell::new(6, 4)), None);
}

#[test]
fn memory_cues_by_hand() {
    use crate::scenario::MemoryCue::{LastMove, Time, Visited};
    let mut s = scenario("obstacle_avoidance");
    let base = s.obs_dim();
    s.agents.memory = vec![Visited, Time, LastMove];
    assert_eq!(s.obs_dim(), base + 10);
    let mut env = VecEnv::new(&s, 1);
    env.reset_with(&[vec![Cell::new(0, 0), Cell::new(5, 5), Cell::new(9, 9)]])
        .unwrap();
    let cues = |env: &VecEnv, agent: usize| -> Vec<f32> {
        let od = s.obs_dim();
        env.observations()[agent * od + base..(agent + 1) * od].to_vec()
    };
    // At (0, 0): right and forward unvisited, left and backward off the grid;
    // no time gone, no move yet.
    assert_eq!(
        cues(&env, 0),
        [0.0, -1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    );
    // Agent 0 moves right, agent 1 forward; agent 2 tries to leave the grid.
    env.step(&[1, 3, 1]).unwrap();
    let t = 1.0 / 50.0;
    assert_eq!(
        cues(&env, 0),
        [0.0, 1.0, 0.0, -1.0, t, 0.0, 1.0, 0.0, 0.0, 0.0]
    );
    assert_eq!(
        cues(&env, 1),
        [0.0, 0.0, 0.0, 1.0, t, 0.0, 0.0, 0.0, 1.0, 0.0]
    );
    // Blocked by the wall: the last move reads stop.
    assert_eq!(
        cues(&env, 2),
        [-1.0, 0.0, -1.0, 0.0, t, 1.0, 0.0, 0.0, 0.0, 0.0]
    );
    // Back left: the cell it came from and the start are both visited.
    env.step(&[2, 0, 0]).unwrap();
    assert_eq!(
        cues(&env, 0),
        [1.0, -1.0, 0.0, -1.0, 2.0 * t, 0.0, 0.0, 1.0, 0.0, 0.0]
    );
    // A new episode forgets.
    env.reset_with(&[vec![Cell::new(0, 0), Cell::new(5, 5), Cell::new(9, 9)]])
        .unwrap();
    assert_eq!(cues(&env, 0)[..6], [0.0, -1.0, 0.0, -1.0, 0.0, 1.0]);
}

#[test]
fn observations_with_give_any_cues_in_any_copy_of_the_world() {
    use crate::scenario::MemoryCue::{LastMove, Visited};
    let plain = scenario("homing");
    let mut with = plain.clone();
    with.agents.memory = vec![LastMove, Visited];
    let start = vec![vec![Cell::new(2, 2), Cell::new(7, 1), Cell::new(4, 8)]];
    let (mut a, mut b) = (VecEnv::new(&plain, 1), VecEnv::new(&with, 1));
    a.reset_with(&start).unwrap();
    b.reset_with(&start).unwrap();
    let mut seen = Vec::new();
    for actions in [[1, 4, 3], [3, 0, 2], [2, 2, 1]] {
        a.step(&actions).unwrap();
        b.step(&actions).unwrap();
        a.observations_with(&with.agents.memory, &mut seen);
        assert_eq!(seen, b.observations());
        b.observations_with(&[], &mut seen);
        assert_eq!(seen, a.observations());
    }
    assert_eq!(b.memory(), with.agents.memory);
}

proptest::proptest! {
    /// Following the cells a step reached gives what the step gave:
    /// observations with every cue, features and states.
    #[test]
    fn following_a_track_observes_what_flying_it_did(
        actions in proptest::collection::vec(0u8..5, 3 * 12),
        seed in 0u64..1000,
    ) {
        use crate::scenario::MemoryCue::{LastMove, Time, Visited};
        let mut s = scenario("obstacle_avoidance");
        s.agents.memory = vec![Visited, Time, LastMove];
        let mut flown = VecEnv::new(&s, 1);
        flown.reset_random(&mut [Rng::new(seed)]);
        let start: Vec<Cell> = (0..3).map(|i| flown.cell(0, i)).collect();
        let mut followed = VecEnv::new(&s, 1);
        followed.reset_with(&[start]).unwrap();
        for step in actions.chunks_exact(3) {
            flown.step(step).unwrap();
            let cells: Vec<Cell> = (0..3).map(|i| flown.cell(0, i)).collect();
            followed.follow(&[cells]).unwrap();
            proptest::prop_assert_eq!(flown.observations(), followed.observations());
            proptest::prop_assert_eq!(flown.features(), followed.features());
            proptest::prop_assert_eq!(flown.states(), followed.states());
            proptest::prop_assert_eq!(flown.t(), followed.t());
        }
    }
}
