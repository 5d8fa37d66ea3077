//! Training with a fixed seed gives the stored training curves: MA-GAIL and BC
//! reconstructions of a small homing pool, and a PS-MAPPO expert. The stored
//! curves (`tests/fixtures/curves/`) are what these commands printed at commit
//! 19e64a4 on a 2-core Intel Xeon (x86_64, AVX-512) on 2026-12-15; a change to
//! the learners, the simulation, ingestion or the seeds' streams moves them.
//!
//! The learners do not give the same bits on every CPU: burn's elementwise
//! kernels and reductions run 16 lanes wide on AVX-512 and 8 on AVX2, so their
//! sums round differently, and a policy that samples its actions turns a
//! last-bit difference into another action once in a while. So the curves are
//! compared within the spread that this rounding makes, measured on two CPUs
//! (`docs/decisions.md`, "Stored curves on any CPU"): the Xeon that stored them
//! and a 2-core AMD EPYC (AVX2, no AVX-512) on 2026-12-22.
//!
//! - BC and the PS-MAPPO expert agree to 3e-6 relative in every row on both;
//!   they are compared to a relative 1e-3 in every row.
//! - MA-GAIL agrees to the printed digits for its first 8 rows (256 learner
//!   episodes); at row 9 an action sampled otherwise moves its return by 0.18%
//!   and its policy loss by 2%, at row 10 by 2.4% and 42%. Its first
//!   [`MAGAIL_EXACT_ROWS`] rows are compared to a relative 1e-3 in every column;
//!   the later rows' true return within [`MAGAIL_LATE_RETURN`].
//!
//! A change of behaviour moves far more than that: the same commands with the
//! next seeds differ by 5.7% in MA-GAIL's first return, 12% in BC's loss and
//! 134% in the expert's return, and the test checks that they are caught.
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

/// How a stored curve is compared: every column of its first `exact_rows` rows
/// to a relative 1e-3; after them, the columns of `late` within their relative
/// tolerance, the others not at all.
#[derive(Clone, Copy)]
struct Spread {
    exact_rows: usize,
    late: &'static [(&'static str, f64)],
}

/// BC and the expert: every row to 1e-3.
const EVERY_ROW: Spread = Spread {
    exact_rows: usize::MAX,
    late: &[],
};

/// MA-GAIL's rows that agreed to the printed digits on both CPUs measured.
const MAGAIL_EXACT_ROWS: usize = 8;

/// MA-GAIL's later rows: the true return within 10% (measured 2.4% at most).
const MAGAIL_LATE_RETURN: f64 = 0.10;

const MAGAIL: Spread = Spread {
    exact_rows: MAGAIL_EXACT_ROWS,
    late: &[("true_return", MAGAIL_LATE_RETURN)],
};

/// Where `got` leaves the stored curve `want` (columns `names`), if it does.
fn departure(
    names: &[String],
    want: &[Vec<String>],
    got: &[Vec<String>],
    spread: Spread,
) -> Option<String> {
    if got.len() != want.len() {
        return Some(format!("{} rows here, {} stored", got.len(), want.len()));
    }
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        for (c, (a, b)) in g.iter().zip(w).enumerate() {
            let ok = if k < spread.exact_rows {
                agree(a, b)
            } else {
                match spread.late.iter().find(|(name, _)| *name == names[c]) {
                    Some(&(_, tol)) => within(a, b, tol),
                    None => true,
                }
            };
            if !ok {
                return Some(format!(
                    "row {} column {}: {a} here, {b} stored",
                    k + 1,
                    names[c]
                ));
            }
        }
    }
    None
}

/// Whether two numeric fields are within a relative `tol` of each other.
fn within(a: &str, b: &str, tol: f64) -> bool {
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) => (x - y).abs() <= tol * x.abs().max(y.abs()),
        _ => a == b,
    }
}

fn read_curve(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    rows(&std::fs::read_to_string(path).unwrap(), "wall_s")
}

fn assert_same_curve(fixture: &str, written: &Path, spread: Spread) {
    let (names, want) = read_curve(&Path::new(FIXTURES).join(fixture));
    let (got_names, got) = read_curve(written);
    assert_eq!(got_names, names, "{fixture}: columns");
    if let Some(why) = departure(&names, &want, &got, spread) {
        panic!("{fixture}: {why}");
    }
}

/// Asserts that a curve of other seeds is not taken for the stored one.
fn assert_caught(fixture: &str, written: &Path, spread: Spread) {
    let (names, want) = read_curve(&Path::new(FIXTURES).join(fixture));
    let (_, got) = read_curve(written);
    assert!(
        departure(&names, &want, &got, spread).is_some(),
        "{fixture}: a run with other seeds passed as the stored curve"
    );
}

/// The three curves of one set of seeds, written under `dir`.
fn train_all(dir: &Path, pool: &Path, seed: &str, expert_seed: &str) -> [std::path::PathBuf; 3] {
    // BC learns from the demonstrations alone: no learner episodes.
    for (algo, budget) in [("ma-gail", &["--episodes", "320"][..]), ("bc", &[][..])] {
        let out = dir.join(algo);
        let mut args = vec![
            "reconstruct",
            "--bag",
            path_str(pool),
            "--scenario",
            "homing",
            "--algo",
            algo,
            "--seed",
            seed,
            "--out",
            path_str(&out),
            "--json",
        ];
        args.extend_from_slice(budget);
        json(&args);
    }
    let expert = dir.join("expert");
    json(&[
        "train-expert",
        "--scenario",
        "aggregation",
        "--episodes",
        "320",
        "--seed",
        expert_seed,
        "--out",
        path_str(&expert),
        "--json",
    ]);
    ["ma-gail", "bc", "expert"].map(|d| dir.join(d).join("training_curve.csv"))
}

const CURVES: [(&str, Spread); 3] = [
    ("reconstruct_magail_homing.csv", MAGAIL),
    ("reconstruct_bc_homing.csv", EVERY_ROW),
    ("train_expert_aggregation.csv", EVERY_ROW),
];

#[test]
fn reconstruction_and_expert_training_give_the_stored_curves() {
    let dir = temp_dir("curves");
    let pool = dir.join("pool");
    demos_pool("homing", 20, 3, &pool);
    let written = train_all(&dir.join("stored"), &pool, "5", "2");
    for ((fixture, spread), curve) in CURVES.iter().zip(&written) {
        assert_same_curve(fixture, curve, *spread);
    }
    // The same comparison must fail for a change of behaviour: other seeds.
    let other = train_all(&dir.join("other"), &pool, "6", "3");
    for ((fixture, spread), curve) in CURVES.iter().zip(&other) {
        assert_caught(fixture, curve, *spread);
    }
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
    // MA-GAIL's late rows: the return within 10%, the losses not compared.
    let names: Vec<String> = ["true_return", "policy_loss"].map(String::from).to_vec();
    let row = |r: &str, l: &str| vec![r.to_string(), l.to_string()];
    let spread = Spread {
        exact_rows: 1,
        late: &[("true_return", 0.10)],
    };
    let want = [row("-126.35984", "0.5"), row("-123.92502", "0.1")];
    let drifted = [row("-126.35984", "0.5"), row("-114.90183", "0.9")];
    let moved = [row("-126.35984", "0.5"), row("-100.0", "0.1")];
    let early = [row("-119.13564", "0.5"), row("-123.92502", "0.1")];
    assert!(departure(&names, &want, &drifted, spread).is_none());
    assert!(departure(&names, &want, &moved, spread).is_some());
    assert!(departure(&names, &want, &early, spread).is_some());
    assert!(departure(&names, &want, &want[..1], spread).is_some());
}
