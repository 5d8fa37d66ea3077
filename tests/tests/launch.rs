//! The launchers a lab runs: `launch_scripts/pipeline.sh` chains the observer
//! (stopping by itself once the swarm goes quiet), the reconstruction node and
//! a replay of the model that node announces, and ends with the report.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Read as _;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use swarm_e2e::{path_str, swarmtwin_bin, temp_dir, test_domain};

#[test]
fn the_shell_launcher_runs_observe_reconstruct_replay_to_a_report() {
    let scratch = temp_dir("launcher");
    std::fs::create_dir_all(&scratch).unwrap();
    let out = scratch.join("run");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../launch_scripts/pipeline.sh");
    let mut child = Command::new("sh")
        .arg(script)
        .env("SWARMTWIN", swarmtwin_bin())
        .env("ROS_DOMAIN_ID", test_domain(21).to_string())
        .env("SCENARIO", "aggregation")
        .env("EPISODES", "3")
        .env("TIME_SCALE", "400")
        .env("IDLE", "2")
        .env("TRAIN_EPISODES", "64")
        .env("REPLAY_EPISODES", "1")
        .env("OUT", path_str(&out))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The observer must stop by itself once the swarm has flown: a launcher
    // that waits for ctrl-c never gets here.
    let deadline = Instant::now() + Duration::from_secs(240);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            child.kill().unwrap();
            panic!("pipeline.sh still running after 240 s");
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let (mut stdout, mut stderr) = (String::new(), String::new());
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert!(status.success(), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("flying the model announced on /reconstruct/model"),
        "the replay flew what the node announced: {stderr}"
    );
    let model = std::fs::canonicalize(out.join("model")).unwrap();
    assert!(
        stderr.contains(path_str(&model)),
        "the announced folder is the launcher's model: {stderr}"
    );
    assert!(model.join("card.json").is_file());
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report/report.json")).unwrap())
            .unwrap();
    assert_eq!(report["episodes"], 1, "one replayed episode: {report}");
    assert_eq!(
        std::fs::canonicalize(report["model"].as_str().unwrap()).unwrap(),
        model,
        "the report names the announced model"
    );
    assert!(stdout.contains("report:"), "{stdout}");
    std::fs::remove_dir_all(&scratch).unwrap();
}
