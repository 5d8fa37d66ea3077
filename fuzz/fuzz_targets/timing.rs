//! Arbitrary pose streams into the timing estimator: each 9 bytes are one
//! record (robot, what it is, the time step, x, y, z); whatever the stream,
//! `finish`, the survey made from it and the lattice must return, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swarm_ingest::Survey;
use swarm_ingest::timing::TimingEstimator;

/// A coordinate from two bytes: millimetres around 0, or a NaN or an infinity.
fn coordinate(b: [u8; 2]) -> f64 {
    match i16::from_le_bytes(b) {
        i16::MIN => f64::NAN,
        i16::MAX => f64::INFINITY,
        v => f64::from(v) * 1e-3,
    }
}

fuzz_target!(|data: &[u8]| {
    let mut estimator = TimingEstimator::new();
    let mut t: u64 = 0;
    for r in data.chunks_exact(9) {
        let robot = usize::from(r[0] % 16);
        // Steps of 0 to 25.5 s in 0.1 s; kind 0xff goes back in time.
        let step = u64::from(r[2]) * 100_000_000;
        t = if r[1] == 0xff {
            t.saturating_sub(step)
        } else {
            t.saturating_add(step)
        };
        if r[1] == 0 {
            estimator.episode_start(t);
            continue;
        }
        let p = [
            coordinate([r[3], r[4]]),
            coordinate([r[5], r[6]]),
            coordinate([r[7], r[8]]),
        ];
        estimator.pose(robot, t, p);
    }
    let fallback = data.first().map(|&b| f64::from(b) * 0.1);
    let estimate = estimator.finish(fallback);
    let survey = Survey::of(&estimate, vec!["0".into()], None, data.len() as u64);
    let _ = serde_json::to_string(&survey);
    if let Some(i) = &estimate.inferred {
        assert!(i.control_period_s.is_finite() && i.control_period_s > 0.0);
        let _ = estimate.steps_for(i.control_period_s, i.phase_s);
    }
    let _ = estimate.steps_for(0.0, f64::NAN);
});
