//! Unit tests of the motion layer: take-off, goals, separation, range readings and flying cell sequences.

use super::*;
use crate::scenario::Scenario;
use nalgebra::Vector3;

fn world(name: &str) -> MotionWorld {
    MotionWorld::new(&Scenario::resolve(name).unwrap())
}

fn hovering(name: &str, cells: &[(i16, i16)]) -> MotionWorld {
    let mut w = world(name);
    let starts: Vec<Cell> = cells.iter().map(|&(x, y)| Cell::new(x, y)).collect();
    w.reset(&starts).unwrap();
    let t = ticks_for(w.config(), w.config().takeoff_s);
    w.advance(t);
    w
}

#[test]
fn a_centred_arena_flies_in_its_own_frame() {
    // Crazyswarm2's layout: the 3 m arena centred on the origin.
    let mut scenario = Scenario::resolve("homing").unwrap();
    scenario.motion.arena_origin_m = [-1.5, -1.5];
    let mut w = MotionWorld::new(&scenario);
    w.reset(&[Cell::new(0, 9)]).unwrap();
    w.advance(ticks_for(w.config(), w.config().takeoff_s));
    let p = w.drones()[0].position;
    assert!(
        (p.x + 1.35).abs() < 0.02 && (p.y - 1.35).abs() < 0.02,
        "{p:?}"
    );
    assert_eq!(w.map().cell_of(p.x, p.y), Some(Cell::new(0, 9)));
    assert_eq!(w.cells(), [Cell::new(0, 9)]);
    // The geofence is the arena's, wherever it lies.
    let out = w.set_goal(0, Vector3::new(-4.0, 0.2, 0.5)).unwrap();
    assert!(out.clamped);
    assert!((out.goal.x + 1.45).abs() < 1e-9 && (out.goal.y - 0.2).abs() < 1e-9);
    // The range sensors (+x, -x, +y, -y) see the arena's walls: 0.15 m to
    // x = -1.5 and to y = 1.5, 2.85 m to the far ones.
    let r = w.ranges(0).unwrap();
    let want = [2.85, 0.15, 0.15, 2.85];
    assert!(
        r.iter().zip(want).all(|(a, b)| (a - b).abs() < 0.03),
        "{r:?}"
    );
    assert_eq!(scenario.motion.arena_bounds(), [-1.5, 1.5, -1.5, 1.5]);
}

#[test]
fn takes_off_to_hover_height() {
    let w = hovering("homing", &[(1, 1)]);
    let d = &w.drones()[0];
    assert_eq!(d.phase, Phase::Flying);
    assert!((d.position.z - 0.5).abs() < 0.02, "{}", d.position.z);
}

#[test]
fn reaches_the_goal_cell_within_one_control_period_and_hovers() {
    let mut w = hovering("homing", &[(1, 1)]);
    w.set_goal_cell(0, Cell::new(2, 1)).unwrap();
    let period = ticks_for(w.config(), w.config().control_period_s);
    w.advance(period);
    let (gx, gy) = w.map().centre(Cell::new(2, 1));
    let goal = Vector3::new(gx, gy, 0.5);
    let d = &w.drones()[0];
    assert!((d.position - goal).norm() < 0.02, "{:?}", d.position);
    // And it stays there.
    w.advance(period);
    assert!((w.drones()[0].position - goal).norm() < 0.02);
}

#[test]
fn goals_outside_the_geofence_are_clamped() {
    let mut w = hovering("homing", &[(0, 0)]);
    let out = w.set_goal(0, Vector3::new(-1.0, 5.0, 9.0)).unwrap();
    assert!(out.clamped);
    assert_eq!(out.goal, Vector3::new(0.05, 2.95, 1.5));
    assert!(w.set_goal(0, Vector3::new(f64::NAN, 0.0, 0.0)).is_err());
    assert!(matches!(
        w.set_goal(3, out.goal),
        Err(MotionError::NoDrone { .. })
    ));
}

#[test]
fn head_on_drones_keep_their_separation() {
    let mut w = hovering("homing", &[(2, 5), (6, 5)]);
    w.set_goal_cell(0, Cell::new(6, 5)).unwrap();
    w.set_goal_cell(1, Cell::new(2, 5)).unwrap();
    let mut closest = f64::INFINITY;
    for _ in 0..2_000 {
        w.step();
        closest = closest.min(w.min_pair_distance());
    }
    assert!(closest >= 0.2 - 1e-9, "closest {closest}");
}

#[test]
fn range_readings_match_the_geometry() {
    // Drone 0 at cell (1, 1) = (0.45, 0.45); drone 1 at (4, 1) = (1.35, 0.45).
    let w = hovering("homing", &[(1, 1), (4, 1)]);
    let p = w.drones()[0].position;
    let q = w.drones()[1].position;
    let r = w.ranges(0).unwrap();
    let front = (q.x - p.x) - 0.05;
    assert!((r[0] - front).abs() < 0.02, "front {r:?}");
    assert!((r[1] - p.x).abs() < 1e-9, "back {r:?}");
    assert!((r[2] - (3.0 - p.y)).abs() < 1e-9, "left {r:?}");
    assert!((r[3] - p.y).abs() < 1e-9, "right {r:?}");
}

#[test]
fn active_uavs_are_seen_and_avoided() {
    // Aggregation: an active UAV hovers at (2, 7). Fly into its cell.
    let mut w = hovering("aggregation", &[(1, 7)]);
    let r = w.ranges(0).unwrap();
    let (ux, uy) = w.map().centre(Cell::new(2, 7));
    let (px, _) = w.map().centre(Cell::new(1, 7));
    assert!((r[0] - (ux - px - 0.05)).abs() < 0.02, "{r:?}");
    w.set_goal_cell(0, Cell::new(2, 7)).unwrap();
    let uav = Vector3::new(ux, uy, 0.5);
    let mut closest = f64::INFINITY;
    for _ in 0..600 {
        w.step();
        closest = closest.min((w.drones()[0].position - uav).norm());
    }
    assert!(
        closest >= 0.2 - 1e-6,
        "came within {closest} of the hovering UAV"
    );
    // Within one control period it hovers above the UAV, in the UAV's cell.
    let p = w.drones()[0].position;
    assert_eq!(w.map().cell_of(p.x, p.y), Some(Cell::new(2, 7)), "{p:?}");
}

#[test]
fn fly_cells_samples_each_cell_at_its_step() {
    let mut w = world("homing");
    let cells: Vec<Vec<Cell>> = vec![
        vec![Cell::new(0, 0), Cell::new(5, 5)],
        vec![Cell::new(1, 0), Cell::new(5, 6)],
        vec![Cell::new(1, 1), Cell::new(5, 6)],
    ];
    let trace = fly_cells(&mut w, &cells).unwrap();
    assert_eq!(trace.rate_hz, 20.0);
    let c = w.config().clone();
    for (k, step) in cells.iter().enumerate() {
        let t = c.takeoff_s + k as f64 * c.control_period_s;
        let sample = (t * trace.rate_hz).round() as usize;
        for (i, cell) in step.iter().enumerate() {
            let p = trace.at(sample, i);
            assert_eq!(w.map().cell_of(p.x, p.y), Some(*cell), "step {k} drone {i}");
        }
    }
    assert_eq!(trace.times_s.len(), (3.0 + 12.0) as usize * 20 + 1);
}

#[test]
fn stepping_is_deterministic() {
    let run = || {
        let mut w = hovering("homing", &[(0, 0), (3, 3)]);
        w.set_goal_cell(0, Cell::new(9, 9)).unwrap();
        w.set_goal_cell(1, Cell::new(0, 0)).unwrap();
        w.advance(1_000);
        w.drones().to_vec()
    };
    assert_eq!(run(), run());
}

#[test]
fn cell_mapping_round_trips() {
    let s = Scenario::resolve("homing").unwrap();
    let map = GridMap::of(&s);
    for x in 0..10 {
        for y in 0..10 {
            let (mx, my) = map.centre(Cell::new(x, y));
            assert_eq!(map.cell_of(mx, my), Some(Cell::new(x, y)));
        }
    }
    assert_eq!(map.cell_of(f64::NAN, 0.0), None);
    assert_eq!(map.cell_of(-3.0, 99.0), Some(Cell::new(0, 9)));
}
