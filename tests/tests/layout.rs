//! The dependency table of `ARCHITECTURE.md`, checked against what Cargo links:
//! the pure crates and the offline lab link no DDS and no async runtime, the
//! observer and the twin link no learning or plotting, and the simulation links
//! no learning.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;
use std::process::Command;

/// Every package `package` links (normal dependencies, itself included).
fn linked(package: &str) -> BTreeSet<String> {
    let mut cmd = Command::new(env!("CARGO"));
    cmd.args([
        "tree", "--quiet", "-p", package, "-e", "normal", "--prefix", "none", "--format", "{p}",
    ])
    .current_dir(env!("CARGO_MANIFEST_DIR"));
    if std::env::var_os("SWARMTWIN_OFFLINE").is_some() {
        cmd.arg("--offline");
    }
    let out = cmd.output().expect("running cargo tree");
    assert!(
        out.status.success(),
        "cargo tree -p {package}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

fn assert_links_none(package: &str, forbidden: &[&str]) {
    let have = linked(package);
    assert!(
        have.contains(package),
        "{package} is not a package: {have:?}"
    );
    let found: Vec<&&str> = forbidden.iter().filter(|f| have.contains(**f)).collect();
    assert!(found.is_empty(), "{package} links {found:?}");
}

const DDS: &[&str] = &["rustdds", "ros2-client", "tokio"];

#[test]
fn the_pure_crates_and_the_lab_link_no_dds() {
    for package in [
        "swarm_msgs",
        "swarm_sim",
        "swarm_learn",
        "swarm_bags",
        "swarm_proc",
        "swarm_lab",
    ] {
        assert_links_none(package, DDS);
    }
}

#[test]
fn the_observer_and_the_twin_link_no_learning_or_plotting() {
    for package in ["swarm_observer", "swarm_twin", "swarm_ros"] {
        assert_links_none(package, &["burn", "plotters", "swarm_learn", "swarm_lab"]);
    }
}

#[test]
fn the_simulation_and_the_messages_link_no_learning() {
    for package in ["swarm_sim", "swarm_msgs", "swarm_bags", "swarm_proc"] {
        assert_links_none(package, &["burn", "plotters", "swarm_learn", "swarm_lab"]);
    }
}

#[test]
fn the_nodes_link_the_plumbing_crate_and_ros2_client() {
    for package in [
        "swarm_blackbox",
        "swarm_observer",
        "swarm_twin",
        "swarm_replay",
        "swarm_reconstruct",
    ] {
        let have = linked(package);
        assert!(have.contains("swarm_ros"), "{package} lacks swarm_ros");
        assert!(have.contains("ros2-client"), "{package} lacks ros2-client");
    }
}
