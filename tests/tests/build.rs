//! The build a newcomer waits for compiles no dependency twice. Cargo reuses a
//! compiled dependency only when its features are the same, so every package
//! the binary links must have the same features in the binary's own build
//! (`cargo build -p swarmtwin`, which the end-to-end tests run, and
//! `cargo build --release`) as in the workspace's test build
//! (`cargo test --workspace`), where the tests' dev-dependencies can turn on more.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// Each package's features as `cargo tree` resolves them for `selection`
/// (with the dependency kinds `edges`): package id -> its feature lists (one
/// for a normal dependency, another where it is also built for build scripts).
fn features(selection: &[&str], edges: &str) -> BTreeMap<String, BTreeSet<String>> {
    let mut cmd = Command::new(env!("CARGO"));
    cmd.arg("tree")
        .arg("--quiet")
        .args(selection)
        .args(["-e", edges, "--prefix", "none", "--format", "{p}|{f}"])
        .current_dir(env!("CARGO_MANIFEST_DIR"));
    if std::env::var_os("SWARMTWIN_OFFLINE").is_some() {
        cmd.arg("--offline");
    }
    let out = cmd.output().expect("running cargo tree");
    assert!(
        out.status.success(),
        "cargo tree {selection:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        if let Some((package, features)) = line.trim_end_matches(" (*)").split_once('|') {
            map.entry(package.to_string())
                .or_default()
                .insert(features.to_string());
        }
    }
    map
}

#[test]
fn the_test_build_reuses_the_binarys_dependencies() {
    let binary = features(&["-p", "swarmtwin"], "normal,build");
    let workspace = features(&["--workspace"], "normal,build,dev");
    assert!(
        binary.len() > 100,
        "cargo tree listed {} packages",
        binary.len()
    );
    let differ: Vec<String> = binary
        .iter()
        .filter_map(|(package, f)| {
            let w = workspace.get(package)?;
            (w != f).then(|| format!("{package}: binary {f:?}, tests {w:?}"))
        })
        .collect();
    assert!(
        differ.is_empty(),
        "the test build turns on other features of these packages, so it would compile them (and all above them) again; give the binary the same features (nodes/cli/Cargo.toml) or the dev-dependency fewer:\n{}",
        differ.join("\n")
    );
}
