//! How `demo` starts its nodes: each a `swarmtwin` child process on the demo's
//! DDS domain, its stderr in `logs/NAME.log`, its JSON summary read from stdout.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context as _;
use serde::de::DeserializeOwned;
use swarm_proc::Node;

/// Owned text of a command-line argument.
pub(super) fn s(v: impl ToString) -> String {
    v.to_string()
}

pub(super) struct Stage<'a> {
    pub(super) exe: PathBuf,
    pub(super) domain: u16,
    pub(super) logs: &'a Path,
}

impl Stage<'_> {
    pub(super) fn command(&self, name: &str, args: &[String]) -> anyhow::Result<Command> {
        let log = File::create(self.logs.join(format!("{name}.log"))).with_context(|| {
            format!(
                "creating {}",
                self.logs.join(format!("{name}.log")).display()
            )
        })?;
        let mut cmd = swarm_proc::node_command(&self.exe, self.domain, args);
        cmd.stderr(log);
        Ok(cmd)
    }

    pub(super) fn spawn(&self, name: &'static str, args: &[String]) -> anyhow::Result<Node> {
        Node::spawn(name, &mut self.command(name, args)?)
            .with_context(|| format!("starting {name} ({})", self.exe.display()))
    }

    /// Runs a node to completion; returns its stdout (one JSON object), read as `T`.
    pub(super) fn run_json<T: DeserializeOwned>(
        &self,
        name: &'static str,
        args: &[String],
    ) -> anyhow::Result<T> {
        let out = self
            .command(name, args)?
            .output()
            .with_context(|| format!("running {name}"))?;
        self.parse(name, out.status, &out.stdout)
    }

    pub(super) fn parse<T: DeserializeOwned>(
        &self,
        name: &str,
        status: std::process::ExitStatus,
        stdout: &[u8],
    ) -> anyhow::Result<T> {
        let log = self.logs.join(format!("{name}.log"));
        if !status.success() {
            let last = std::fs::read_to_string(&log)
                .ok()
                .and_then(|t| {
                    t.lines()
                        .rev()
                        .find(|l| !l.trim().is_empty())
                        .map(str::to_string)
                })
                .unwrap_or_default();
            anyhow::bail!("{name} failed ({status}): {last} (log: {})", log.display());
        }
        let text = String::from_utf8_lossy(stdout);
        let line = text
            .lines()
            .rev()
            .find(|l| l.starts_with('{'))
            .unwrap_or("");
        serde_json::from_str(line)
            .with_context(|| format!("{name} printed no JSON summary (log: {})", log.display()))
    }
}

impl Stage<'_> {
    pub(super) fn run_json_status(
        &self,
        name: &'static str,
        args: &[String],
    ) -> anyhow::Result<std::process::ExitStatus> {
        let mut cmd = self.command(name, args)?;
        cmd.stdout(std::process::Stdio::null());
        cmd.status().with_context(|| format!("running {name}"))
    }
}
