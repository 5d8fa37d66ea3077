//! Our own pool bags ingest the same, cell for cell, in auto and pinned
//! timing: the scenario's numbers fit what the poses tell.

use swarm_sim::{Init, Scenario, Timing, run_episodes, scripted_for};

use super::foreign::temp;
use crate::{IngestOptions, PoolRecorder, TimingOrigin, ingest, pool, survey};
use swarm_bags::{Bag, WriterOptions};

#[test]
fn pool_bags_ingest_alike_in_auto_and_pinned_timing() {
    let mut scenario = Scenario::resolve("aggregation").unwrap();
    let eps = run_episodes(
        &scenario,
        &mut scripted_for(&scenario),
        3,
        21,
        &Init::Random,
        true,
    )
    .unwrap();
    let dir = temp("own_pool");
    let mut rec = PoolRecorder::create(
        &dir,
        &scenario,
        WriterOptions::default(),
        pool::POOL_START_NS,
    )
    .unwrap();
    for (k, ep) in eps.iter().enumerate() {
        rec.record(k as u32, ep.cells.as_ref().unwrap()).unwrap();
    }
    rec.finish().unwrap();
    let bag = Bag::open(&dir).unwrap();
    let options = IngestOptions::default();
    let (auto, auto_report) = ingest(&bag, &scenario, &options).unwrap();
    scenario.episode.timing = Timing::Pinned;
    let (pinned, pinned_report) = ingest(&bag, &scenario, &options).unwrap();
    assert_eq!(auto, pinned);
    assert_eq!(auto.len(), 3);
    for (demo, ep) in auto.iter().zip(&eps) {
        assert_eq!(&demo.cells, ep.cells.as_ref().unwrap());
    }
    let t = &auto_report.timing;
    let inferred = t.inferred.clone().unwrap();
    eprintln!(
        "own pool: inferred {inferred:?}, hover share {:?}",
        t.hover_share
    );
    assert_eq!(t.origin, TimingOrigin::ScenarioFits, "{t:?}");
    assert_eq!((t.control_period_s, t.phase_s, t.steps), (6.0, 3.0, 50));
    assert!(
        (inferred.control_period_s - 6.0).abs() < 0.06,
        "{inferred:?}"
    );
    assert!((inferred.phase_s - 3.0).abs() < 0.1, "{inferred:?}");
    assert_eq!(inferred.steps, Some(50));
    assert_eq!(pinned_report.timing.origin, TimingOrigin::Pinned);
    assert_eq!(pinned_report.timing.inferred, None);
    assert!(
        auto_report.warnings.is_empty(),
        "{:?}",
        auto_report.warnings
    );
    assert_eq!(auto_report.gaps, pinned_report.gaps);
    assert!(t.hover_share.is_some_and(|h| h > 0.9), "{t:?}");

    let s = survey(&bag, &options.source).unwrap();
    eprintln!("own pool survey: {s:?}");
    assert_eq!(s.robots, ["1", "2", "3"]);
    assert_eq!((s.episodes, s.used_markers), (3, true));
    let lattice = s.lattice.clone().unwrap();
    assert!(
        (lattice.cell_x_m - 0.3).abs() < 0.003 && (lattice.cell_y_m - 0.3).abs() < 0.003,
        "{s:?}"
    );
    assert!(lattice.width <= 10 && lattice.height <= 10, "{s:?}");
    assert_eq!(s.entities.as_ref().map(Vec::len), Some(2));
    assert!(
        s.hover_height_m.is_some_and(|h| (h - 0.5).abs() < 0.02),
        "{s:?}"
    );
    assert!(
        s.pose_rate_hz.is_some_and(|r| (r - 20.0).abs() < 0.5),
        "{s:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
