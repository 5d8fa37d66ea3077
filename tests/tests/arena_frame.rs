//! An arena laid out as Crazyswarm2 lays it out, centred on the origin
//! (`[motion] arena_origin_m = [-1.5, -1.5]`): a pool recorded there, a model
//! learned from it, and the twin and replay flying it, all in that frame. The
//! replay's start cells are matched only if the twin's poses, the replay's
//! cells and the bag's cells agree on where each cell is.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use swarm_e2e::{
    centred_scenario, interrupt, json, node_command, path_str as s, spawn_node, stderr,
    stdout_json as parse, temp_dir, test_domain, topic_summary as topic,
};

#[test]
fn a_centred_arena_is_recorded_learned_and_replayed_in_its_own_frame() {
    let dir = temp_dir("arena-frame");
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = centred_scenario(&dir);
    let (bag, model) = (dir.join("pool"), dir.join("model"));
    let pool = json(&[
        "demos",
        "--scenario",
        s(&scenario),
        "--policy",
        "scripted",
        "--count",
        "4",
        "--seed",
        "2",
        "--out",
        s(&bag),
        "--json",
    ]);
    assert_eq!(pool["episodes"], 4);
    // Every pose lies in the centred arena, and the bag reads back whole.
    let check = json(&[
        "bag",
        "check",
        s(&bag),
        "--scenario",
        s(&scenario),
        "--json",
    ]);
    assert_eq!(check["demonstrations"], 4, "{check}");
    assert_eq!(check["quality"]["off_arena"], 0, "{check}");
    assert_eq!(
        check["quality"]["warnings"],
        serde_json::json!([]),
        "{check}"
    );
    // The same poses read with the corner at the origin fall off the arena.
    let at_zero = swarm_e2e::swarmtwin(&["bag", "check", s(&bag), "--scenario", "aggregation"]);
    assert!(!at_zero.status.success());
    assert!(
        stderr(&at_zero).contains("off the arena"),
        "{}",
        stderr(&at_zero)
    );

    json(&[
        "reconstruct",
        "--bag",
        s(&bag),
        "--scenario",
        s(&scenario),
        "--algo",
        "bc",
        "--out",
        s(&model),
        "--json",
    ]);

    let domain = test_domain(41);
    let twin = spawn_node(
        domain,
        &["twin", "--scenario", s(&scenario), "--time-scale", "200"],
    );
    let session = dir.join("session");
    let recorder = spawn_node(
        domain,
        &[
            "observe",
            "--out",
            s(&session),
            "--topics",
            "/twin/cf1/pose",
            "--json",
            "--quiet",
        ],
    );
    std::thread::sleep(Duration::from_secs(2));
    let replay = node_command(
        domain,
        &[
            "replay",
            "--model",
            s(&model),
            "--bag",
            s(&bag),
            "--scenario",
            s(&scenario),
            "--episodes",
            "1",
            "--time-scale",
            "200",
            "--out",
            s(&dir.join("report")),
            "--json",
            "--quiet",
        ],
    )
    .output()
    .unwrap();
    let report = parse(&replay);
    assert_eq!(report["per_episode"][0]["start_matched"], true, "{report}");
    assert_eq!(report["metrics"].as_array().unwrap().len(), 50);
    std::thread::sleep(Duration::from_secs(1));
    let heard = parse(&interrupt(recorder, Duration::from_secs(20)));
    assert!(
        topic(&heard, "/twin/cf1/pose")["messages"]
            .as_u64()
            .unwrap()
            > 100,
        "{heard}"
    );
    let twin_out = interrupt(twin, Duration::from_secs(10));
    assert!(twin_out.status.success(), "{}", stderr(&twin_out));
    // The twin kept every drone inside the centred arena: no goal was clamped
    // to a geofence elsewhere.
    assert!(
        stderr(&twin_out).contains("(0 clamped)"),
        "{}",
        stderr(&twin_out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
