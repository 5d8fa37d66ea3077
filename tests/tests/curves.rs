//! Training with a fixed seed gives the stored training curves: MA-GAIL and BC
//! reconstructions of a small homing pool, and a PS-MAPPO expert. The stored
//! curves (`tests/fixtures/curves/`) are what these commands printed at commit
//! 19e64a4 on a 2-core Intel Xeon (x86_64, AVX-512) on 2026-12-15; a change to
//! the learners, the simulation, ingestion or the seeds' streams moves them.
//!
//! Every column is compared but wall time. The floats are compared to a
//! relative 1e-3: the burn backend picks its SIMD kernels by CPU, so another
//! machine's sums may differ in their last bits, while a change of behaviour
//! (another random draw, another update order) moves the returns and losses by
//! far more.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use swarm_e2e::{demos_pool, json, path_str, temp_dir};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/curves");

/// The curve's rows, the columns named `skip` left out.
fn rows(csv: &str, skip: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let keep: Vec<usize> = (0..header.len()).filter(|&k| header[k] != skip).collect();
    let names = keep.iter().map(|&k| header[k].to_string()).collect();
    let rows = lines
        .map(|l| {
            let fields: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&k| fields[k].to_string()).collect()
        })
        .collect();
    (names, rows)
}

/// Whether two CSV fields agree: the same text, or numbers within a relative
/// 1e-3 (an absolute 1e-4 near zero).
fn agree(a: &str, b: &str) -> bool {
    if a == b {
        return true;
    }
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) => (x - y).abs() <= 1e-4_f64.max(1e-3 * x.abs().max(y.abs())),
        _ => false,
    }
}

fn assert_same_curve(fixture: &str, written: &Path) {
    let want = std::fs::read_to_string(Path::new(FIXTURES).join(fixture)).unwrap();
    let got = std::fs::read_to_string(written).unwrap();
    let (names, want) = rows(&want, "wall_s");
    let (got_names, got) = rows(&got, "wall_s");
    assert_eq!(got_names, names, "{fixture}: columns");
    assert_eq!(got.len(), want.len(), "{fixture}: rows");
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        for (c, (a, b)) in g.iter().zip(w).enumerate() {
            assert!(
                agree(a, b),
                "{fixture}: row {} column {}: {a} here, {b} stored",
                k + 1,
                names[c]
            );
        }
    }
}

#[test]
fn reconstruction_and_expert_training_give_the_stored_curves() {
    let dir = temp_dir("curves");
    let pool = dir.join("pool");
    demos_pool("homing", 20, 3, &pool);
    // BC learns from the demonstrations alone: no learner episodes.
    for (algo, budget, fixture) in [
        (
            "ma-gail",
            &["--episodes", "320"][..],
            "reconstruct_magail_homing.csv",
        ),
        ("bc", &[][..], "reconstruct_bc_homing.csv"),
    ] {
        let out = dir.join(algo);
        let mut args = vec![
            "reconstruct",
            "--bag",
            path_str(&pool),
            "--scenario",
            "homing",
            "--algo",
            algo,
            "--seed",
            "5",
            "--out",
            path_str(&out),
            "--json",
        ];
        args.extend_from_slice(budget);
        json(&args);
        assert_same_curve(fixture, &out.join("training_curve.csv"));
    }
    let expert = dir.join("expert");
    json(&[
        "train-expert",
        "--scenario",
        "aggregation",
        "--episodes",
        "320",
        "--seed",
        "2",
        "--out",
        path_str(&expert),
        "--json",
    ]);
    assert_same_curve(
        "train_expert_aggregation.csv",
        &expert.join("training_curve.csv"),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_changed_value_is_caught() {
    // The comparison itself: last-bit noise passes, a moved return does not.
    assert!(agree("-126.35984", "-126.35984"));
    assert!(agree("-126.35984", "-126.35990"));
    assert!(!agree("-126.35984", "-125.1"));
    assert!(!agree("0.9512", ""));
    assert!(agree("", ""));
}
