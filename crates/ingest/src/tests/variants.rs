//! Foreign recordings of every timing ingest completely: the period within
//! 1 %, the phase within 0.1 s, no gaps, every episode kept, the cells the
//! generator's controller chose.

use super::foreign::{Between, Foreign, Profile, Topics, temp};
use crate::{IngestOptions, PoseSource, TimingOrigin, ingest};
use swarm_bags::Bag;

/// The scenario's `[motion]` timing, wrong for every variant on purpose.
const WRONG_MOTION: &str = "control_period_s = 6.0\ntakeoff_s = 3.0";

/// Ingests `f` with a scenario whose timing is wrong and `steps` steps;
/// checks everything and returns (period, phase) as inferred.
fn ingests_completely(name: &str, f: &Foreign, steps: u32) -> (f64, f64) {
    let dir = temp(name);
    let truth = f.write(&dir);
    let scenario = f.scenario(steps, WRONG_MOTION);
    let source = match f.topics {
        Topics::Poses => PoseSource::PoseTopics("/robot_*/pose".into()),
        Topics::Tf => PoseSource::Tf("robot_*".into()),
        Topics::Odometry => PoseSource::Odometry("/robot_*/odom".into()),
    };
    let options = IngestOptions {
        source,
        ..IngestOptions::default()
    };
    let (demos, report) = ingest(&Bag::open(&dir).unwrap(), &scenario, &options).unwrap();
    let t = &report.timing;
    let inferred = t
        .inferred
        .clone()
        .unwrap_or_else(|| panic!("{name}: nothing inferred: {report:?}"));
    eprintln!(
        "{name}: period {:.4} s (true {}), phase {:.4} s (true {}), steps {:?} (true {}), {} moves, hover share {:?}",
        inferred.control_period_s,
        f.period_s,
        inferred.phase_s,
        f.phase_s,
        inferred.steps,
        f.steps,
        inferred.moves,
        t.hover_share
    );
    assert_eq!(t.origin, TimingOrigin::Inferred, "{name}");
    // The scenario's numbers were not silently replaced: the report doubts them.
    assert!(
        report.doubts.len() == 1
            && report.doubts[0]
                .what
                .contains("6 s after a take-off of 3 s"),
        "{name}: {:?}",
        report.doubts
    );
    assert!(
        (inferred.control_period_s - f.period_s).abs() <= 0.01 * f.period_s,
        "{name}: {inferred:?}"
    );
    assert!(
        (inferred.phase_s - f.phase_s).abs() <= 0.1,
        "{name}: {inferred:?}"
    );
    assert_eq!(t.steps, f.steps, "{name}");
    assert!(report.gaps.is_empty(), "{name}: {:?}", report.gaps);
    assert_eq!(
        report.episodes_found, f.episodes as usize,
        "{name}: {report:?}"
    );
    assert_eq!(
        report.episodes_kept, f.episodes as usize,
        "{name}: {report:?}"
    );
    assert_eq!(report.used_markers, f.markers, "{name}");
    assert_eq!(demos.len(), truth.len(), "{name}");
    for (k, (demo, cells)) in demos.iter().zip(&truth).enumerate() {
        assert_eq!(&demo.cells, cells, "{name}: episode {k}");
        assert_eq!(demo.ambiguous.len(), f.steps as usize, "{name}");
    }
    assert!(t.hover_share.is_some_and(|h| h > 0.8), "{name}: {t:?}");
    std::fs::remove_dir_all(&dir).unwrap();
    (inferred.control_period_s, inferred.phase_s)
}

#[test]
fn the_users_swarm_no_take_off_4_s_10_hz_last_pose_early() {
    let f = Foreign::default();
    ingests_completely("user", &f, 50);
    // A scenario written with the swarm's own numbers fits: they are used.
    let dir = temp("user_fits");
    let truth = f.write(&dir);
    let scenario = f.scenario(f.steps, "control_period_s = 4.0\ntakeoff_s = 0.0");
    let options = IngestOptions {
        source: PoseSource::PoseTopics("/robot_*/pose".into()),
        ..IngestOptions::default()
    };
    let (demos, report) = ingest(&Bag::open(&dir).unwrap(), &scenario, &options).unwrap();
    let t = &report.timing;
    assert_eq!(t.origin, TimingOrigin::ScenarioFits, "{t:?}");
    assert_eq!(
        (t.control_period_s, t.phase_s, t.steps),
        (4.0, 0.0, f.steps)
    );
    assert!(
        report.gaps.is_empty() && report.warnings.is_empty(),
        "{report:?}"
    );
    assert_eq!(
        demos.iter().map(|d| d.cells.clone()).collect::<Vec<_>>(),
        truth
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn without_markers_episodes_split_at_pauses() {
    let f = Foreign {
        markers: false,
        seed: 11,
        ..Foreign::default()
    };
    ingests_completely("pauses", &f, 50);
}

#[test]
fn without_markers_episodes_split_at_resets() {
    let f = Foreign {
        markers: false,
        between: Between::Reset,
        robots: 4,
        seed: 12,
        ..Foreign::default()
    };
    ingests_completely("resets", &f, 50);
}

#[test]
fn tf_child_frames_with_a_take_off_and_constant_speed() {
    let f = Foreign {
        topics: Topics::Tf,
        period_s: 5.0,
        phase_s: 2.0,
        rate_hz: 20.0,
        cut_s: 0.0,
        profile: Profile::ConstantSpeed(0.25),
        seed: 13,
        ..Foreign::default()
    };
    ingests_completely("tf", &f, 50);
}

#[test]
fn odometry_at_50_hz_with_more_noise() {
    let f = Foreign {
        topics: Topics::Odometry,
        period_s: 3.0,
        phase_s: 1.0,
        rate_hz: 50.0,
        noise_m: 0.003,
        profile: Profile::Smoothstep(1.2),
        robots: 5,
        seed: 14,
        ..Foreign::default()
    };
    ingests_completely("odom", &f, 50);
}

#[test]
fn without_markers_pauses_or_resets_fixed_lengths_use_the_scenarios_steps() {
    let f = Foreign {
        markers: false,
        between: Between::Continue,
        cut_s: 0.0,
        seed: 15,
        ..Foreign::default()
    };
    let dir = temp("continue");
    let truth = f.write(&dir);
    let scenario = f.scenario(f.steps, WRONG_MOTION);
    let options = IngestOptions {
        source: PoseSource::PoseTopics("/robot_*/pose".into()),
        ..IngestOptions::default()
    };
    let (demos, report) = ingest(&Bag::open(&dir).unwrap(), &scenario, &options).unwrap();
    let t = &report.timing;
    assert_eq!(t.origin, TimingOrigin::Inferred, "{report:?}");
    assert!(
        (t.control_period_s - f.period_s).abs() <= 0.01 * f.period_s,
        "{t:?}"
    );
    assert!(t.phase_s.abs() <= 0.1, "{t:?}");
    assert_eq!(t.inferred.as_ref().and_then(|i| i.steps), None);
    assert_eq!(t.steps, f.steps);
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.contains("no pause or reset")),
        "{:?}",
        report.warnings
    );
    assert!(report.gaps.is_empty(), "{:?}", report.gaps);
    assert_eq!(demos.len(), truth.len(), "{report:?}");
    for (demo, cells) in demos.iter().zip(&truth) {
        assert_eq!(&demo.cells, cells);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn without_markers_episodes_split_at_pauses_shorter_than_a_period() {
    // /tf, 1.8 s pauses in a 5 s period: each episode's goals lie on a grid
    // of its own, shifted from the last one's by 0.7 periods.
    let f = Foreign {
        markers: false,
        between: Between::Pause(1.8),
        topics: Topics::Tf,
        period_s: 5.0,
        phase_s: 2.0,
        rate_hz: 20.0,
        seed: 16,
        ..Foreign::default()
    };
    let (period, _) = ingests_completely("short_pauses", &f, 50);
    let episode_s = f.phase_s + f64::from(f.steps) * f.period_s - f.cut_s + 1.8;
    let shift = (episode_s / period).fract();
    assert!(shift > 0.2 && shift < 0.8, "{shift}");
}

#[test]
fn a_dropout_within_an_episode_does_not_split_it() {
    // 2.5 s without any pose from just after the goal at 32 s: the robots
    // reappear at most one cell from where they were.
    let f = Foreign {
        markers: false,
        dropout: Some((32.2, 2.5)),
        seed: 17,
        ..Foreign::default()
    };
    let (poses, _, _) = f.poses();
    let silent = poses.windows(2).filter(|w| w[1].1 - w[0].1 > 2_000_000_000);
    // The pauses between the episodes, and a dropout in each.
    assert_eq!(silent.count(), 2 * f.episodes as usize - 1);
    ingests_completely("dropout", &f, 50);
}

#[test]
fn a_grid_changed_without_its_arena_is_warned_about() {
    let f = Foreign::default();
    let dir = temp("cell_mismatch");
    f.write(&dir);
    let options = IngestOptions {
        source: PoseSource::PoseTopics("/robot_*/pose".into()),
        ..IngestOptions::default()
    };
    let warned = |scenario: &swarm_sim::Scenario| -> Vec<String> {
        let (_, report) = ingest(&Bag::open(&dir).unwrap(), scenario, &options).unwrap();
        report
            .warnings
            .into_iter()
            .filter(|w| w.contains("hover on cells"))
            .collect()
    };
    let own = f.scenario(f.steps, "control_period_s = 4.0\ntakeoff_s = 0.0");
    assert!(warned(&own).is_empty(), "{:?}", warned(&own));
    // The same arena cut into two more columns and rows: smaller cells.
    let mut wider = own.clone();
    wider.grid.width += 2;
    wider.grid.height += 2;
    let w = warned(&wider);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("change the arena with the grid"), "{}", w[0]);
    std::fs::remove_dir_all(&dir).unwrap();
}
