//! `swarmtwin bench replay`: the replay node's control tick at 3 and 100 agents.
//!
//! A tick is what `replay` does between reading where the twin stands and having
//! published every drone's next goal: take the twin's cells into the planner,
//! run the policy on the observations, resolve the moves as the control layer
//! does, guard the goals, and publish them over loopback DDS to a second
//! participant (the twin's side) that takes them: one PoseArray for the swarm
//! (`replay --goals swarm`, the default) or one PoseStamped per drone
//! (`--goals per-drone`). Published means that every goal's DDS write has
//! returned: the sample is in its writer's send buffer and rustdds's event loop
//! has been told; the datagrams leave on that loop's thread, outside the tick.
//! Timing starts once every goal topic has delivered a warm-up goal, and the
//! twin's side counts only the goals stamped after that. The twin here is
//! perfect (it arrives where it was sent), so every tick is on plan; the network
//! is an untrained actor of the shipped shape (inference costs the same).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use futures::StreamExt as _;
use serde::Serialize;
use swarm_learn::model::{ModelCard, PolicyModel, TrainingCard};
use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_sim::{MotionWorld, Rng, Scenario, VecEnv};

use swarm_msgs::topics::{goal_topic, swarm_goal_topic};
use swarm_ros as ros;
use swarm_sim::stats::percentile;

use crate::{GoalMode, GoalPublisher, Planner, next_goals};

/// One swarm size's ticks.
#[derive(Debug, Serialize)]
pub struct ReplayFigure {
    /// Scenario.
    pub scenario: String,
    /// Drones (goals per tick).
    pub agents: usize,
    /// How the goals went out (`replay --goals`): `per-drone` (a PoseStamped
    /// per drone) or `swarm` (one PoseArray).
    pub goals: &'static str,
    /// Median milliseconds per tick.
    pub tick_p50_ms: f64,
    /// 99th percentile milliseconds per tick.
    pub tick_p99_ms: f64,
    /// Of which the planner (cells in, goals out, before publishing): p99, ms.
    pub plan_p99_ms: f64,
    /// Of which publishing the goals: p99, ms.
    pub publish_p99_ms: f64,
    /// Ticks timed.
    pub ticks: usize,
    /// Goals the twin's side received (of `ticks * agents` published).
    pub goals_received: u64,
}

/// What `bench replay` measures.
#[derive(Debug, Serialize)]
pub struct ReplayBench {
    /// p99 of the tick at 3 agents (`aggregation`), ms.
    pub replay_tick_p99_ms_n3: f64,
    /// p99 of the tick at 100 agents (`aggregation_n100`), ms.
    pub replay_tick_p99_ms_n100: f64,
    /// The same at 3 agents with `replay --goals swarm`, ms.
    pub replay_tick_p99_ms_n3_swarm_goals: f64,
    /// The same at 100 agents with `replay --goals swarm`, ms.
    pub replay_tick_p99_ms_n100_swarm_goals: f64,
    /// Each size.
    pub replay: Vec<ReplayFigure>,
    /// This process's peak resident memory after the runs, MiB.
    pub replay_peak_rss_mib: f64,
    /// How.
    pub replay_setting: &'static str,
}

/// An untrained actor of the default shape for `scenario`.
fn untrained(scenario: &Scenario) -> anyhow::Result<PolicyModel> {
    let mappo = swarm_learn::Mappo::new(scenario, swarm_learn::MappoConfig::default(), 0)?;
    let record = mappo.actor_record()?;
    let card = ModelCard::new(
        "untrained",
        scenario,
        vec![
            scenario.obs_dim(),
            mappo.config().hidden,
            mappo.config().hidden,
            swarm_sim::N_ACTIONS,
        ],
        serde_json::Value::Null,
        TrainingCard {
            seed: 0,
            episodes: 0,
            updates: 0,
            wall_time_s: 0.0,
            final_return: None,
        },
        &record,
    );
    Ok(PolicyModel::from_parts(card, &record)?)
}

/// What the twin's side of the bench heard.
struct Tally {
    /// Goals heard on each topic (a drone's, or the swarm's array), warm-up
    /// included.
    heard: Vec<AtomicU64>,
    /// Goals stamped at or after `from_ns`: the timed ones.
    timed: AtomicU64,
    /// Where the timed goals begin (no goal counts as timed until it is set).
    from_ns: AtomicU64,
}

impl Tally {
    /// Takes in `goals` goals heard on topic `topic`, stamped `stamp_ns`.
    fn take(&self, topic: usize, goals: u64, stamp_ns: u64) {
        self.heard[topic].fetch_add(goals, Ordering::Relaxed);
        if stamp_ns >= self.from_ns.load(Ordering::Relaxed) {
            self.timed.fetch_add(goals, Ordering::Relaxed);
        }
    }

    /// Goals heard so far on each topic.
    fn heard(&self) -> Vec<u64> {
        self.heard
            .iter()
            .map(|h| h.load(Ordering::Relaxed))
            .collect()
    }
}

/// The twin's side of the bench: a participant that takes every goal.
struct TwinSide {
    /// Kept while the goals go out.
    _node: ros2_client::Node,
    /// Runs a task per topic.
    runtime: tokio::runtime::Runtime,
    /// What it heard.
    tally: Arc<Tally>,
}

/// The twin's side on the participant `twin`: it takes every goal of `n`
/// drones under `ns`, as the twin does (a task per topic on a runtime of its
/// own).
fn goal_counter(
    twin: &ros2_client::Context,
    ns: &str,
    n: usize,
    how: GoalMode,
) -> anyhow::Result<TwinSide> {
    let mut twin_node = ros::node(twin, "swarmtwin_bench_twin")?;
    let qos = ros::reliable(10);
    let topics = match how {
        GoalMode::PerDrone => n,
        GoalMode::Swarm => 1,
    };
    let tally = Arc::new(Tally {
        heard: (0..topics).map(|_| AtomicU64::new(0)).collect(),
        timed: AtomicU64::new(0),
        from_ns: AtomicU64::new(u64::MAX),
    });
    let runtime = ros::runtime()?;
    match how {
        GoalMode::PerDrone => {
            for i in 0..n {
                let sub =
                    ros::subscription::<PoseStamped>(&mut twin_node, &goal_topic(ns, i), &qos)?;
                let tally = tally.clone();
                runtime.spawn(async move {
                    let stream = sub.async_stream();
                    futures::pin_mut!(stream);
                    while let Some(item) = stream.next().await {
                        if let Ok((goal, _)) = item {
                            tally.take(i, 1, goal.header.stamp.as_nanos());
                        }
                    }
                });
            }
        }
        GoalMode::Swarm => {
            let sub = ros::subscription::<PoseArray>(&mut twin_node, &swarm_goal_topic(ns), &qos)?;
            let tally = tally.clone();
            runtime.spawn(async move {
                let stream = sub.async_stream();
                futures::pin_mut!(stream);
                while let Some(item) = stream.next().await {
                    if let Ok((array, _)) = item {
                        let stamp = array.header.stamp.as_nanos();
                        tally.take(0, array.poses.len() as u64, stamp);
                    }
                }
            });
        }
    }
    Ok(TwinSide {
        _node: twin_node,
        runtime,
        tally,
    })
}

/// Whether `done` holds within `limit` (asked every millisecond).
fn within(limit: Duration, mut done: impl FnMut() -> bool) -> bool {
    let began = Instant::now();
    loop {
        if done() {
            return true;
        }
        if began.elapsed() > limit {
            return false;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Discovery and matching, before the clock starts: warm-up goals go out until
/// one round reaches the twin's side on every topic; the goals published after
/// this are the timed ones.
fn matched(goals: &GoalPublisher, side: &TwinSide, n: usize) -> anyhow::Result<()> {
    let warm_up = vec![nalgebra::Vector3::zeros(); n];
    let began = Instant::now();
    while began.elapsed() < Duration::from_secs(60) {
        let before = side.tally.heard();
        if goals.publish(&warm_up) < n as u64 {
            anyhow::bail!("publishing the warm-up goals failed");
        }
        let all_heard = || {
            let now = side.tally.heard();
            now.iter().zip(&before).all(|(now, was)| now > was)
        };
        if within(Duration::from_millis(500), all_heard) {
            side.tally.from_ns.store(ros::now_ns(), Ordering::Relaxed);
            return Ok(());
        }
    }
    anyhow::bail!(
        "the bench's two participants did not match on every goal topic within 60 s: is loopback up (run it inside launch_scripts/loopback_only.sh)?"
    )
}

/// Milliseconds of each timed tick: the whole tick, its planning, its
/// publishing.
#[derive(Default)]
struct Timings {
    times: Vec<f64>,
    plans: Vec<f64>,
    sends: Vec<f64>,
}

/// Runs `ticks` timed control ticks of `scenario`'s swarm flying `model`, the
/// goals out through `goals` to a perfect twin; episodes start from random
/// cells as each ends.
fn timed_ticks(
    scenario: &Scenario,
    model: &PolicyModel,
    goals: &GoalPublisher,
    ticks: usize,
) -> anyhow::Result<Timings> {
    let n = scenario.n_agents();
    let world = MotionWorld::new(scenario);
    let mut rng = Rng::new(7);
    let mut env = VecEnv::new(scenario, 1);
    let mut t = Timings {
        times: Vec::with_capacity(ticks),
        plans: Vec::with_capacity(ticks),
        sends: Vec::with_capacity(ticks),
    };
    let mut here = Vec::new();
    let mut planner: Option<Planner<'_>> = None;
    let mut episode = 0u64;
    while t.times.len() < ticks {
        let p = match &mut planner {
            Some(p) if !p.done() => p,
            _ => {
                env.reset_random(std::slice::from_mut(&mut rng));
                here = (0..n).map(|a| env.cell(0, a)).collect();
                episode += 1;
                planner.insert(Planner::new(scenario, model, &here, episode)?)
            }
        };
        let seen = Instant::now();
        p.arrived(&here)?;
        if p.done() {
            continue;
        }
        let (positions, _) = next_goals(p, &world, &here)?;
        t.plans.push(seen.elapsed().as_secs_f64() * 1e3);
        let sending = Instant::now();
        if goals.publish(&positions) < n as u64 {
            anyhow::bail!("publishing the goals failed");
        }
        t.times.push(seen.elapsed().as_secs_f64() * 1e3);
        t.sends.push(sending.elapsed().as_secs_f64() * 1e3);
        // The perfect twin: it stands where it was sent at the next tick.
        here = positions
            .iter()
            .map(|g| world.map().cell_of(g.x, g.y))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| anyhow::anyhow!("a goal outside the arena"))?;
        // Ticks at the control rate of a time-scaled run, not back to back.
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(t)
}

/// Times `ticks` control ticks of `scenario`'s swarm.
fn ticks_of(
    scenario: &Scenario,
    how: GoalMode,
    domain: u16,
    ticks: usize,
) -> anyhow::Result<ReplayFigure> {
    let n = scenario.n_agents();
    let model = untrained(scenario)?;
    let replay = ros::context_on(domain, true)?;
    let mut node = ros::node(&replay, "swarmtwin_bench_replay")?;
    let ns = "/bench";
    let goals = GoalPublisher::new(&mut node, ns, n, how)?;
    let twin = ros::context_on(domain, true)?;
    let side = goal_counter(&twin, ns, n, how)?;
    matched(&goals, &side, n)?;
    let Timings {
        mut times,
        mut plans,
        mut sends,
    } = timed_ticks(scenario, &model, &goals, ticks)?;
    // Every timed goal delivered, or as many as arrive in 10 s.
    let expected = (times.len() * n) as u64;
    within(Duration::from_secs(10), || {
        side.tally.timed.load(Ordering::Relaxed) >= expected
    });
    let received = side.tally.timed.load(Ordering::Relaxed);
    side.runtime.shutdown_background();
    for v in [&mut times, &mut plans, &mut sends] {
        v.sort_by(f64::total_cmp);
    }
    Ok(ReplayFigure {
        goals: how.name(),
        scenario: scenario.name.clone(),
        agents: n,
        tick_p50_ms: percentile(&times, 0.5),
        tick_p99_ms: percentile(&times, 0.99),
        plan_p99_ms: percentile(&plans, 0.99),
        publish_p99_ms: percentile(&sends, 0.99),
        ticks: times.len(),
        goals_received: received,
    })
}

/// Runs `bench replay`: `ticks` ticks at 3 and at 100 agents, with goals per
/// drone and for the swarm.
pub fn bench_replay(ticks: usize) -> anyhow::Result<ReplayBench> {
    let mut figures = Vec::new();
    for (k, (name, how)) in [
        ("aggregation", GoalMode::PerDrone),
        ("aggregation", GoalMode::Swarm),
        ("aggregation_n100", GoalMode::PerDrone),
        ("aggregation_n100", GoalMode::Swarm),
    ]
    .into_iter()
    .enumerate()
    {
        // A domain of its own for each run: no discovery left over from the last.
        let domain = 200 + ((std::process::id() as u16 % 10) * 4 + k as u16) % 32;
        figures.push(ticks_of(&Scenario::resolve(name)?, how, domain, ticks)?);
    }
    let p99 = |n: usize, goals: &str| {
        figures
            .iter()
            .find(|f| f.agents == n && f.goals == goals)
            .map_or(f64::NAN, |f| f.tick_p99_ms)
    };
    Ok(ReplayBench {
        replay_tick_p99_ms_n3: p99(3, "per-drone"),
        replay_tick_p99_ms_n100: p99(100, "per-drone"),
        replay_tick_p99_ms_n3_swarm_goals: p99(3, "swarm"),
        replay_tick_p99_ms_n100_swarm_goals: p99(100, "swarm"),
        replay: figures,
        replay_peak_rss_mib: swarm_proc::peak_rss_mib("self").unwrap_or(0.0),
        replay_setting: "the twin's cells in, the planner's policy and move resolution, goals guarded, then published (every DDS write returned) over loopback DDS to a second participant, reliable: one PoseArray (goals swarm, replay's default) or one PoseStamped per drone (replay --goals per-drone); timed once every goal topic has delivered; a perfect twin, an untrained actor of the default shape, a tick every 2 ms",
    })
}
