//! `swarmtwin demo`: the whole pipeline on this machine, each node its own
//! process talking DDS over loopback, as a lab would run them:
//!
//! 1. **record**: `observe` records while `swarm` (the shipped expert, hidden)
//!    flies `--episodes` episodes, `--time-scale` times faster than real time;
//! 2. **reconstruct**: MA-GAIL learns from the recorded bag;
//! 3. **replay**: `twin` flies the learned policy, driven by `replay`, from the
//!    recorded episodes' initial states;
//! 4. **report**: the summary table, and the report folder's path.
//!
//! The nodes run on their own DDS domain (`ROS_DOMAIN_ID`, else one derived from
//! the process id) with `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`, so nothing
//! leaves the machine and nothing else on the network hears them.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use serde::Serialize;
use serde::de::DeserializeOwned;
use swarm_sim::Scenario;

use swarm_msgs::topics::{ARENA_PATTERN, POSE_PATTERN};
use swarm_proc::Node;

use crate::args::DemoArgs;

/// One scenario's row of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct DemoRow {
    /// Scenario.
    pub scenario: String,
    /// Messages the observer recorded.
    pub recorded_messages: u64,
    /// Demonstrations reconstruct trained on.
    pub demonstrations: usize,
    /// The observed swarm's normalised true return (random 0, expert 1) on the
    /// replayed episodes.
    pub observed_normalized: Option<f64>,
    /// The twin's.
    pub twin_normalized: Option<f64>,
    /// twin / observed.
    pub return_ratio: Option<f64>,
    /// Feature distance, twin to observed swarm.
    pub feature_distance_twin: Option<f64>,
    /// Feature distance, random swarm to observed swarm.
    pub feature_distance_random: Option<f64>,
    /// Coverage overlap, twin and observed swarm.
    pub coverage_overlap_twin: f64,
    /// Whether the twin's return is at least 0.8 of the observed swarm's and its
    /// feature distance at most half the random swarm's.
    pub twin_passes: bool,
    /// Wall seconds of each stage: record, reconstruct, replay.
    pub stage_seconds: [f64; 3],
    /// The scenario's folder (bag, model, report, logs).
    pub dir: String,
}

/// What `demo --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct DemoReport {
    /// The DDS domain the nodes used.
    pub domain_id: u16,
    /// Per scenario.
    pub rows: Vec<DemoRow>,
    /// Wall seconds.
    pub wall_time_s: f64,
}

struct Stage<'a> {
    exe: PathBuf,
    domain: u16,
    logs: &'a Path,
}

impl Stage<'_> {
    fn command(&self, name: &str, args: &[String]) -> anyhow::Result<Command> {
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

    fn spawn(&self, name: &'static str, args: &[String]) -> anyhow::Result<Node> {
        Node::spawn(name, &mut self.command(name, args)?)
            .with_context(|| format!("starting {name} ({})", self.exe.display()))
    }

    /// Runs a node to completion; returns its stdout (one JSON object), read as `T`.
    fn run_json<T: DeserializeOwned>(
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

    fn parse<T: DeserializeOwned>(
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

fn demo_dir(requested: Option<&Path>) -> anyhow::Result<PathBuf> {
    if let Some(dir) = requested {
        if std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_some()) {
            anyhow::bail!(
                "{} already holds files; choose another --out (a demo never overwrites one)",
                dir.display()
            );
        }
        return Ok(dir.to_path_buf());
    }
    (1..1000)
        .map(|k| {
            PathBuf::from(if k == 1 {
                "swarmtwin-demo".to_string()
            } else {
                format!("swarmtwin-demo-{k}")
            })
        })
        .find(|p| !p.exists())
        .context("swarmtwin-demo .. swarmtwin-demo-999 all exist; pass --out")
}

fn s(v: impl ToString) -> String {
    v.to_string()
}

/// One scenario's run of the pipeline: where its files go and how its nodes
/// start.
struct Run<'a> {
    args: &'a DemoArgs,
    name: &'a str,
    stage: Stage<'a>,
    dir: &'a Path,
    bag: PathBuf,
    model: PathBuf,
    report: PathBuf,
}

fn scenario_demo(
    args: &DemoArgs,
    scenario: &Scenario,
    dir: &Path,
    exe: &Path,
    domain: u16,
) -> anyhow::Result<DemoRow> {
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    let run = Run {
        args,
        name: &scenario.name,
        stage: Stage {
            exe: exe.to_path_buf(),
            domain,
            logs: &logs,
        },
        dir,
        bag: dir.join("bag"),
        model: dir.join("model"),
        report: dir.join("report"),
    };
    let episode_s = scenario.motion.takeoff_s
        + f64::from(scenario.episode.steps) * scenario.motion.control_period_s;
    let (messages, record_s) = run.record(episode_s)?;
    let (demos, reconstruct_s) = run.reconstruct()?;
    let (replayed, replay_s) = run.replay()?;
    let name = run.name;
    let twin_normalized = replayed.twin_normalized;
    let return_ratio = replayed.return_ratio;
    let feature_distance_twin = replayed.feature_distance_twin;
    let feature_distance_random = replayed.feature_distance_random;
    let twin_passes = return_ratio.is_some_and(|r| r >= 0.8)
        && matches!((feature_distance_twin, feature_distance_random), (Some(t), Some(r)) if t <= 0.5 * r);
    Ok(DemoRow {
        scenario: name.to_string(),
        recorded_messages: messages,
        demonstrations: demos,
        observed_normalized: replayed.observed_normalized,
        twin_normalized,
        return_ratio,
        feature_distance_twin,
        feature_distance_random,
        coverage_overlap_twin: replayed.coverage_overlap_twin,
        twin_passes,
        stage_seconds: [record_s, reconstruct_s, replay_s],
        dir: dir.display().to_string(),
    })
}

impl Run<'_> {
    /// Stage 1: the observer records while the hidden expert flies; returns the
    /// messages recorded and the stage's seconds.
    fn record(&self, episode_s: f64) -> anyhow::Result<(u64, f64)> {
        let (args, name, stage, dir, bag) =
            (self.args, self.name, &self.stage, self.dir, &self.bag);
        let logs = stage.logs;
        let scale = args.time_scale;
        let t0 = Instant::now();
        eprintln!(
            "[{name} 1/4 record] swarm (hidden expert) flies {} episodes at {scale}x real time (~{:.0} s); the observer records /cf*/pose and /arena/*",
            args.episodes,
            args.episodes as f64 * episode_s / scale + 3.0
        );
        let observer = stage.spawn(
            "observe",
            &[
                s("observe"),
                s("--out"),
                bag.display().to_string(),
                s("--topics"),
                format!("{POSE_PATTERN},{ARENA_PATTERN}"),
                s("--json"),
                s("--quiet"),
            ],
        )?;
        let swarm = stage.run_json_status(
            "swarm",
            &[
                s("swarm"),
                s("--scenario"),
                name.to_string(),
                s("--controller"),
                s("expert"),
                s("--episodes"),
                s(args.episodes),
                s("--time-scale"),
                s(scale),
                s("--seed"),
                s(args.seed),
                s("--delay"),
                s(3),
                s("--quiet"),
            ],
        )?;
        if !swarm.success() {
            anyhow::bail!(
                "the swarm failed ({swarm}); see {}",
                logs.join("swarm.log").display()
            );
        }
        std::thread::sleep(Duration::from_secs(1));
        let mut observer = observer;
        let stdout = observer.child_mut().stdout.take();
        let status = observer.interrupt(Duration::from_secs(30))?;
        let mut text = Vec::new();
        if let Some(mut out) = stdout {
            std::io::Read::read_to_end(&mut out, &mut text)
                .context("reading the observer's summary")?;
        }
        let recorded: serde_json::Value = stage.parse("observe", status, &text)?;
        std::fs::write(
            dir.join("observe.json"),
            serde_json::to_string_pretty(&recorded)?,
        )
        .with_context(|| format!("writing {}", dir.join("observe.json").display()))?;
        let messages = recorded
            .get("messages")
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0);
        let record_s = t0.elapsed().as_secs_f64();
        eprintln!(
            "[{name} 1/4 record] {messages} messages recorded to {} in {record_s:.0} s",
            bag.display()
        );

        Ok((messages, record_s))
    }

    /// Stage 2: MA-GAIL on the recorded bag; returns the demonstrations used and
    /// the stage's seconds.
    fn reconstruct(&self) -> anyhow::Result<(usize, f64)> {
        let (args, name, stage, bag, model) =
            (self.args, self.name, &self.stage, &self.bag, &self.model);
        let t1 = Instant::now();
        eprintln!(
            "[{name} 2/4 reconstruct] MA-GAIL, {} learner episodes, from the bag",
            args.train_episodes
        );
        let trained: serde_json::Value = stage.run_json(
            "reconstruct",
            &[
                s("reconstruct"),
                s("--bag"),
                bag.display().to_string(),
                s("--scenario"),
                name.to_string(),
                s("--episodes"),
                s(args.train_episodes),
                s("--demos"),
                s(args.episodes),
                s("--seed"),
                s(args.seed),
                s("--out"),
                model.display().to_string(),
                s("--json"),
            ],
        )?;
        let demos = trained
            .get("demos")
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0) as usize;
        let reconstruct_s = t1.elapsed().as_secs_f64();
        eprintln!(
            "[{name} 2/4 reconstruct] trained on {demos} demonstrations in {reconstruct_s:.0} s -> {}",
            model.display()
        );

        Ok((demos, reconstruct_s))
    }

    /// Stage 3: the twin flies the learned policy, driven by replay, from the
    /// recorded starts; returns replay's report and the stage's seconds.
    fn replay(&self) -> anyhow::Result<(swarm_replay::ReplayReport, f64)> {
        let (args, name, stage, bag, model, report) = (
            self.args,
            self.name,
            &self.stage,
            &self.bag,
            &self.model,
            &self.report,
        );
        let scale = args.time_scale;
        let t2 = Instant::now();
        eprintln!(
            "[{name} 3/4 replay] twin + replay fly {} recorded episodes' starts at {scale}x real time",
            args.replay_episodes
        );
        let twin = stage.spawn(
            "twin",
            &[
                s("twin"),
                s("--scenario"),
                name.to_string(),
                s("--time-scale"),
                s(scale),
                s("--seed"),
                s(args.seed),
            ],
        )?;
        let replayed = stage.run_json::<swarm_replay::ReplayReport>(
            "replay",
            &[
                s("replay"),
                s("--model"),
                model.display().to_string(),
                s("--bag"),
                bag.display().to_string(),
                s("--episodes"),
                s(args.replay_episodes),
                s("--time-scale"),
                s(scale),
                s("--seed"),
                s(args.seed),
                s("--out"),
                report.display().to_string(),
                s("--json"),
            ],
        );
        let twin_status = twin.interrupt(Duration::from_secs(10));
        let replayed = replayed?;
        twin_status?;
        let replay_s = t2.elapsed().as_secs_f64();
        eprintln!("[{name} 3/4 replay] done in {replay_s:.0} s");

        Ok((replayed, replay_s))
    }
}

impl Stage<'_> {
    fn run_json_status(
        &self,
        name: &'static str,
        args: &[String],
    ) -> anyhow::Result<std::process::ExitStatus> {
        let mut cmd = self.command(name, args)?;
        cmd.stdout(std::process::Stdio::null());
        cmd.status().with_context(|| format!("running {name}"))
    }
}

fn print_table(report: &DemoReport) {
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.3}"));
    println!();
    println!(
        "{:<20} {:>9} {:>9} {:>9} {:>9} {:>11} {:>11} {:>9}  report",
        "scenario",
        "observed",
        "twin",
        "twin/obs",
        "overlap",
        "dist twin",
        "dist random",
        "verdict",
    );
    for r in &report.rows {
        println!(
            "{:<20} {:>9} {:>9} {:>9} {:>9.3} {:>11} {:>11} {:>9}  {}",
            r.scenario,
            f(r.observed_normalized),
            f(r.twin_normalized),
            f(r.return_ratio),
            r.coverage_overlap_twin,
            f(r.feature_distance_twin),
            f(r.feature_distance_random),
            if r.twin_passes { "twin ok" } else { "short" },
            Path::new(&r.dir).join("report").display()
        );
    }
    println!(
        "\nobserved / twin: normalised true return (random 0, expert 1) on the replayed episodes; dist: feature-distribution distance to the observed swarm (0 is indistinguishable). 'twin ok' means twin/obs >= 0.8 and dist twin <= half of dist random. {:.0} s in all, DDS domain {}.",
        report.wall_time_s, report.domain_id
    );
}

/// `swarmtwin demo`.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let names: Vec<String> = if args.scenario == "all" {
        vec![
            "aggregation".into(),
            "homing".into(),
            "obstacle_avoidance".into(),
        ]
    } else {
        vec![args.scenario.clone()]
    };
    let scenarios = names
        .iter()
        .map(|n| Scenario::resolve(n).map_err(anyhow::Error::from))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let domain = match std::env::var("ROS_DOMAIN_ID") {
        Ok(_) => swarm_ros::domain_id()?,
        Err(_) => 100 + (std::process::id() % 100) as u16,
    };
    let root = demo_dir(args.out.as_deref())?;
    std::fs::create_dir_all(&root).with_context(|| format!("creating {}", root.display()))?;
    let exe = std::env::current_exe().context("finding the swarmtwin executable")?;
    eprintln!(
        "swarmtwin demo: {} in {} (DDS domain {domain}, loopback only; watch with ROS_DOMAIN_ID={domain} ros2 topic echo /compare/metrics)",
        names.join(", "),
        root.display()
    );
    let started = Instant::now();
    let mut rows = Vec::new();
    for scenario in &scenarios {
        let dir = if scenarios.len() == 1 {
            root.clone()
        } else {
            root.join(&scenario.name)
        };
        rows.push(scenario_demo(args, scenario, &dir, &exe, domain)?);
    }
    let report = DemoReport {
        domain_id: domain,
        rows,
        wall_time_s: started.elapsed().as_secs_f64(),
    };
    eprintln!("[4/4 report] written to {}", root.display());
    std::fs::write(
        root.join("demo.json"),
        serde_json::to_string_pretty(&report)?,
    )
    .with_context(|| format!("writing {}", root.join("demo.json").display()))?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_table(&report);
    }
    Ok(())
}
