//! Child processes of swarmtwin's own: a `swarmtwin` node started on a DDS domain
//! with discovery kept on loopback, stopped as ctrl-c would stop it (SIGINT, then
//! SIGKILL after a grace period), killed when its handle is dropped; and a
//! process's peak resident memory. `demo`, the benchmarks and the end-to-end
//! tests all start their nodes through here.
//!
//! No ROS here: the environment variables are the ones every ROS 2 node reads
//! (`ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE`).

use std::ffi::OsStr;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// What can go wrong with a child process.
#[derive(Debug, thiserror::Error)]
pub enum ProcError {
    /// The process ignored SIGINT for the whole grace period; it was killed.
    #[error("{name} did not stop within {wait_s:.0} s of SIGINT; killed")]
    DidNotStop {
        /// The node's name.
        name: String,
        /// The grace period, seconds.
        wait_s: f64,
    },
    /// Waiting on or signalling the process failed.
    #[error("{name}: {source}")]
    Io {
        /// The node's name.
        name: String,
        /// The error.
        source: std::io::Error,
    },
}

/// A command for `exe` with `args` on DDS domain `domain`, discovery kept on
/// this host: stdin closed, stdout piped (a node's JSON summary), stderr left to
/// the caller.
pub fn node_command(exe: &Path, domain: u16, args: &[impl AsRef<OsStr>]) -> Command {
    let mut cmd = Command::new(exe);
    cmd.args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .stdin(Stdio::null())
        .stdout(Stdio::piped());
    cmd
}

/// Sends SIGINT to `child`, as ctrl-c does, and waits up to `wait` for it to
/// exit; kills it after that.
pub fn interrupt(name: &str, child: &mut Child, wait: Duration) -> Result<ExitStatus, ProcError> {
    let io = |source| ProcError::Io {
        name: name.to_string(),
        source,
    };
    let pid = child.id().to_string();
    Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .map_err(io)?;
    let until = Instant::now() + wait;
    loop {
        if let Some(status) = child.try_wait().map_err(io)? {
            return Ok(status);
        }
        if Instant::now() > until {
            let _ = child.kill();
            let _ = child.wait();
            return Err(ProcError::DidNotStop {
                name: name.to_string(),
                wait_s: wait.as_secs_f64(),
            });
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A child node, killed if its handle is dropped while it runs (a demo or a
/// test that stops early leaves nothing behind).
#[derive(Debug)]
pub struct Node {
    name: String,
    child: Child,
}

impl Node {
    /// Starts `cmd` as the node `name`.
    pub fn spawn(name: &str, cmd: &mut Command) -> Result<Self, ProcError> {
        let child = cmd.spawn().map_err(|source| ProcError::Io {
            name: name.to_string(),
            source,
        })?;
        Ok(Self {
            name: name.to_string(),
            child,
        })
    }

    /// The node's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The process id.
    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// The process, for its pipes.
    pub fn child_mut(&mut self) -> &mut Child {
        &mut self.child
    }

    /// Asks the node to stop (SIGINT) and waits up to `wait` for it.
    pub fn interrupt(mut self, wait: Duration) -> Result<ExitStatus, ProcError> {
        interrupt(&self.name, &mut self.child, wait)
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// A process's peak resident memory (VmHWM) in MiB, from `/proc/{process}/status`
/// (`process` is a pid or `self`); none where there is no such file.
pub fn peak_rss_mib(process: &str) -> Option<f64> {
    status_mib(process, "VmHWM:")
}

/// A process's resident memory now (VmRSS) in MiB, from `/proc/{process}/status`
/// (`process` is a pid or `self`); none where there is no such file.
pub fn rss_mib(process: &str) -> Option<f64> {
    status_mib(process, "VmRSS:")
}

fn status_mib(process: &str, key: &str) -> Option<f64> {
    let status = std::fs::read_to_string(format!("/proc/{process}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with(key))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Resets this process's peak resident memory to what it holds now (Linux
/// `clear_refs`), so that a benchmark reports its own part's peak; does nothing
/// where that is not supported.
pub fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}
