//! The command line as a user meets it: the listed commands, `sim`, `bench env`,
//! and one clear line of error (exit 1) for bad input, never a panic.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;

use serde_json::Value;
use swarm_e2e::{one_line_error, stderr, stdout, swarmtwin, temp_dir};

const COMMANDS: [&str; 13] = [
    "demo",
    "swarm",
    "observe",
    "bag",
    "reconstruct",
    "replay",
    "twin",
    "sim",
    "train-expert",
    "demos",
    "eval",
    "experiment",
    "bench",
];

#[test]
fn help_lists_every_command() {
    let out = swarmtwin(&["--help"]);
    assert!(out.status.success());
    let text = stdout(&out);
    for command in COMMANDS {
        assert!(
            text.contains(&format!("\n  {command} ")),
            "{command} missing from\n{text}"
        );
    }
    let bag = stdout(&swarmtwin(&["bag", "--help"]));
    assert!(bag.contains("info") && bag.contains("check"), "{bag}");
    let experiment = stdout(&swarmtwin(&["experiment", "--help"]));
    assert!(
        experiment.contains("paper") && experiment.contains("sweep") && experiment.contains("zoo"),
        "{experiment}"
    );
}

fn sim_json(scenario: &str, policy: &str) -> Value {
    let out = swarmtwin(&[
        "sim",
        "--scenario",
        scenario,
        "--policy",
        policy,
        "--episodes",
        "200",
        "--seed",
        "4",
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_str(&stdout(&out)).expect("one JSON object")
}

#[test]
fn scripted_beats_random_in_every_scenario() {
    for scenario in ["aggregation", "homing", "obstacle_avoidance"] {
        let scripted = sim_json(scenario, "scripted");
        let random = sim_json(scenario, "random");
        for key in [
            "scenario",
            "policy",
            "episodes",
            "mean_return",
            "std_return",
        ] {
            assert!(scripted.get(key).is_some(), "{key} missing");
        }
        assert_eq!(scripted["episodes"], 200);
        assert_eq!(scripted["returns"].as_array().unwrap().len(), 200);
        let (s, r) = (
            scripted["mean_return"].as_f64().unwrap(),
            random["mean_return"].as_f64().unwrap(),
        );
        assert!(s > r, "{scenario}: scripted {s} <= random {r}");
    }
}

#[test]
fn sim_is_deterministic() {
    assert_eq!(sim_json("homing", "random"), sim_json("homing", "random"));
}

#[test]
fn sim_prints_a_table_without_json() {
    let out = swarmtwin(&["sim", "--scenario", "homing", "--episodes", "10"]);
    assert!(out.status.success());
    let text = stdout(&out);
    assert!(text.contains("mean") && text.contains("median"), "{text}");
}

#[test]
fn bench_env_reports_its_figures() {
    let out = swarmtwin(&[
        "bench",
        "env",
        "--json",
        "--seconds",
        "0.05",
        "--envs",
        "16",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert!(v["agent_steps_per_s"].as_f64().unwrap() > 0.0);
    assert!(v["motion_realtime_factor"].as_f64().unwrap() > 0.0);
    assert_eq!(v["by_scenario"].as_array().unwrap().len(), 3);
}

/// `bench replay` over loopback DDS (CI runs the tests in a loopback-only
/// network namespace): every goal of every tick reaches the other participant,
/// in both forms, and the figures and peak memory are there.
#[test]
fn bench_replay_delivers_every_goal() {
    let out = swarmtwin(&["bench", "replay", "--json", "--ticks", "20"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: Value = serde_json::from_str(&stdout(&out)).unwrap();
    let runs = v["replay"].as_array().unwrap();
    assert_eq!(runs.len(), 4);
    for run in runs {
        let (ticks, agents) = (
            run["ticks"].as_u64().unwrap(),
            run["agents"].as_u64().unwrap(),
        );
        assert_eq!(ticks, 20);
        assert_eq!(
            run["goals_received"].as_u64().unwrap(),
            ticks * agents,
            "{run}"
        );
        assert!(run["tick_p99_ms"].as_f64().unwrap() >= run["tick_p50_ms"].as_f64().unwrap());
    }
    assert!(v["replay_tick_p99_ms_n100"].as_f64().unwrap() > 0.0);
    assert!(v["replay_tick_p99_ms_n100_swarm_goals"].as_f64().unwrap() > 0.0);
    assert!(v["replay_peak_rss_mib"].as_f64().unwrap() > 0.0);
    assert_eq!(
        v["machine"]["cores"].as_u64().unwrap() as usize,
        std::thread::available_parallelism().unwrap().get()
    );
}

#[test]
fn unknown_scenario_is_one_clear_line() {
    let err = one_line_error(&["sim", "--scenario", "flocking"]);
    assert!(err.contains("unknown scenario `flocking`"), "{err}");
}

#[test]
fn bad_scenario_file_names_file_and_field() {
    let dir = std::env::temp_dir().join(format!("swarmtwin-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    let text = include_str!("../../scenarios/homing.toml").replace("[8, 7]", "[8, 70]");
    std::fs::File::create(&path)
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    let p = path.to_str().unwrap();
    let err = one_line_error(&["sim", "--scenario", p]);
    assert!(
        err.contains(p) && err.contains("entities.cells[1]"),
        "{err}"
    );

    std::fs::write(&path, "name = \"x\"\n[grid\n").unwrap();
    let err = one_line_error(&["sim", "--scenario", p]);
    assert!(err.contains(p), "{err}");

    let err = one_line_error(&[
        "sim",
        "--scenario",
        dir.join("missing.toml").to_str().unwrap(),
    ]);
    assert!(err.contains("missing.toml"), "{err}");
}

#[test]
fn bad_flags_are_one_clear_line() {
    let err = one_line_error(&["sim", "--scenario", "homing", "--episodes", "zero"]);
    assert!(err.contains("--episodes"), "{err}");
    one_line_error(&["sim", "--scenario", "homing", "--frobnicate"]);
    one_line_error(&["sim", "--scenario", "homing", "--epsilon", "2"]);
    one_line_error(&["sim"]);
    one_line_error(&["bench", "everything"]);
    one_line_error(&["no-such-command"]);
}

#[test]
fn node_commands_refuse_bad_settings_before_opening_dds() {
    let err = one_line_error(&["observe", "--out", "x", "--topics", "cf*/pose"]);
    assert!(
        err.contains("cf*/pose") && err.contains("start with `/`"),
        "{err}"
    );
    let err = one_line_error(&["twin", "--namespace", "twin"]);
    assert!(err.contains("namespace `twin`"), "{err}");
    // replay needs a bag or --live.
    one_line_error(&["replay", "--model", "m"]);
    let err = one_line_error(&[
        "replay",
        "--model",
        "/no/such/model",
        "--bag",
        "/no/such/bag",
    ]);
    assert!(err.contains("/no/such/model"), "{err}");
}

/// A tiny training run writes a complete model folder, and `--resume` continues it
/// to the same place as a straight run.
#[test]
fn train_expert_writes_a_model_and_resumes() {
    let dir = temp_dir("train");
    let straight = dir.join("straight");
    let out = swarmtwin(&[
        "train-expert",
        "--scenario",
        "homing",
        "--episodes",
        "128",
        "--seed",
        "3",
        "--out",
        straight.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let report: Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(report["episodes"], 128);
    for file in [
        "card.json",
        "actor.bpk",
        "training_curve.csv",
        "training_curve.png",
        "checkpoint/state.json",
    ] {
        assert!(straight.join(file).is_file(), "{file} missing");
    }
    let csv = std::fs::read_to_string(straight.join("training_curve.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 128 / 32);

    // Half the run, then resume to the full budget.
    let split = dir.join("split");
    let half = swarmtwin(&[
        "train-expert",
        "--scenario",
        "homing",
        "--episodes",
        "64",
        "--seed",
        "3",
        "--out",
        split.to_str().unwrap(),
    ]);
    assert!(half.status.success(), "{}", stderr(&half));
    let again = swarmtwin(&[
        "train-expert",
        "--scenario",
        "homing",
        "--episodes",
        "64",
        "--seed",
        "3",
        "--out",
        split.to_str().unwrap(),
    ]);
    assert_eq!(
        again.status.code(),
        Some(1),
        "an existing run must not be overwritten"
    );
    assert!(stderr(&again).contains("--resume"), "{}", stderr(&again));
    let rest = swarmtwin(&[
        "train-expert",
        "--scenario",
        "homing",
        "--episodes",
        "128",
        "--resume",
        split.to_str().unwrap(),
    ]);
    assert!(rest.status.success(), "{}", stderr(&rest));

    let eval = |model: &std::path::Path| -> Value {
        let out = swarmtwin(&[
            "eval",
            "--model",
            model.to_str().unwrap(),
            "--scenario",
            "homing",
            "--episodes",
            "20",
            "--json",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        serde_json::from_str(&stdout(&out)).unwrap()
    };
    let (a, b) = (eval(&straight), eval(&split));
    assert_eq!(
        a["returns"], b["returns"],
        "resumed run differs from the straight one"
    );
    for key in [
        "mean_return",
        "normalized",
        "random_mean_return",
        "expert_mean_return",
        "returns",
    ] {
        assert!(a.get(key).is_some(), "{key} missing from eval --json");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every shipped expert closes at least 90% of the gap from the random swarm to
/// the scripted one over 200 random-start episodes.
#[test]
fn shipped_experts_close_the_gap_to_scripted() {
    for scenario in ["aggregation", "homing", "obstacle_avoidance"] {
        let model = format!(
            "{}/../models/experts/{scenario}",
            env!("CARGO_MANIFEST_DIR")
        );
        let out = swarmtwin(&[
            "eval",
            "--model",
            &model,
            "--scenario",
            scenario,
            "--episodes",
            "200",
            "--seed",
            "4",
            "--json",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let eval: Value = serde_json::from_str(&stdout(&out)).unwrap();
        let expert = eval["mean_return"].as_f64().unwrap();
        let random = eval["random_mean_return"].as_f64().unwrap();
        let scripted = sim_json(scenario, "scripted")["mean_return"]
            .as_f64()
            .unwrap();
        let closed = (expert - random) / (scripted - random);
        assert!(
            closed >= 0.9,
            "{scenario}: expert {expert}, scripted {scripted}, random {random}"
        );
    }
}

#[test]
fn a_model_for_another_scenario_is_refused() {
    let model = format!("{}/../models/experts/homing", env!("CARGO_MANIFEST_DIR"));
    let err = one_line_error(&["eval", "--model", &model, "--scenario", "aggregation"]);
    assert!(err.contains("trained on scenario `homing`"), "{err}");
    let err = one_line_error(&[
        "eval",
        "--model",
        "/nonexistent/model",
        "--scenario",
        "aggregation",
    ]);
    assert!(err.contains("/nonexistent/model"), "{err}");
}

/// The swarm node refuses bad settings before it opens any DDS socket.
#[test]
fn swarm_refuses_bad_settings() {
    let err = one_line_error(&["swarm", "--controller", "no/such/model"]);
    assert!(err.contains("no/such/model"), "{err}");
    let err = one_line_error(&["swarm", "--time-scale", "0"]);
    assert!(err.contains("time-scale") || err.contains("0.01"), "{err}");
    let err = one_line_error(&["swarm", "--epsilon", "2"]);
    assert!(err.contains("probability"), "{err}");
    let out = std::process::Command::new(swarm_e2e::swarmtwin_bin())
        .args(["swarm", "--episodes", "1"])
        .env("ROS_DOMAIN_ID", "seven")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("ROS_DOMAIN_ID") && err.contains("0 to 232"),
        "{err}"
    );
}

/// Found by the `model_card` fuzz target: a card whose sizes disagree with the
/// record it sits beside was loaded, and inference then panicked in the backend.
#[test]
fn a_card_that_misdescribes_its_network_is_refused() {
    let dir = temp_dir("bad-card");
    let src =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/experts/aggregation");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(src.join("actor.bpk"), dir.join("actor.bpk")).unwrap();
    let mut card: Value =
        serde_json::from_str(&std::fs::read_to_string(src.join("card.json")).unwrap()).unwrap();
    card["observation"]["dim"] = Value::from(11);
    std::fs::write(dir.join("card.json"), card.to_string()).unwrap();
    let err = one_line_error(&[
        "eval",
        "--model",
        dir.to_str().unwrap(),
        "--scenario",
        "aggregation",
        "--episodes",
        "2",
    ]);
    assert!(err.contains("observation dim 11"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
