//! Helpers for swarmtwin's end-to-end tests: find (building if needed) the
//! `swarmtwin` binary of this checkout and run it as a user would.
//!
//! Test support only: a panic here is how a test reports a broken setup.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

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
            .args(["build", "--quiet", "-p", "swarmtwin", "--bin", "swarmtwin"])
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

/// Runs `swarmtwin args`, expecting success, and parses its stdout as JSON.
pub fn json(args: &[&str]) -> serde_json::Value {
    let out = swarmtwin(args);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    serde_json::from_str(&stdout(&out)).unwrap()
}

/// Records a pool of `count` episodes of the shipped expert in `scenario` from
/// `seed` as a bag at `out` (`swarmtwin demos`); returns its JSON summary.
pub fn demos_pool(
    scenario: &str,
    count: u32,
    seed: u64,
    out: &std::path::Path,
) -> serde_json::Value {
    json(&[
        "demos",
        "--scenario",
        scenario,
        "--count",
        &count.to_string(),
        "--seed",
        &seed.to_string(),
        "--out",
        path_str(out),
        "--json",
    ])
}

/// A DDS domain of its own for one test (`base` tells tests apart; the process id
/// tells concurrent runs apart), 100 to 229.
pub fn test_domain(base: u16) -> u16 {
    100 + (base * 13 + (std::process::id() % 97) as u16) % 130
}

/// A `swarmtwin` command on DDS domain `domain`, discovery kept on loopback
/// (as `demo` starts its nodes), stdout and stderr piped.
pub fn node_command(domain: u16, args: &[&str]) -> Command {
    let mut cmd = swarm_proc::node_command(&swarmtwin_bin(), domain, args);
    cmd.stderr(Stdio::piped());
    cmd
}

/// Starts a `swarmtwin` node in the background (see [`node_command`]).
pub fn spawn_node(domain: u16, args: &[&str]) -> Child {
    node_command(domain, args)
        .spawn()
        .expect("starting swarmtwin")
}

/// Sends SIGINT (as ctrl-c does) and collects the node's output; kills it after
/// `wait`.
pub fn interrupt(child: Child, wait: Duration) -> Output {
    let mut child = child;
    let name = format!("node {}", child.id());
    if let Err(e) = swarm_proc::interrupt(&name, &mut child, wait) {
        panic!("{e}");
    }
    child
        .wait_with_output()
        .expect("collecting a node's output")
}

/// A node whose stderr is read line by line as it runs, so a test can wait for
/// what it says (`observe: recording /cf1/pose`, say) instead of guessing a delay.
pub struct Watched {
    child: Child,
    lines: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
    reader: Option<std::thread::JoinHandle<()>>,
}

/// Starts a node (see [`node_command`]) and watches its stderr.
pub fn spawn_watched(domain: u16, args: &[&str]) -> Watched {
    let mut child = spawn_node(domain, args);
    let stderr = child.stderr.take().expect("piped stderr");
    let lines = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let sink = lines.clone();
    let reader = std::thread::spawn(move || {
        use std::io::BufRead as _;
        for line in std::io::BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
        {
            sink.lock().unwrap().push(line);
        }
    });
    Watched {
        child,
        lines,
        reader: Some(reader),
    }
}

impl Watched {
    /// Waits until a stderr line contains `needle`; panics after `timeout`.
    pub fn wait_for(&self, needle: &str, timeout: Duration) {
        let until = Instant::now() + timeout;
        while !self
            .lines
            .lock()
            .unwrap()
            .iter()
            .any(|l| l.contains(needle))
        {
            assert!(
                Instant::now() < until,
                "no `{needle}` on stderr after {timeout:?}:\n{}",
                self.stderr()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Its stderr so far.
    pub fn stderr(&self) -> String {
        self.lines.lock().unwrap().join("\n")
    }

    /// SIGINT, then its output (stderr as watched).
    pub fn interrupt(mut self, wait: Duration) -> Output {
        let child = std::mem::replace(
            &mut self.child,
            Command::new("true").spawn().expect("a placeholder process"),
        );
        let mut out = interrupt(child, wait);
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
        out.stderr = self.stderr().into_bytes();
        out
    }

    /// SIGKILL, and wait for it.
    pub fn kill(mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The entry for `name` in the `topics` list of an `observe --json` summary.
pub fn topic_summary<'a>(summary: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    summary["topics"]
        .as_array()
        .and_then(|t| t.iter().find(|t| t["topic"] == name))
        .unwrap_or_else(|| panic!("{name} not in {summary}"))
}

/// A path as the `&str` a command line takes.
pub fn path_str(p: &std::path::Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

/// The JSON object a successful command printed on stdout; panics with its
/// stderr if it failed.
pub fn stdout_json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", stderr(out));
    serde_json::from_str(stdout(out).trim()).unwrap_or_else(|e| panic!("{e}: {}", stdout(out)))
}

/// The built-in aggregation scenario with its arena centred on the origin, as
/// Crazyswarm2 lays it out (`[motion] arena_origin_m = [-1.5, -1.5]`), written
/// as `dir/centred.toml`.
pub fn centred_scenario(dir: &std::path::Path) -> PathBuf {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("scenarios/aggregation.toml"))
        .expect("reading scenarios/aggregation.toml");
    let text = text.replace("name = \"aggregation\"", "name = \"aggregation_centred\"");
    let path = dir.join("centred.toml");
    std::fs::write(
        &path,
        format!("{text}\n[motion]\narena_origin_m = [-1.5, -1.5]\n"),
    )
    .expect("writing the centred scenario");
    path
}
