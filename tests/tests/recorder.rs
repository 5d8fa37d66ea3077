//! The observer as the long-running process a recording is: `observe` restarts
//! itself, in the same process, with the allocator settings that give freed
//! memory back (`bench soak` measures what they buy), and leaves a user's own
//! settings alone.
#![allow(clippy::unwrap_used, clippy::expect_used)]
#![cfg(target_os = "linux")]

use std::time::Duration;

use swarm_e2e::{interrupt, node_command, temp_dir, test_domain};

/// The `MIMALLOC_*` variables of process `pid`.
fn allocator_env(pid: u32) -> Vec<String> {
    let raw = std::fs::read(format!("/proc/{pid}/environ")).unwrap();
    raw.split(|&b| b == 0)
        .map(|v| String::from_utf8_lossy(v).into_owned())
        .filter(|v| v.starts_with("MIMALLOC_"))
        .collect()
}

/// The environment of `observe` once it has had time to restart itself.
fn observer_env(tag: u16, preset: Option<&str>) -> Vec<String> {
    let dir = temp_dir(&format!("recorder-{tag}"));
    let bag = dir.join("bag");
    let mut cmd = node_command(
        test_domain(tag),
        &["observe", "--out", bag.to_str().unwrap(), "--quiet"],
    );
    cmd.env_remove("MIMALLOC_PURGE_DELAY")
        .env_remove("MIMALLOC_ARENA_EAGER_COMMIT");
    if let Some(value) = preset {
        cmd.env("MIMALLOC_PURGE_DELAY", value);
    }
    let child = cmd.spawn().unwrap();
    let pid = child.id();
    std::thread::sleep(Duration::from_secs(2));
    let env = allocator_env(pid);
    let out = interrupt(child, Duration::from_secs(20));
    assert!(
        out.status.code().is_some(),
        "the restarted observer still answers SIGINT as the process it was"
    );
    let _ = std::fs::remove_dir_all(&dir);
    env
}

#[test]
fn observe_restarts_with_the_recorders_allocator_settings() {
    let mut env = observer_env(31, None);
    env.sort();
    assert_eq!(
        env,
        ["MIMALLOC_ARENA_EAGER_COMMIT=0", "MIMALLOC_PURGE_DELAY=0"]
    );
}

#[test]
fn a_users_own_allocator_settings_are_kept() {
    let env = observer_env(32, Some("25"));
    assert_eq!(env, ["MIMALLOC_PURGE_DELAY=25"]);
}
