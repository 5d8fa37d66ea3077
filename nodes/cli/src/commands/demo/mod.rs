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
//! With `--bag` (and its scenario file, `--scenario FILE`) the demo learns a
//! recording brought from elsewhere instead: stage 1 is skipped, and the
//! stages read its poses as `--topics`, `--tf`, `--odom` or `--poses` say.
//!
//! The nodes run on their own DDS domain (`ROS_DOMAIN_ID`, else one derived from
//! the process id) with `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`, so nothing
//! leaves the machine and nothing else on the network hears them.

mod report;
mod stage;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use swarm_models::Yardstick;
use swarm_msgs::topics::{ARENA_PATTERN, POSE_PATTERN};
use swarm_sim::Scenario;

use report::print_table;
pub use report::{DemoReport, DemoRow};
use stage::{Stage, s};

use clap::Args;

use super::flags::{PoseSourceArgs, time_scale};

/// `swarmtwin demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Scenario: aggregation, homing, obstacle_avoidance, or `all`; with
    /// --bag, the recording's scenario file (`swarmtwin scenario from-bag`).
    #[arg(long, default_value = "aggregation")]
    pub scenario: String,
    /// Learn a recording of your own swarm (a bag, or a folder of one bag per
    /// run) instead of recording the hidden one; needs its --scenario file.
    #[arg(long)]
    pub bag: Option<PathBuf>,
    /// Where the poses of --bag come from.
    #[command(flatten)]
    pub source: PoseSourceArgs,
    /// Where the bag, the model, the report and the logs go (default
    /// swarmtwin-demo, or swarmtwin-demo-2, ... when that exists).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Episodes the black-box swarm flies for the observer.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(2..=100_000))]
    pub episodes: u64,
    /// MA-GAIL's episode budget.
    #[arg(long, default_value_t = 3000, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub train_episodes: u64,
    /// Episodes replayed on the twin.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub replay_episodes: u64,
    /// Simulated seconds per wall second for the swarm, the twin and the replay.
    #[arg(long, default_value_t = 200.0, value_parser = time_scale)]
    pub time_scale: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The hidden swarm's controller: `expert` (the shipped policy), `scripted`,
    /// a zoo member that keeps state (`swarmtwin swarm --help` lists them), or
    /// a model folder.
    #[arg(long, default_value = "expert")]
    pub controller: String,
    /// Memory cues the reconstruction's learner observes (`reconstruct
    /// --memory`), comma separated.
    #[arg(long, value_delimiter = ',', value_name = "CUES", value_parser = crate::commands::flags::memory_cue)]
    pub memory: Vec<swarm_sim::MemoryCue>,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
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

/// One scenario's run of the pipeline: where its files go and how its nodes
/// start.
struct Run<'a> {
    args: &'a DemoArgs,
    name: &'a str,
    /// What `--scenario` the stages get: the name, or the file given.
    scenario: String,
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
        scenario: if args.bag.is_some() {
            args.scenario.clone()
        } else {
            scenario.name.clone()
        },
        stage: Stage {
            exe: exe.to_path_buf(),
            domain,
            logs: &logs,
        },
        dir,
        bag: args.bag.clone().unwrap_or_else(|| dir.join("bag")),
        model: dir.join("model"),
        report: dir.join("report"),
    };
    let episode_s = scenario.motion.takeoff_s
        + f64::from(scenario.episode.steps) * scenario.motion.control_period_s;
    let (messages, record_s) = match &args.bag {
        Some(bag) => {
            eprintln!(
                "[{} 1/4 record] skipped: learning {}, recorded elsewhere",
                scenario.name,
                bag.display()
            );
            (0, 0.0)
        }
        None => run.record(episode_s)?,
    };
    let (demos, reconstruct_s) = run.reconstruct()?;
    let (replayed, replay_s) = run.replay()?;
    let name = run.name;
    let twin_normalized = replayed.twin_normalized;
    let return_ratio = replayed.return_ratio;
    let feature_distance_twin = replayed.feature_distance_twin;
    let feature_distance_random = replayed.feature_distance_random;
    let feature_distance_m = replayed.metres.as_ref().map(|m| [m.twin, m.random]);
    let distances = match feature_distance_m {
        Some([t, r]) => (t, r),
        None => (feature_distance_twin, feature_distance_random),
    };
    let twin_passes = return_ratio.is_some_and(|r| r >= 0.8)
        && matches!(distances, (Some(t), Some(r)) if t <= 0.5 * r);
    Ok(DemoRow {
        scenario: name.to_string(),
        recorded_messages: messages,
        demonstrations: demos,
        normalization: replayed.normalization,
        observed_normalized: replayed.observed_normalized,
        twin_normalized,
        return_ratio,
        observed_normalized_expert: match replayed.normalization {
            Yardstick::Expert => replayed.observed_normalized,
            Yardstick::Observed => None,
        },
        twin_normalized_expert: replayed.twin_normalized_expert,
        twin_normalized_observed: replayed.twin_normalized_observed,
        feature_distance_twin,
        feature_distance_random,
        coverage_overlap_twin: replayed.coverage_overlap_twin,
        behaviour_twin: replayed.behaviour.as_ref().and_then(|b| b.twin),
        feature_distance_m,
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
            "[{name} 1/4 record] swarm (hidden {}) flies {} episodes at {scale}x real time (~{:.0} s); the observer records /cf*/pose and /arena/*",
            args.controller,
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
                args.controller.clone(),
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
                self.scenario.clone(),
                s("--episodes"),
                s(args.train_episodes),
                s("--demos"),
                s(args.episodes),
                s("--seed"),
                s(args.seed),
                s("--out"),
                model.display().to_string(),
                s("--json"),
            ]
            .into_iter()
            .chain(memory_flag(&args.memory))
            .chain(source_flags(&args.source))
            .collect::<Vec<_>>(),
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
                self.scenario.clone(),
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
                s("--scenario"),
                self.scenario.clone(),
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
            ]
            .into_iter()
            .chain(source_flags(&args.source))
            .collect::<Vec<_>>(),
        );
        let twin_status = twin.interrupt(Duration::from_secs(10));
        let replayed = replayed?;
        twin_status?;
        let replay_s = t2.elapsed().as_secs_f64();
        eprintln!("[{name} 3/4 replay] done in {replay_s:.0} s");

        Ok((replayed, replay_s))
    }
}

/// The flags that name the bag's pose source, for the stages that read it.
fn source_flags(a: &PoseSourceArgs) -> Vec<String> {
    let mut out = vec![s("--topics"), a.topics.clone()];
    for (flag, value) in [("--tf", &a.tf), ("--odom", &a.odom), ("--poses", &a.poses)] {
        if let Some(v) = value {
            out.extend([s(flag), v.clone()]);
        }
    }
    out
}

/// `--memory CUES` for the reconstruction, when any are asked for.
fn memory_flag(cues: &[swarm_sim::MemoryCue]) -> Vec<String> {
    if cues.is_empty() {
        return Vec::new();
    }
    let names: Vec<&str> = cues.iter().map(|c| c.name()).collect();
    vec![s("--memory"), names.join(",")]
}

/// `swarmtwin demo`.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    if args.bag.is_some() && args.scenario == "all" {
        anyhow::bail!(
            "--bag {} is one swarm's recording: give its scenario, --scenario FILE.toml (write one with `swarmtwin scenario from-bag`), not `all`",
            args.bag.as_deref().unwrap_or(Path::new("")).display()
        );
    }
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
