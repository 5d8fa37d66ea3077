//! `reconstruct --node` as a ROS user watches it: progress on
//! `/reconstruct/status` while MA-GAIL trains, and the model folder on
//! `/reconstruct/model`, latched, so that a subscriber that joins after the
//! announcement still gets it. The node runs on a private DDS domain kept on
//! loopback; the subscribers are in this test process.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::path::Path;
use std::time::{Duration, Instant};

use swarm_e2e::{json, path_str as s, spawn_watched, stderr, stdout, temp_dir, test_domain};
use swarm_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus};
use swarm_msgs::std_msgs::StringMsg;
use swarm_msgs::topics::{RECONSTRUCT_MODEL_TOPIC, RECONSTRUCT_STATUS_TOPIC};
use swarm_ros as ros;

/// The learner-episode budget: a few rollouts of 32 episodes.
const BUDGET: u64 = 192;

/// The keys every status carries.
const KEYS: &[&str] = &[
    "phase",
    "iteration",
    "learner_episodes",
    "budget_episodes",
    "discriminator_accuracy",
    "discriminator_reward",
    "behaviour_distance",
    "elapsed_s",
];

fn values(status: &DiagnosticStatus) -> HashMap<String, String> {
    status
        .values
        .iter()
        .map(|kv| (kv.key.clone(), kv.value.clone()))
        .collect()
}

#[test]
fn the_node_reports_training_and_latches_the_model_for_late_subscribers() {
    let dir = temp_dir("reconstruct-node");
    std::fs::create_dir_all(&dir).unwrap();
    let (bag, model) = (dir.join("bag"), dir.join("model"));
    json(&[
        "demos",
        "--scenario",
        "aggregation",
        "--policy",
        "expert",
        "--count",
        "4",
        "--seed",
        "1",
        "--out",
        s(&bag),
        "--json",
    ]);
    let domain = test_domain(31);
    let context = ros::context_on(domain, true).unwrap();
    let mut watcher = ros::node(&context, "status_watcher").unwrap();
    let status_sub = ros::subscription::<DiagnosticArray>(
        &mut watcher,
        RECONSTRUCT_STATUS_TOPIC,
        &ros::reliable(100),
    )
    .unwrap();
    let budget = BUDGET.to_string();
    let node = spawn_watched(
        domain,
        &[
            "reconstruct",
            "--node",
            "--linger",
            "60",
            "--bag",
            s(&bag),
            "--scenario",
            "aggregation",
            "--algo",
            "ma-gail",
            "--episodes",
            &budget,
            "--demos",
            "4",
            "--seed",
            "3",
            "--out",
            s(&model),
            "--json",
        ],
    );

    // Every status until the one that says done.
    let mut statuses: Vec<DiagnosticStatus> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(45);
    while statuses.last().is_none_or(|s| values(s)["phase"] != "done") {
        assert!(
            Instant::now() < deadline,
            "no `done` status; heard {} statuses; node said:\n{}",
            statuses.len(),
            node.stderr()
        );
        while let Ok(Some((msg, _))) = status_sub.take() {
            assert_eq!(msg.status.len(), 1, "{msg:?}");
            statuses.extend(msg.status);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    for status in &statuses {
        assert_eq!(status.name, "swarmtwin_reconstruct: aggregation (ma-gail)");
        assert_eq!(status.level, DiagnosticStatus::OK, "{status:?}");
        let v = values(status);
        for key in KEYS {
            assert!(v.contains_key(*key), "no {key} in {status:?}");
        }
        assert_eq!(v["budget_episodes"], budget, "{status:?}");
    }
    let training: Vec<HashMap<String, String>> = statuses
        .iter()
        .map(values)
        .filter(|v| v["phase"] == "training")
        .collect();
    let episodes: Vec<u64> = training
        .iter()
        .map(|v| v["learner_episodes"].parse().unwrap())
        .collect();
    assert!(
        episodes.len() >= 2 && episodes.windows(2).all(|w| w[0] < w[1]),
        "learner episodes should rise from one iteration to the next: {episodes:?}"
    );
    assert!(
        statuses
            .iter()
            .any(|s| s.message.contains(&format!("/{budget} learner episodes"))),
        "{statuses:?}"
    );
    // The scenario's reward is known: every iteration reports its true return.
    assert!(
        training
            .iter()
            .filter(|v| v["iteration"] != "0")
            .all(|v| v.contains_key("true_return")),
        "{training:?}"
    );
    let done = values(statuses.last().unwrap());
    let folder = std::fs::canonicalize(&model).unwrap();
    assert_eq!(Path::new(&done["model"]), folder);
    assert!(done["learner_episodes"].parse::<u64>().unwrap() >= BUDGET);

    // A subscriber that joins after the announcement, on a participant of its
    // own, still gets the model folder.
    node.wait_for("announced on /reconstruct/model", Duration::from_secs(10));
    let late_context = ros::context_on(domain, true).unwrap();
    let mut late = ros::node(&late_context, "late_listener").unwrap();
    let model_sub =
        ros::subscription::<StringMsg>(&mut late, RECONSTRUCT_MODEL_TOPIC, &ros::latched())
            .unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    let announced = loop {
        if let Ok(Some((msg, _))) = model_sub.take() {
            break msg.data;
        }
        assert!(
            Instant::now() < deadline,
            "a late subscriber never got the model folder; node said:\n{}",
            node.stderr()
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(Path::new(&announced), folder);
    // swarm_models::model_io::CARD
    assert!(Path::new(&announced).join("card.json").is_file());

    let out = node.interrupt(Duration::from_secs(10));
    assert!(out.status.success(), "{}", stderr(&out));
    let report: serde_json::Value = serde_json::from_str(stdout(&out).trim()).unwrap();
    assert_eq!(report["algo"], "ma-gail");
    assert_eq!(
        report["episodes"],
        done["learner_episodes"].parse::<u64>().unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ctrl_c_while_training_saves_a_checkpoint_and_reports_the_error() {
    let dir = temp_dir("reconstruct-node-ctrl-c");
    std::fs::create_dir_all(&dir).unwrap();
    let (bag, run) = (dir.join("bag"), dir.join("run"));
    swarm_e2e::demos_pool("aggregation", 2, 1, &bag);
    let domain = test_domain(33);
    let context = ros::context_on(domain, true).unwrap();
    let mut watcher = ros::node(&context, "status_watcher").unwrap();
    let status_sub = ros::subscription::<DiagnosticArray>(
        &mut watcher,
        RECONSTRUCT_STATUS_TOPIC,
        &ros::reliable(100),
    )
    .unwrap();
    let node = spawn_watched(
        domain,
        &[
            "reconstruct",
            "--node",
            "--bag",
            s(&bag),
            "--scenario",
            "aggregation",
            "--episodes",
            "100000",
            "--demos",
            "2",
            "--out",
            s(&run),
        ],
    );
    // Once an iteration has been reported: ctrl-c (SIGINT, then waiting for the
    // node on a thread of its own), and the ERROR status that follows.
    let mut statuses: Vec<DiagnosticStatus> = Vec::new();
    let mut node = Some(node);
    let mut stopping = None;
    let deadline = Instant::now() + Duration::from_secs(45);
    while !statuses.iter().any(|s| s.level == DiagnosticStatus::ERROR) {
        assert!(
            Instant::now() < deadline,
            "no ERROR status after ctrl-c; heard {statuses:?}; node said:\n{}",
            node.as_ref().map_or_else(String::new, |n| n.stderr())
        );
        while let Ok(Some((msg, _))) = status_sub.take() {
            statuses.extend(msg.status);
        }
        if statuses.iter().any(|s| values(s)["iteration"] != "0")
            && let Some(n) = node.take()
        {
            stopping = Some(std::thread::spawn(move || {
                n.interrupt(Duration::from_secs(30))
            }));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let error = statuses.last().unwrap();
    assert!(error.message.contains("--resume"), "{error:?}");
    assert_eq!(values(error)["phase"], "failed");
    let out = stopping.unwrap().join().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("the checkpoint is saved"),
        "{}",
        stderr(&out)
    );
    assert!(run.join("checkpoint").is_dir());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_reconstruction_exits_with_its_error() {
    let dir = temp_dir("reconstruct-node-fails");
    let domain = test_domain(32);
    let out = swarm_e2e::node_command(
        domain,
        &[
            "reconstruct",
            "--node",
            "--bag",
            s(&dir.join("no-such-bag")),
            "--scenario",
            "aggregation",
            "--out",
            s(&dir.join("model")),
        ],
    )
    .output()
    .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("no such bag"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
