//! Bags from the command line: `demos` writes one, `bag info` and `bag check`
//! describe it, `eval --init dataset` starts from it, and every bad bag is one
//! clear line of error with exit 1.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;
use swarm_e2e::{json, one_line_error, stdout, swarmtwin, temp_dir};

#[test]
fn demos_info_check_and_dataset_starts() {
    let dir = temp_dir("bags-demos");
    let bag = dir.join("pool");
    let b = bag.to_str().unwrap();
    let made = json(&[
        "demos",
        "--scenario",
        "aggregation",
        "--policy",
        "scripted",
        "--count",
        "4",
        "--seed",
        "2",
        "--out",
        b,
        "--json",
    ]);
    assert_eq!(made["episodes"], 4);
    let info = json(&["bag", "info", b, "--json"]);
    assert_eq!(info["messages"], made["messages"]);
    let topics: Vec<&str> = info["topics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["topic"].as_str().unwrap())
        .collect();
    assert_eq!(
        topics,
        [
            "/arena/entities",
            "/arena/episode",
            "/cf1/pose",
            "/cf2/pose",
            "/cf3/pose"
        ]
    );
    let table = stdout(&swarmtwin(&["bag", "info", b]));
    assert!(
        table.contains("Topic: /cf1/pose | Type: geometry_msgs/msg/PoseStamped"),
        "{table}"
    );

    let check = json(&["bag", "check", b, "--scenario", "aggregation", "--json"]);
    assert_eq!(check["demonstrations"], 4);
    assert_eq!(check["quality"]["jumps"], 0);
    assert_eq!(check["quality"]["gaps"].as_array().unwrap().len(), 0);

    // The recorded episodes' returns, replayed from their own initial states.
    let eval = json(&[
        "eval",
        "--model",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../models/experts/aggregation"),
        "--scenario",
        "aggregation",
        "--init",
        "dataset",
        "--bag",
        b,
        "--episodes",
        "4",
        "--json",
    ]);
    assert_eq!(eval["init"], "dataset");
    assert_eq!(eval["returns"].as_array().unwrap().len(), 4);

    // Never overwrite a recording.
    let err = one_line_error(&[
        "demos",
        "--scenario",
        "aggregation",
        "--count",
        "1",
        "--out",
        b,
    ]);
    assert!(err.contains("already exists"), "{err}");
    // Another scenario's expert is refused before anything is written.
    let other = dir.join("other");
    let err = one_line_error(&[
        "demos",
        "--scenario",
        "homing",
        "--policy",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../models/experts/aggregation"),
        "--count",
        "1",
        "--out",
        other.to_str().unwrap(),
    ]);
    assert!(err.contains("trained on scenario `aggregation`"), "{err}");
    assert!(!other.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_bags_are_one_clear_line() {
    let dir = temp_dir("bags-bad");
    let bag = dir.join("good");
    let b = bag.to_str().unwrap();
    json(&[
        "demos",
        "--scenario",
        "homing",
        "--policy",
        "random",
        "--count",
        "1",
        "--out",
        b,
        "--json",
    ]);
    let mcap = bag.join("good_0.mcap");
    let bytes = std::fs::read(&mcap).unwrap();

    let truncated = dir.join("truncated.mcap");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let mut flipped = bytes.clone();
    flipped[300] ^= 0x40;
    let crc = dir.join("crc.mcap");
    std::fs::write(&crc, &flipped).unwrap();
    let text = dir.join("text.mcap");
    std::fs::write(&text, "not a bag").unwrap();
    let broken = dir.join("broken");
    std::fs::create_dir_all(&broken).unwrap();
    std::fs::copy(&mcap, broken.join("good_0.mcap")).unwrap();
    std::fs::write(
        broken.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: x\n",
    )
    .unwrap();
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let readme = dir.join("README.txt");
    std::fs::write(&readme, "hi").unwrap();

    for (path, says) in [
        (&truncated, "truncated.mcap"),
        (&crc, "crc.mcap"),
        (&text, "text.mcap"),
        (&broken, "metadata.yaml"),
        (&empty, "neither metadata.yaml nor any .mcap"),
        (&readme, "not a .mcap file"),
        (&dir.join("missing"), "no such file"),
    ] {
        let p = path.to_str().unwrap();
        let err = one_line_error(&["bag", "info", p]);
        assert!(err.contains(says), "bag info {p}: {err}");
        let err = one_line_error(&["bag", "check", p, "--scenario", "homing"]);
        assert!(err.contains(says), "bag check {p}: {err}");
    }
    // A bag without robot poses, and a pattern without a `*`.
    let err = one_line_error(&[
        "bag",
        "check",
        b,
        "--scenario",
        "homing",
        "--topics",
        "/robot*/odom",
    ]);
    assert!(err.contains("no robot poses found"), "{err}");
    let err = one_line_error(&[
        "bag",
        "check",
        b,
        "--scenario",
        "homing",
        "--topics",
        "/cf1/pose",
    ]);
    assert!(err.contains("exactly one `*`"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bags in, a model out: a short MA-GAIL reconstruction from a recorded pool
/// writes a model folder that `eval` accepts for its scenario and refuses for
/// another.
#[test]
fn reconstruct_writes_a_model_from_bags() {
    let dir = temp_dir("bags-reconstruct");
    let bag = dir.join("pool");
    let model = dir.join("model");
    json(&[
        "demos",
        "--scenario",
        "homing",
        "--policy",
        "expert",
        "--count",
        "20",
        "--seed",
        "1",
        "--out",
        bag.to_str().unwrap(),
        "--json",
    ]);
    let r = json(&[
        "reconstruct",
        "--bag",
        bag.to_str().unwrap(),
        "--scenario",
        "homing",
        "--episodes",
        "320",
        "--demos",
        "20",
        "--seed",
        "2",
        "--out",
        model.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(r["demos"], 20);
    assert_eq!(r["episodes"], 320);
    for file in [
        "card.json",
        "actor.bpk",
        "training_curve.csv",
        "training_curve.png",
    ] {
        assert!(model.join(file).is_file(), "{file} missing");
    }
    let card: Value =
        serde_json::from_str(&std::fs::read_to_string(model.join("card.json")).unwrap()).unwrap();
    assert_eq!(card["algorithm"], "ma-gail");
    json(&[
        "eval",
        "--model",
        model.to_str().unwrap(),
        "--scenario",
        "homing",
        "--episodes",
        "10",
        "--json",
    ]);
    let err = one_line_error(&[
        "eval",
        "--model",
        model.to_str().unwrap(),
        "--scenario",
        "aggregation",
    ]);
    assert!(err.contains("trained on scenario `homing`"), "{err}");
    let err = one_line_error(&[
        "reconstruct",
        "--bag",
        bag.to_str().unwrap(),
        "--scenario",
        "homing",
        "--episodes",
        "32",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(err.contains("already holds a model"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The baselines from the CLI: BC writes per-agent networks, PS-AIRL a shared
/// actor; both evaluate, and BC's swarm flies nearer the demonstrations than the
/// random swarm (`eval --bag` measures it). A config with an unknown field is
/// refused by name.
#[test]
fn reconstruct_baselines_and_configs() {
    let dir = temp_dir("bags-baselines");
    let bag = dir.join("pool");
    json(&[
        "demos",
        "--scenario",
        "homing",
        "--count",
        "30",
        "--seed",
        "4",
        "--out",
        bag.to_str().unwrap(),
        "--json",
    ]);
    let bc = dir.join("bc");
    let r = json(&[
        "reconstruct",
        "--bag",
        bag.to_str().unwrap(),
        "--scenario",
        "homing",
        "--algo",
        "bc",
        "--out",
        bc.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(r["algo"], "bc");
    let card: Value =
        serde_json::from_str(&std::fs::read_to_string(bc.join("card.json")).unwrap()).unwrap();
    assert_eq!(card["algorithm"], "bc");
    assert_eq!(card["network"]["per_agent"], true);
    assert_eq!(card["training"]["final_return"], Value::Null);
    let e = json(&[
        "eval",
        "--model",
        bc.to_str().unwrap(),
        "--scenario",
        "homing",
        "--episodes",
        "30",
        "--init",
        "dataset",
        "--bag",
        bag.to_str().unwrap(),
        "--json",
    ]);
    let d = &e["feature_distance"];
    assert!(
        d["model"].as_f64().unwrap() < d["random"].as_f64().unwrap() / 2.0,
        "{d}"
    );
    let airl = dir.join("airl");
    let r = json(&[
        "reconstruct",
        "--bag",
        bag.to_str().unwrap(),
        "--scenario",
        "homing",
        "--algo",
        "ps-airl",
        "--episodes",
        "128",
        "--out",
        airl.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(r["episodes"], 128);
    json(&[
        "eval",
        "--model",
        airl.to_str().unwrap(),
        "--scenario",
        "homing",
        "--episodes",
        "10",
        "--json",
    ]);
    let config = dir.join("bad.toml");
    std::fs::write(&config, "disc_lr = 1e-4\nwarm_up = 3\n").unwrap();
    let err = one_line_error(&[
        "reconstruct",
        "--bag",
        bag.to_str().unwrap(),
        "--scenario",
        "homing",
        "--config",
        config.to_str().unwrap(),
        "--out",
        dir.join("m").to_str().unwrap(),
    ]);
    assert!(err.contains("warm_up") && err.contains("bad.toml"), "{err}");
    let m = dir.join("m");
    let with = |extra: &[&str]| {
        let mut args = vec![
            "reconstruct",
            "--bag",
            bag.to_str().unwrap(),
            "--scenario",
            "homing",
            "--out",
            m.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        one_line_error(&args)
    };
    std::fs::write(&config, "disc_lr = -1.0\n").unwrap();
    let err = with(&["--config", config.to_str().unwrap()]);
    assert!(err.contains("disc_lr") && err.contains("positive"), "{err}");
    std::fs::write(&config, "disc_steps = \"many\"\n").unwrap();
    let err = with(&["--config", config.to_str().unwrap()]);
    assert!(err.contains("line 1"), "{err}");
    let err = with(&["--demos", "0"]);
    assert!(err.contains("--demos"), "{err}");
    let err = with(&["--bag", bag.to_str().unwrap()]);
    assert!(err.contains("given twice"), "{err}");
    assert!(!m.exists(), "a refused run left {}", m.display());
    // An experiment never writes over another's results.
    let results = dir.join("results");
    std::fs::create_dir_all(&results).unwrap();
    std::fs::write(results.join("results.json"), "{}").unwrap();
    let err = one_line_error(&[
        "experiment",
        "paper",
        "--quick",
        "--out",
        results.to_str().unwrap(),
    ]);
    assert!(err.contains("already holds an experiment"), "{err}");
    let err = one_line_error(&[
        "experiment",
        "sweep",
        "--scenarios",
        "homing,homing",
        "--out",
        dir.join("r2").to_str().unwrap(),
    ]);
    assert!(err.contains("twice"), "{err}");
    assert!(!dir.join("r2").exists());
    let err = one_line_error(&[
        "experiment",
        "zoo",
        "--scenarios",
        "homing",
        "--controllers",
        "sweeper",
        "--out",
        dir.join("r3").to_str().unwrap(),
    ]);
    assert!(
        err.contains("sweeper") && err.contains("none of the chosen scenarios"),
        "{err}"
    );
    assert!(!dir.join("r3").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A learner with memory cues from the command line: the wanderer's bag,
/// `reconstruct --memory`, a card that lists the cues, and `eval` and `sim`
/// flying the model in the scenario as it is (without cues). A cue that does
/// not exist is refused by name.
#[test]
fn reconstruct_with_memory_cues() {
    let dir = temp_dir("bags-memory");
    let bag = dir.join("pool");
    let b = bag.to_str().unwrap();
    json(&[
        "demos",
        "--scenario",
        "obstacle_avoidance",
        "--policy",
        "wanderer",
        "--count",
        "20",
        "--seed",
        "3",
        "--out",
        b,
        "--json",
    ]);
    let model = dir.join("bc");
    let m = model.to_str().unwrap();
    json(&[
        "reconstruct",
        "--bag",
        b,
        "--scenario",
        "obstacle_avoidance",
        "--algo",
        "bc",
        "--memory",
        "visited,last_move,visited",
        "--out",
        m,
        "--json",
    ]);
    let card: Value =
        serde_json::from_str(&std::fs::read_to_string(model.join("card.json")).unwrap()).unwrap();
    assert_eq!(
        card["observation"]["memory"],
        serde_json::json!(["visited", "last_move"])
    );
    let plain: Value = card["observation"]["dim"].clone();
    assert_eq!(plain.as_u64().unwrap(), 2 * (3 + 3) + 4 + 5);
    assert!(
        card["observation"]["layout"]
            .as_str()
            .unwrap()
            .contains("last_move"),
        "{card}"
    );
    let e = json(&[
        "eval",
        "--model",
        m,
        "--scenario",
        "obstacle_avoidance",
        "--episodes",
        "10",
        "--init",
        "dataset",
        "--bag",
        b,
        "--json",
    ]);
    assert!(e["mean_return"].as_f64().unwrap().is_finite(), "{e}");
    let s = json(&[
        "sim",
        "--scenario",
        "obstacle_avoidance",
        "--policy",
        m,
        "--episodes",
        "5",
        "--json",
    ]);
    assert!(s["mean_return"].as_f64().unwrap().is_finite(), "{s}");
    let out = swarmtwin(&[
        "reconstruct",
        "--bag",
        b,
        "--scenario",
        "obstacle_avoidance",
        "--memory",
        "heading",
        "--out",
        dir.join("x").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("`heading` is not a memory cue"), "{err}");
    assert!(err.contains("visited, time, last_move"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
