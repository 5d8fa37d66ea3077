//! Unit tests of the estimator on pose streams: bounded memory on a long
//! stream of many robots, a swarm that moves on every second goal, a reset
//! without a silence, the extent of a start cell left at once (and its
//! survey), and arbitrary streams that must never make it panic.

use proptest::prelude::*;

use super::*;
use swarm_sim::Cell;

use crate::plan::Plan;
use crate::tests::foreign::{Between, Foreign, Profile, temp};
use crate::{PoseSource, survey};
use swarm_bags::Bag;

fn estimate(f: &Foreign) -> TimingEstimate {
    let (poses, _, starts) = f.poses();
    let mut e = TimingEstimator::new();
    let mut next = 0;
    for (i, ns, p) in poses {
        if f.markers && next < starts.len() && ns >= starts[next] {
            e.episode_start(ns);
            next += 1;
        }
        e.pose(i, ns, p);
    }
    e.finish(None)
}

#[test]
fn many_robots_at_100_hz_keep_memory_bounded() {
    let f = Foreign {
        robots: 40,
        grid: (20, 20),
        rate_hz: 100.0,
        period_s: 2.0,
        phase_s: 0.5,
        steps: 60,
        episodes: 2,
        profile: Profile::Smoothstep(0.8),
        seed: 3,
        ..Foreign::default()
    };
    let (poses, _, starts) = f.poses();
    let mut e = TimingEstimator::new();
    let mut next = 0;
    for &(i, ns, p) in &poses {
        if next < starts.len() && ns >= starts[next] {
            e.episode_start(ns);
            next += 1;
        }
        e.pose(i, ns, p);
    }
    // About one event per goal, one hover per move: nothing per pose.
    assert!(e.events.len() <= 2 * 60 + 4, "{} events", e.events.len());
    assert!(
        e.hovers.len() <= e.onsets + e.settled.len() + 2 * f.robots,
        "{} hovers",
        e.hovers.len()
    );
    assert!(
        e.silences.len() <= 4 && e.jumps.len() <= 4 * f.robots,
        "{} {}",
        e.silences.len(),
        e.jumps.len()
    );
    assert!(poses.len() > 400_000);
    let inferred = e.finish(None).inferred.unwrap();
    assert!(
        (inferred.control_period_s - 2.0).abs() < 0.02,
        "{inferred:?}"
    );
    assert!((inferred.phase_s - 0.5).abs() < 0.1, "{inferred:?}");
    assert_eq!(inferred.steps, Some(60));
}

#[test]
fn moves_on_every_second_goal_fit_the_scenarios_period() {
    let f = Foreign {
        every: 2,
        cut_s: 0.0,
        ..Foreign::default()
    };
    let e = estimate(&f);
    let inferred = e.inferred.clone().unwrap();
    assert!(
        (inferred.control_period_s - 8.0).abs() < 0.08,
        "{inferred:?}"
    );
    let fits = f.scenario(f.steps, "control_period_s = 4.0\ntakeoff_s = 0.0");
    let plan = Plan::auto(&fits, &e);
    assert_eq!(plan.timing.origin, TimingOrigin::ScenarioFits, "{plan:?}");
    assert_eq!(
        (plan.timing.control_period_s, plan.timing.steps),
        (4.0, f.steps)
    );
    // A scenario of another length does not fit: the recording's own timing.
    let other = f.scenario(f.steps + 3, "control_period_s = 4.0\ntakeoff_s = 0.0");
    assert_eq!(Plan::auto(&other, &e).timing.origin, TimingOrigin::Inferred);
}

#[test]
fn a_reset_without_a_silence_splits() {
    let f = Foreign {
        markers: false,
        between: Between::Reset,
        robots: 4,
        seed: 12,
        ..Foreign::default()
    };
    let (_, _, starts) = f.poses();
    let e = estimate(&f);
    // No silence: the resets alone split, at each episode's first pose.
    assert_eq!(e.boundaries_ns, starts[1..], "{e:?}");
    assert_eq!(e.inferred.and_then(|i| i.steps), Some(f.steps));
}

#[test]
fn the_extent_holds_a_start_cell_left_at_once() {
    // Robot 0 starts in column 9 and leaves it at t = 0 (phase 0), never to
    // come back, fast enough to be beyond the move threshold at its second
    // pose (no hover there at all); the others hover in columns 1, 3 and 4.
    let xs = [9, 8, 7, 6, 5, 6, 7, 8, 7, 6, 5];
    let cells: Vec<Vec<Cell>> = (0..xs.len())
        .map(|k| {
            let k16 = k as i16;
            vec![
                Cell::new(xs[k], 4),
                Cell::new(1, 1 + k16 % 2),
                Cell::new(3 + (k16 / 2) % 2, 7),
            ]
        })
        .collect();
    let f = Foreign {
        cells: Some(vec![cells.clone(), cells]),
        steps: 10,
        rate_hz: 20.0,
        profile: Profile::ConstantSpeed(0.4),
        cut_s: 0.0,
        seed: 5,
        ..Foreign::default()
    };
    let e = estimate(&f);
    // Where the robots hovered ends at column 8...
    assert_eq!(infer_lattice(&e.hovers).map(|l| l.width), Ok(9));
    // ...where they were at column 9.
    assert!((e.extent_m()[1] - 2.85).abs() < 0.01, "{:?}", e.extent_m());
    let lattice = e.lattice().unwrap();
    assert!((lattice.cell_x_m - 0.3).abs() < 0.003, "{lattice:?}");
    assert_eq!((lattice.width, lattice.height), (10, 8), "{lattice:?}");
    let dir = temp("extent");
    f.write(&dir);
    let s = survey(
        &Bag::open(&dir).unwrap(),
        &PoseSource::PoseTopics("/robot_*/pose".into()),
    )
    .unwrap();
    assert_eq!(s.lattice, Some(lattice));
    assert!((s.extent_m[1] - 2.85).abs() < 0.01, "{s:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn arbitrary_streams_never_panic(
        steps in proptest::collection::vec(
            (0usize..6, 0u64..3_000_000_000, -5.0f64..5.0, -5.0f64..5.0, -1.0f64..2.0, 0u8..20),
            0..400,
        )
    ) {
        let mut e = TimingEstimator::new();
        let mut t = 0u64;
        for (robot, dt, x, y, z, kind) in steps {
            t = t.saturating_add(dt);
            match kind {
                0 => e.episode_start(t),
                1 => e.pose(robot, t.saturating_sub(dt / 2), [x, f64::NAN, z]),
                2 => e.pose(robot, t, [x.round(), y.round(), 0.5]),
                _ => e.pose(robot, t, [x, y, z]),
            }
        }
        let est = e.finish(Some(4.0));
        let _ = est.lattice();
        let _ = (est.hover_height_m(), est.extent_m(), est.steps_for(4.0, 0.0), est.steps_for(0.0, f64::NAN));
        if let Some(i) = est.inferred {
            prop_assert!(i.control_period_s.is_finite() && i.control_period_s > 0.0);
            prop_assert!(i.phase_s.is_finite());
        }
    }
}

/// Motion capture as labs record Crazyflies: 100 and 360 Hz poses with 2 mm
/// noise, moves of 2.5 s in a 4 s period, smoothstep and Crazyswarm2's
/// polynomial go_to, whose slow start moves a robot about one noise width a
/// sample. Every move is found and the period is exact; the polynomial's
/// onsets read late (its first 0.5 s move less than the noise shows), so the
/// phase is held to 0.3 s here.
#[test]
fn motion_capture_rates_and_slow_starts_give_the_period() {
    for (rate_hz, profile) in [
        (100.0, Profile::Smoothstep(2.5)),
        (100.0, Profile::Poly7(2.5)),
        (360.0, Profile::Poly7(2.5)),
    ] {
        let f = Foreign {
            rate_hz,
            period_s: 4.0,
            phase_s: 2.0,
            steps: 50,
            episodes: 2,
            noise_m: 0.002,
            profile,
            seed: 3,
            ..Foreign::default()
        };
        let inferred = estimate(&f).inferred;
        let Some(t) = inferred else {
            panic!("{rate_hz} Hz {profile:?}: no timing inferred");
        };
        assert!(
            (t.control_period_s - 4.0).abs() < 0.005 * 4.0,
            "{rate_hz} Hz {profile:?}: {t:?}"
        );
        assert!(
            (t.phase_s - 2.0).abs() < 0.1,
            "{rate_hz} Hz {profile:?}: {t:?}"
        );
        assert_eq!(t.steps, Some(50), "{rate_hz} Hz {profile:?}: {t:?}");
        assert!(t.moves > 200, "{rate_hz} Hz {profile:?}: {t:?}");
    }
}

#[test]
fn slow_flights_under_noise_are_one_move_each() {
    // 0.1 m/s under 5 mm of noise at 20 Hz: the robot moves one noise width a
    // sample and stays within the move threshold of one place for 0.3 s while
    // it flies; a hover found mid-flight would halve every move.
    let f = Foreign {
        rate_hz: 20.0,
        period_s: 5.0,
        phase_s: 2.0,
        steps: 30,
        episodes: 2,
        noise_m: 0.005,
        profile: Profile::ConstantSpeed(0.1),
        seed: 5,
        ..Foreign::default()
    };
    let e = estimate(&f);
    let Some(t) = e.inferred.clone() else {
        panic!("no timing inferred: {e:?}");
    };
    assert!((t.control_period_s - 5.0).abs() < 0.005 * 5.0, "{t:?}");
    assert!((t.phase_s - 2.0).abs() < 0.1, "{t:?}");
    assert_eq!(t.steps, Some(30), "{t:?}");
    assert!(t.explained as f64 >= 0.9 * t.events as f64, "{t:?}");
    // Every hover lies on the grid of cells, none mid-flight.
    let lattice = e.lattice().expect("a grid of cells");
    assert!((lattice.cell_x_m - 0.3).abs() < 0.01, "{lattice:?}");
}

#[test]
fn the_rates_noises_profiles_and_periods_labs_record_give_their_timing() {
    // Across what labs record: 10-360 Hz, 0.5-5 mm of noise, constant speed,
    // smoothstep and the go_to polynomial, moves of 1-5 s in periods of 2-10 s,
    // with and without a take-off; two episodes each, with markers. The phase
    // within 0.1 s everywhere: moves of 5 s under 5 mm of noise, whose first
    // and last second move less than the noise shows, are fitted from where
    // their hover was before the slow start crept away to where it settled
    // after the slow end.
    let cases = [
        (10.0, 0.0005, Profile::Smoothstep(1.0), 2.0, 0.0, 0.1),
        (10.0, 0.005, Profile::ConstantSpeed(0.15), 4.0, 1.0, 0.1),
        (20.0, 0.002, Profile::Poly7(3.0), 6.0, 3.0, 0.1),
        (50.0, 0.005, Profile::Smoothstep(5.0), 10.0, 2.0, 0.1),
        (100.0, 0.0005, Profile::ConstantSpeed(0.3), 2.0, 0.5, 0.1),
        (100.0, 0.005, Profile::Poly7(5.0), 10.0, 0.0, 0.1),
        (200.0, 0.002, Profile::Smoothstep(1.0), 2.0, 1.0, 0.1),
        (360.0, 0.0005, Profile::Poly7(2.0), 4.0, 2.0, 0.1),
        (360.0, 0.005, Profile::ConstantSpeed(0.1), 5.0, 0.0, 0.1),
    ];
    let mut failures = Vec::new();
    for (k, (rate_hz, noise_m, profile, period_s, phase_s, within_s)) in
        cases.into_iter().enumerate()
    {
        let f = Foreign {
            rate_hz,
            noise_m,
            profile,
            period_s,
            phase_s,
            steps: 20,
            episodes: 2,
            seed: 40 + k as u64,
            ..Foreign::default()
        };
        let t = estimate(&f).inferred;
        let ok = t.as_ref().is_some_and(|t| {
            (t.control_period_s - period_s).abs() <= 0.005 * period_s
                && (t.phase_s - phase_s).abs() <= within_s
                && t.steps == Some(20)
        });
        eprintln!(
            "{rate_hz} Hz, {} mm, {profile:?}, period {period_s} s, phase {phase_s} s: {}",
            noise_m * 1e3,
            t.as_ref().map_or("nothing inferred".into(), |t| format!(
                "period {:.4} s, phase {:.3} s, steps {:?}",
                t.control_period_s, t.phase_s, t.steps
            ))
        );
        if !ok {
            failures.push(k);
        }
    }
    assert!(
        failures.is_empty(),
        "cases {failures:?} missed their timing"
    );
}
