//! Helpers for swarmtwin's end-to-end tests: find (building if needed) the
//! `swarmtwin` binary of this checkout and run it as a user would.
//!
//! Test support only: a panic here is how a test reports a broken setup.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The `swarmtwin` binary of the same profile as the running test, built once per
/// test process with the cargo that is running the tests.
pub fn swarmtwin_bin() -> PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let exe = std::env::current_exe().expect("test executable path");
        // target/<profile>/deps/<test> -> target/<profile>
        let profile_dir = exe
            .parent()
            .and_then(|deps| deps.parent())
            .expect("target/<profile>/deps layout")
            .to_path_buf();
        let release = profile_dir.file_name().is_some_and(|n| n == "release");
        let target_dir = profile_dir.parent().expect("target dir").to_path_buf();
        let mut build = Command::new(env!("CARGO"));
        build
            .args([
                "build",
                "--quiet",
                "-p",
                "swarm_nodes",
                "--bin",
                "swarmtwin",
            ])
            .env("CARGO_TARGET_DIR", &target_dir)
            .current_dir(env!("CARGO_MANIFEST_DIR"));
        if release {
            build.arg("--release");
        }
        if std::env::var_os("SWARMTWIN_OFFLINE").is_some() {
            build.arg("--offline");
        }
        let status = build.status().expect("running cargo build for swarmtwin");
        assert!(status.success(), "cargo build of swarmtwin failed");
        profile_dir.join(format!("swarmtwin{}", std::env::consts::EXE_SUFFIX))
    })
    .clone()
}

/// Runs `swarmtwin` with `args` and returns its output.
pub fn swarmtwin(args: &[&str]) -> Output {
    Command::new(swarmtwin_bin())
        .args(args)
        .output()
        .expect("running swarmtwin")
}

/// The output's stdout as text.
pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The output's stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Runs `swarmtwin args` expecting failure: exit 1, exactly one line on stderr,
/// no panic. Returns that line.
pub fn one_line_error(args: &[&str]) -> String {
    let out = swarmtwin(args);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
    let err = stderr(&out);
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?} printed:\n{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// A fresh scratch folder for one test (removed first if left over).
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("swarmtwin-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}
