//! A reconstruction killed with SIGKILL mid-run and continued with `--resume`
//! ends with the same model as one that was never interrupted: the same training
//! curve and the same evaluation, return for return.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use swarm_e2e::{demos_pool, interrupt, json, one_line_error, swarmtwin_bin, temp_dir};

#[test]
fn killed_reconstruction_resumes_to_the_same_model() {
    let dir = temp_dir("resume");
    let bag = dir.join("pool");
    demos_pool("homing", 20, 3, &bag);
    let run = |out: &std::path::Path| -> Vec<String> {
        [
            "reconstruct",
            "--bag",
            bag.to_str().unwrap(),
            "--scenario",
            "homing",
            "--episodes",
            "1200",
            "--seed",
            "5",
            "--checkpoint-every-s",
            "0.5",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let whole = dir.join("whole");
    let args = run(&whole);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let straight = json(&args);

    // The same run, killed once its first checkpoint is on disk.
    let cut = dir.join("cut");
    let args = run(&cut);
    let mut child = Command::new(swarmtwin_bin())
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while !cut.join("checkpoint").join("magail.json").exists() {
        assert!(Instant::now() < deadline, "no checkpoint appeared");
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before a checkpoint"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    assert!(
        !cut.join("card.json").exists(),
        "killed too late to test anything"
    );
    let words: Vec<&str> = args.iter().map(String::as_str).collect();
    let err = one_line_error(&words);
    assert!(err.contains("--resume"), "{err}");
    let resumed = json(&["reconstruct", "--resume", cut.to_str().unwrap(), "--json"]);
    assert_eq!(resumed["episodes"], straight["episodes"]);
    assert_eq!(resumed["selected_episode"], straight["selected_episode"]);
    // Burn records carry random parameter ids, so the files differ; what the
    // networks compute must not: the same 50 episodes, return for return, and
    // the same training curve (but for wall time).
    let eval = |d: &std::path::Path| -> Value {
        json(&[
            "eval",
            "--model",
            d.to_str().unwrap(),
            "--scenario",
            "homing",
            "--episodes",
            "50",
            "--json",
        ])["returns"]
            .clone()
    };
    assert_eq!(eval(&cut), eval(&whole));
    let curve = |d: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(d.join("training_curve.csv"))
            .unwrap()
            .lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f.remove(1);
                f.join(",")
            })
            .collect()
    };
    assert_eq!(curve(&cut), curve(&whole));

    // Ctrl-C instead: the run saves a checkpoint after the iteration in progress,
    // says how to continue, and continues to the same curve.
    let stopped = dir.join("stopped");
    let args = run(&stopped);
    let child = Command::new(swarmtwin_bin())
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while !stopped.join("checkpoint").join("magail.json").exists() {
        assert!(Instant::now() < deadline, "no checkpoint appeared");
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = interrupt(child, Duration::from_secs(60));
    let said = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{said}");
    assert!(
        said.contains("interrupted after") && said.contains("--resume"),
        "{said}"
    );
    assert!(!stopped.join("card.json").exists(), "{said}");
    json(&[
        "reconstruct",
        "--resume",
        stopped.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(curve(&stopped), curve(&whole));

    let err = one_line_error(&["reconstruct", "--resume", whole.to_str().unwrap()]);
    assert!(err.contains("nothing to resume"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The same for `train-expert`: killed with SIGKILL after its first checkpoint,
/// resumed, it evaluates return for return like a run that was never stopped.
#[test]
fn killed_expert_training_resumes_to_the_same_model() {
    let dir = temp_dir("resume-expert");
    let args = |out: &std::path::Path| -> Vec<String> {
        [
            "train-expert",
            "--scenario",
            "homing",
            "--episodes",
            "2048",
            "--seed",
            "7",
            "--checkpoint-every-s",
            "0.5",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let whole = dir.join("whole");
    let a = args(&whole);
    json(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let cut = dir.join("cut");
    let a = args(&cut);
    let mut child = Command::new(swarmtwin_bin())
        .args(&a)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while !cut.join("checkpoint").join("state.json").exists() {
        assert!(Instant::now() < deadline, "no checkpoint appeared");
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before a checkpoint"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    assert!(
        !cut.join("card.json").exists(),
        "killed too late to test anything"
    );
    json(&[
        "train-expert",
        "--scenario",
        "homing",
        "--episodes",
        "2048",
        "--resume",
        cut.to_str().unwrap(),
        "--json",
    ]);
    let eval = |model: &std::path::Path| -> Value {
        json(&[
            "eval",
            "--model",
            model.to_str().unwrap(),
            "--scenario",
            "homing",
            "--episodes",
            "30",
            "--json",
        ])
    };
    let (a, b) = (eval(&whole), eval(&cut));
    assert_eq!(
        a["returns"], b["returns"],
        "resumed run differs from the straight one"
    );
    // Every column of the training curve but the wall clock.
    let columns = |d: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(d.join("training_curve.csv"))
            .unwrap()
            .lines()
            .map(|l| {
                let mut cols: Vec<&str> = l.split(',').collect();
                cols.remove(1);
                cols.join(",")
            })
            .collect()
    };
    assert_eq!(columns(&whole), columns(&cut), "training curves differ");
    let _ = std::fs::remove_dir_all(&dir);
}
