//! The dependency table of `ARCHITECTURE.md`, checked against what Cargo links:
//! the pure crates and the offline lab link no DDS and no async runtime, no
//! node links the lab, the observer links the bag format but not ingestion, the
//! observer and the twin link no learning or plotting, and the simulation links
//! no learning. And within the lab and the runtime libraries split from it, no
//! two modules import each other, directly or through others.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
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
        "swarm_ingest",
        "swarm_models",
        "swarm_figures",
        "swarm_reconstruction",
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

const NODES: [&str; 6] = [
    "swarm_ros",
    "swarm_blackbox",
    "swarm_observer",
    "swarm_twin",
    "swarm_replay",
    "swarm_reconstruct",
];

#[test]
fn no_node_links_the_lab() {
    for package in NODES {
        assert_links_none(package, &["swarm_lab"]);
    }
}

#[test]
fn the_observer_links_the_bag_format_but_not_ingestion() {
    let have = linked("swarm_observer");
    assert!(have.contains("swarm_bags"), "the observer lacks swarm_bags");
    assert_links_none(
        "swarm_observer",
        &["swarm_ingest", "swarm_models", "swarm_reconstruction"],
    );
    // The bag format itself knows nothing of swarms.
    assert_links_none("swarm_bags", &["swarm_sim", "swarm_ingest"]);
}

/// The top-level modules of the crate whose sources are `src`, each with the
/// top-level modules it names as `crate::module`.
fn module_imports(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let rel = path.strip_prefix(src).unwrap();
            let first = rel.components().next().unwrap().as_os_str();
            let module = first.to_str().unwrap().trim_end_matches(".rs").to_string();
            if module == "lib" || module == "main" {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let named = graph.entry(module.clone()).or_default();
            for (at, _) in text.match_indices("crate::") {
                let rest = &text[at + "crate::".len()..];
                let mut heads = Vec::new();
                if let Some(group) = rest.strip_prefix('{') {
                    // `crate::{a::X, b}`: every path's first name.
                    let inner = &group[..group.find('}').unwrap_or(group.len())];
                    heads.extend(inner.split(',').map(|p| p.trim().to_string()));
                } else {
                    heads.push(rest.to_string());
                }
                for head in heads {
                    let name: String = head
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    let is_module = head[name.len()..].starts_with("::");
                    if is_module && name != module && !name.is_empty() {
                        named.insert(name);
                    }
                }
            }
        }
    }
    graph
}

/// A cycle in `graph`, as the modules along it, if there is one.
fn cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        at: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(k) = path.iter().position(|m| m == at) {
            let mut found = path[k..].to_vec();
            found.push(at.to_string());
            return Some(found);
        }
        if done.contains(at) {
            return None;
        }
        path.push(at.to_string());
        for next in graph.get(at).into_iter().flatten() {
            if let Some(c) = visit(next, graph, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(at.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|m| visit(m, graph, &mut Vec::new(), &mut done))
}

#[test]
fn the_lab_and_its_libraries_have_no_import_cycle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for krate in [
        "crates/lab",
        "crates/reconstruction",
        "crates/models",
        "crates/figures",
        "crates/ingest",
    ] {
        let graph = module_imports(&root.join(krate).join("src"));
        assert!(graph.len() > 1, "{krate}: no modules found");
        if let Some(c) = cycle(&graph) {
            panic!("{krate}: modules import each other: {}", c.join(" -> "));
        }
    }
}

#[test]
fn a_cycle_is_found() {
    let graph = |edges: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            g.entry(a.to_string()).or_default().insert(b.to_string());
            g.entry(b.to_string()).or_default();
        }
        g
    };
    assert_eq!(
        cycle(&graph(&[("a", "b"), ("b", "c"), ("c", "a")])),
        Some(["a", "b", "c", "a"].map(String::from).to_vec())
    );
    assert_eq!(cycle(&graph(&[("a", "b"), ("b", "c"), ("a", "c")])), None);
}
