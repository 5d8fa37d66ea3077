//! The figures of `swarmtwin bench` for the pure parts, as serialisable reports
//! (the CLI prints them as a table or JSON).
//!
//! The benchmarks of the pure parts (the control layer, the motion layer,
//! PS-MAPPO, bags, MA-GAIL); each figure states its setting next to it. Timing
//! lives here, in the lab, because the simulation and learning crates never read
//! a clock. The benchmarks over DDS live with their nodes.
//!
//! This module holds the control-layer, motion-layer and PS-MAPPO benchmarks
//! and the machine they ran on; `bag` holds the bag benchmark and `magail` the
//! MA-GAIL one.

mod bag;
mod magail;

use std::time::{Duration, Instant};

use anyhow::Context;
use serde::Serialize;
use swarm_sim::episode::init_stream;
use swarm_sim::motion::ticks_for;
use swarm_sim::{Cell, MotionWorld, N_ACTIONS, Rng, Scenario, VecEnv};

pub use bag::{BagBench, bench_bag};
pub use magail::{MagailBench, MagailFigure, bench_magail};

/// Control-layer throughput in one scenario.
#[derive(Debug, Serialize)]
pub struct EnvFigure {
    /// Scenario.
    pub scenario: String,
    /// Agent-steps per second (environments x agents x steps / wall seconds), with
    /// observations, features and rewards computed and resets included.
    pub agent_steps_per_s: f64,
}

/// What `bench env` measures.
#[derive(Debug, Serialize)]
pub struct EnvBench {
    /// The slowest scenario's agent-steps per second.
    pub agent_steps_per_s: f64,
    /// Each scenario of the paper.
    pub by_scenario: Vec<EnvFigure>,
    /// The larger swarms (`aggregation_n10`, `_n30`, `_n100`: observations of the
    /// 6 nearest entities), each with `3 * envs / n` environments side by side.
    pub larger: Vec<EnvFigure>,
    /// Environments stepped side by side.
    pub envs: u32,
    /// Threads used.
    pub threads: u32,
    /// How actions were chosen: drawn beforehand, so the figure is the
    /// environment's own cost.
    pub actions: &'static str,
    /// Simulated seconds per wall second for 3 drones in the motion layer.
    pub motion_realtime_factor: f64,
    /// Drones in the motion benchmark.
    pub motion_drones: usize,
    /// Physics rate of the motion benchmark, Hz.
    pub motion_physics_rate_hz: f64,
}

/// Steps `scenario` for about `seconds` and returns agent-steps per second.
pub fn env_throughput(scenario: &Scenario, envs: usize, seconds: f64) -> anyhow::Result<f64> {
    let n = scenario.n_agents();
    let mut env = VecEnv::new(scenario, envs);
    let mut rngs: Vec<Rng> = (0..envs).map(|k| init_stream(1, k)).collect();
    // 64 steps of random actions, drawn before the clock starts.
    let mut rng = Rng::new(2);
    let table: Vec<u8> = (0..64 * envs * n)
        .map(|_| rng.below(N_ACTIONS as u32) as u8)
        .collect();
    let budget = Duration::from_secs_f64(seconds);
    env.reset_random(&mut rngs);
    let start = Instant::now();
    let mut steps: u64 = 0;
    while start.elapsed() < budget {
        for _ in 0..50 {
            if env.done() {
                env.reset_random(&mut rngs);
            }
            let k = (steps % 64) as usize;
            env.step(&table[k * envs * n..(k + 1) * envs * n])
                .context("stepping the benchmark environments")?;
            steps += 1;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    Ok((steps * (envs * n) as u64) as f64 / wall)
}

/// Flies 3 drones between random cells for about `seconds` of wall time and
/// returns simulated seconds per wall second.
pub fn motion_realtime_factor(scenario: &Scenario, seconds: f64) -> anyhow::Result<f64> {
    let mut world = MotionWorld::new(scenario);
    let starts = [Cell::new(1, 1), Cell::new(5, 5), Cell::new(8, 2)];
    world
        .reset(&starts)
        .context("placing the benchmark drones")?;
    let period = ticks_for(world.config(), world.config().control_period_s).max(1);
    let (w, h) = (
        u32::from(scenario.grid.width),
        u32::from(scenario.grid.height),
    );
    let mut rng = Rng::new(5);
    let budget = Duration::from_secs_f64(seconds);
    let start = Instant::now();
    let mut ticks: u64 = 0;
    while start.elapsed() < budget {
        for i in 0..starts.len() {
            let goal = Cell::new(rng.below(w) as i16, rng.below(h) as i16);
            world.set_goal_cell(i, goal).context("setting a goal")?;
        }
        world.advance(period);
        ticks += period;
    }
    let simulated = ticks as f64 * world.config().dt_s();
    Ok(simulated / start.elapsed().as_secs_f64())
}

/// What `bench train` measures.
#[derive(Debug, Serialize)]
pub struct TrainBench {
    /// Agent-steps of experience consumed per wall second, rollout and update
    /// included.
    pub train_agent_steps_per_s: f64,
    /// Share of the time spent rolling out (the rest is the PPO update).
    pub train_rollout_share: f64,
    /// Wall milliseconds per update (15 epochs over one rollout).
    pub train_update_ms: f64,
    /// Scenario.
    pub train_scenario: String,
    /// Environments per rollout.
    pub train_n_envs: usize,
    /// Agent-steps per rollout.
    pub train_batch: usize,
    /// PPO epochs per update.
    pub train_ppo_epochs: usize,
    /// Updates timed.
    pub train_updates: u32,
    /// The burn backend.
    pub train_backend: &'static str,
    /// Microseconds per actor forward pass on 96 observations (one rollout step
    /// of 32 environments x 3 agents), upload and read-back included.
    pub inference_us_batch96: f64,
}

/// Times PS-MAPPO with the default config on aggregation: one warm-up update, then
/// `updates` timed ones.
pub fn bench_train(updates: u32) -> anyhow::Result<TrainBench> {
    let scenario = Scenario::resolve("aggregation")?;
    let config = swarm_learn::MappoConfig::default();
    let mut mappo = swarm_learn::Mappo::new(&scenario, config.clone(), 0)?;
    let once = |mappo: &mut swarm_learn::Mappo| -> anyhow::Result<(Duration, Duration, usize)> {
        let t0 = Instant::now();
        let rewards = mappo.collect()?.true_rewards.clone();
        let t1 = Instant::now();
        mappo.update(&rewards)?;
        Ok((t1 - t0, t1.elapsed(), rewards.len()))
    };
    once(&mut mappo)?;
    let (mut rollout, mut update, mut steps) = (Duration::ZERO, Duration::ZERO, 0usize);
    for _ in 0..updates {
        let (r, u, n) = once(&mut mappo)?;
        rollout += r;
        update += u;
        steps += n;
    }
    let total = (rollout + update).as_secs_f64();
    let inference_us_batch96 = actor_forward_us(&mappo, scenario.obs_dim(), 96, 2000)?;
    Ok(TrainBench {
        train_agent_steps_per_s: steps as f64 / total,
        train_rollout_share: rollout.as_secs_f64() / total,
        train_update_ms: update.as_secs_f64() * 1e3 / f64::from(updates),
        train_scenario: scenario.name.clone(),
        train_n_envs: config.n_envs,
        train_batch: steps / updates as usize,
        train_ppo_epochs: config.ppo_epochs,
        train_updates: updates,
        train_backend: swarm_learn::backend::BACKEND_NAME,
        inference_us_batch96,
    })
}

/// Mean microseconds of `calls` actor forward passes on `rows` observations.
fn actor_forward_us(
    mappo: &swarm_learn::Mappo,
    obs_dim: usize,
    rows: usize,
    calls: u32,
) -> anyhow::Result<f64> {
    use swarm_learn::tensors::{matrix, values};
    let actor = mappo.policy();
    let device = swarm_learn::backend::inference_device();
    let obs: Vec<f32> = (0..rows * obs_dim).map(|i| (i % 10) as f32 / 9.0).collect();
    let start = Instant::now();
    for _ in 0..calls {
        let logits = values(actor.forward(matrix(obs.clone(), rows, obs_dim, &device)))?;
        std::hint::black_box(logits);
    }
    Ok(start.elapsed().as_secs_f64() * 1e6 / f64::from(calls))
}

/// Runs `bench env`.
pub fn bench_env(envs: u32, seconds: f64) -> anyhow::Result<EnvBench> {
    let mut by_scenario = Vec::new();
    for scenario in Scenario::builtins()? {
        let rate = env_throughput(&scenario, envs as usize, seconds)?;
        by_scenario.push(EnvFigure {
            scenario: scenario.name.clone(),
            agent_steps_per_s: rate,
        });
    }
    let slowest = by_scenario
        .iter()
        .map(|f| f.agent_steps_per_s)
        .fold(f64::INFINITY, f64::min);
    // The larger swarms: as many agents in all as the paper's set steps.
    let mut larger = Vec::new();
    for scenario in Scenario::large()? {
        let side = (envs as usize * 3 / scenario.n_agents()).max(1);
        let rate = env_throughput(&scenario, side, seconds)?;
        larger.push(EnvFigure {
            scenario: scenario.name.clone(),
            agent_steps_per_s: rate,
        });
    }
    let scenario = Scenario::resolve("aggregation")?;
    let factor = motion_realtime_factor(&scenario, seconds)?;
    Ok(EnvBench {
        agent_steps_per_s: slowest,
        by_scenario,
        larger,
        envs,
        threads: 1,
        actions: "uniform random, drawn before timing",
        motion_realtime_factor: factor,
        motion_drones: 3,
        motion_physics_rate_hz: scenario.motion.physics_rate_hz,
    })
}

/// The machine the figures come from.
#[derive(Debug, Serialize)]
pub struct Machine {
    /// CPU model.
    pub cpu: String,
    /// Cores this process may use.
    pub cores: usize,
    /// Physical memory, GiB.
    pub memory_gib: f64,
    /// Operating system and architecture.
    pub os: String,
}

impl Machine {
    /// This machine, from `/proc` where there is one.
    pub fn here() -> Self {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let cpu = cpuinfo
            .lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split(':').nth(1))
            .map_or_else(|| "unknown".to_string(), |m| m.trim().to_string());
        let memory_gib = std::fs::read_to_string("/proc/meminfo")
            .ok()
            .and_then(|m| {
                m.lines()
                    .find(|l| l.starts_with("MemTotal:"))
                    .and_then(|l| l.split_whitespace().nth(1))
                    .and_then(|kb| kb.parse::<f64>().ok())
            })
            .map_or(0.0, |kb| kb / 1048576.0);
        Self {
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            memory_gib,
            os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
        }
    }
}

/// This process's peak resident memory so far (VmHWM), MiB.
pub fn own_peak_rss_mib() -> f64 {
    swarm_proc::peak_rss_mib("self").unwrap_or(0.0)
}
