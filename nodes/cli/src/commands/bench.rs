//! `swarmtwin bench`: every benchmark, printed as a table or as one JSON object.

use swarm_lab::bench::{
    Machine, bench_bag, bench_env, bench_magail, bench_train, own_peak_rss_mib,
};
use swarm_proc::reset_peak_rss;

use clap::{Args, ValueEnum};

use super::flags::positive_seconds;

/// Which benchmark `bench` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchWhich {
    /// Control-layer throughput and the motion layer's real-time factor.
    Env,
    /// PS-MAPPO training throughput.
    Train,
    /// Bag writing, reading and ingestion.
    Bag,
    /// The observer over loopback DDS: robots x rate for a while, drops, latency,
    /// memory (opens DDS sockets on a private domain, discovery on loopback).
    Observer,
    /// MA-GAIL throughput at 3, 10, 30 and 100 agents (minutes at 100), and
    /// MA-GAIL with the paper's preset against its generator's PS-MAPPO alone.
    Magail,
    /// The replay node's control tick at 3 and 100 agents, goals published over
    /// loopback DDS (opens DDS sockets on a private domain, discovery on loopback).
    Replay,
    /// An hour of recording (`--minutes`): `--robots` x `--rate-hz` to the
    /// observer with bag splitting on; messages lost, the observer's memory
    /// minute by minute, files written, the longest pause. Not part of a plain
    /// `bench` (opens DDS sockets on a private domain, discovery on loopback).
    Soak,
}

/// `swarmtwin bench`
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The benchmark; all of them when left out (about 5 minutes here; `observer`
    /// and `replay` open DDS sockets on a private domain kept on loopback).
    #[arg(value_enum)]
    pub which: Option<BenchWhich>,
    /// Environments stepped side by side in the control-layer benchmark.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub envs: u32,
    /// Seconds of measurement per figure.
    #[arg(long, default_value_t = 1.0, value_parser = positive_seconds)]
    pub seconds: f64,
    /// Episodes in the pool that `bench bag` ingests.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub pool_episodes: u32,
    /// PS-MAPPO updates timed by `bench train` (after one warm-up update).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub updates: u32,
    /// Learner episodes per MA-GAIL run in `bench magail`.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u64).range(32..=100_000))]
    pub magail_episodes: u64,
    /// Learner episodes of `bench magail`'s MA-GAIL run with the paper's preset
    /// and of its generator's PS-MAPPO alone (the paper's budget by default).
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(32..=100_000))]
    pub magail_paper_episodes: u64,
    /// Robots (PoseStamped topics) that `bench observer` publishes.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub robots: u32,
    /// Poses per second per robot in `bench observer`.
    #[arg(long, default_value_t = 100.0, value_parser = positive_seconds)]
    pub rate_hz: f64,
    /// Seconds `bench observer` publishes for.
    #[arg(long, default_value_t = 60.0, value_parser = positive_seconds)]
    pub observer_seconds: f64,
    /// Minutes `bench soak` records for.
    #[arg(long, default_value_t = 60.0, value_parser = positive_seconds)]
    pub minutes: f64,
    /// `bench soak`: the observer starts a new bag file every this many seconds.
    #[arg(long = "split-every", default_value_t = 60.0, value_parser = positive_seconds)]
    pub split_every_s: f64,
    /// Control ticks timed at each swarm size by `bench replay`.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u32).range(10..=1_000_000))]
    pub ticks: u32,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The JSON object `bench --json` prints.
type Json = serde_json::Map<String, serde_json::Value>;

/// `swarmtwin bench`.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let want = |b: BenchWhich| args.which.is_none_or(|w| w == b);
    let mut json = Json::new();
    machine(args, &mut json)?;
    if want(BenchWhich::Env) {
        env(args, &mut json)?;
    }
    if want(BenchWhich::Train) {
        train(args, &mut json)?;
    }
    if want(BenchWhich::Bag) {
        bag(args, &mut json)?;
    }
    // These two open DDS sockets (a private domain, discovery on loopback).
    if want(BenchWhich::Replay) {
        replay(args, &mut json)?;
    }
    if want(BenchWhich::Observer) {
        observer(args, &mut json)?;
    }
    // An hour unless --minutes says otherwise: only when asked for by name.
    if args.which == Some(BenchWhich::Soak) {
        soak(args, &mut json)?;
    }
    // Minutes at 100 agents; last, as the memory it leaves held (the allocator
    // keeps it) would count towards any later part's peak.
    if want(BenchWhich::Magail) {
        magail(args, &mut json)?;
    }
    if args.json {
        println!("{}", serde_json::Value::Object(json));
    }
    Ok(())
}

/// The machine the figures come from.
fn machine(args: &BenchArgs, json: &mut Json) -> anyhow::Result<()> {
    let machine = Machine::here();
    if !args.json {
        println!(
            "machine: {}, {} cores, {:.1} GiB, backend {}",
            machine.cpu,
            machine.cores,
            machine.memory_gib,
            swarm_learn::backend::BACKEND_NAME
        );
    }
    json.insert("machine".into(), serde_json::to_value(&machine)?);
    Ok(())
}

/// Each part's own peak memory (the high-water mark is reset before it), as
/// `key`.
fn peak(json: &mut Json, key: &str, quiet: bool) {
    let mib = own_peak_rss_mib();
    if !quiet {
        println!("  peak memory {mib:.0} MiB");
    }
    json.insert(key.into(), mib.into());
}

/// The control layer's throughput and the motion layer's real-time factor.
fn env(args: &BenchArgs, json: &mut Json) -> anyhow::Result<()> {
    reset_peak_rss();
    let env = bench_env(args.envs, args.seconds)?;
    if !args.json {
        println!(
            "control layer, 1 thread, {} environments, actions drawn beforehand:",
            env.envs
        );
        for f in &env.by_scenario {
            println!(
                "  {:<20} {:>8.2} M agent-steps/s",
                f.scenario,
                f.agent_steps_per_s / 1e6
            );
        }
        println!(
            "  slowest              {:>8.2} M agent-steps/s",
            env.agent_steps_per_s / 1e6
        );
        for f in &env.larger {
            println!(
                "  {:<20} {:>8.2} M agent-steps/s",
                f.scenario,
                f.agent_steps_per_s / 1e6
            );
        }
        println!(
            "motion layer, {} drones at {} Hz physics: {:.0}x real time",
            env.motion_drones, env.motion_physics_rate_hz, env.motion_realtime_factor
        );
    }
    merge(json, serde_json::to_value(&env)?);
    peak(json, "env_peak_rss_mib", args.json);
    Ok(())
}

/// PS-MAPPO training throughput.
fn train(args: &BenchArgs, json: &mut Json) -> anyhow::Result<()> {
    reset_peak_rss();
    let train = bench_train(args.updates)?;
    if !args.json {
        println!(
            "PS-MAPPO on {} ({} envs, {} agent-steps per update, {} epochs, {}): {:.0} agent-steps/s, {:.0} ms per update, {:.0}% of the time in rollouts; actor forward on 96 rows {:.1} us",
            train.train_scenario,
            train.train_n_envs,
            train.train_batch,
            train.train_ppo_epochs,
            train.train_backend,
            train.train_agent_steps_per_s,
            train.train_update_ms,
            100.0 * train.train_rollout_share,
            train.inference_us_batch96
        );
    }
    merge(json, serde_json::to_value(&train)?);
    peak(json, "train_peak_rss_mib", args.json);
    Ok(())
}

/// Bag writing, reading and ingestion.
fn bag(args: &BenchArgs, json: &mut Json) -> anyhow::Result<()> {
    reset_peak_rss();
    let bag = bench_bag(args.pool_episodes)?;
    if !args.json {
        println!(
            "bags: write {:.2} M PoseStamped/s, read + decode {:.2} M/s ({} messages); ingest {} episodes ({} messages, {:.0} MiB) in {:.2} s",
            bag.bag_write_msgs_per_s / 1e6,
            bag.bag_read_msgs_per_s / 1e6,
            bag.bag_messages,
            bag.bag_pool_episodes,
            bag.bag_pool_messages,
            bag.bag_pool_bytes as f64 / 1048576.0,
            bag.bag_ingest_pool_s
        );
    }
    merge(json, serde_json::to_value(&bag)?);
    peak(json, "bag_peak_rss_mib", args.json);
    Ok(())
}

/// The replay node's control tick over loopback DDS.
fn replay(args: &BenchArgs, json: &mut Json) -> anyhow::Result<()> {
    reset_peak_rss();
    let r = swarm_replay::bench::bench_replay(args.ticks as usize)?;
    if !args.json {
        for f in &r.replay {
            println!(
                "replay tick {:<18} {:>4} agents, goals {:<9}: p50 {:.3} ms, p99 {:.3} ms (planner p99 {:.3} ms, publishing p99 {:.3} ms; {} ticks, {} of {} goals received)",
                f.scenario,
                f.agents,
                f.goals,
                f.tick_p50_ms,
                f.tick_p99_ms,
                f.plan_p99_ms,
                f.publish_p99_ms,
                f.ticks,
                f.goals_received,
                f.ticks * f.agents
            );
        }
    }
    if !args.json {
        println!("  peak memory {:.0} MiB", r.replay_peak_rss_mib);
    }
    merge(json, serde_json::to_value(&r)?);
    Ok(())
}

/// The observer over loopback DDS.
fn observer(args: &BenchArgs, json: &mut Json) -> anyhow::Result<()> {
    let obs = swarm_observer::bench::bench_observer(
        args.robots as usize,
        args.rate_hz,
        args.observer_seconds,
    )?;
    if !args.json {
        println!(
            "observer: {} robots x {} Hz for {} s over loopback DDS: {:.0} msgs/s written, {} of {} lost (ratio {:.2e}), latency p50 {:.2} ms p99 {:.2} ms, peak memory {:.0} MiB",
            obs.observer_robots,
            obs.observer_rate_hz,
            obs.observer_seconds,
            obs.observer_msgs_per_s,
            obs.observer_published - obs.observer_written.min(obs.observer_published),
            obs.observer_published,
            obs.observer_drop_ratio,
            obs.observer_latency_p50_ms,
            obs.observer_latency_p99_ms,
            obs.observer_peak_rss_mib
        );
    }
    merge(json, serde_json::to_value(&obs)?);
    Ok(())
}

/// An hour (or `--minutes`) of recording with bag splitting.
fn soak(args: &BenchArgs, json: &mut Json) -> anyhow::Result<()> {
    let s = swarm_observer::soak::bench_soak(
        args.robots as usize,
        args.rate_hz,
        args.minutes,
        args.split_every_s,
    )?;
    if !args.json {
        println!(
            "soak: {} robots x {} Hz for {} min over loopback DDS, a new file every {} s: {} of {} lost; {} files, {:.1} MB; longest pause {:.0} ms; observer memory {:.1} MiB at the start, {:.1} after the first minute, {:.1} at the end ({:+.1}%)",
            s.soak_robots,
            s.soak_rate_hz,
            s.soak_minutes,
            s.soak_split_every_s,
            s.soak_lost,
            s.soak_published,
            s.soak_bag_files,
            s.soak_bag_mb,
            s.soak_max_pause_ms,
            s.soak_rss_start_mib,
            s.soak_rss_first_minute_mib,
            s.soak_rss_end_mib,
            100.0 * s.soak_rss_growth
        );
    }
    merge(json, serde_json::to_value(&s)?);
    Ok(())
}

/// MA-GAIL throughput by swarm size, and MA-GAIL with the paper's preset
/// against its generator alone.
fn magail(args: &BenchArgs, json: &mut Json) -> anyhow::Result<()> {
    let m = bench_magail(args.magail_episodes, args.magail_paper_episodes)?;
    if !args.json {
        println!(
            "MA-GAIL, paper preset, aggregation, {} learner episodes: {:.1} s ({} discriminator trainings); its generator's PS-MAPPO alone on the environment's reward: {:.1} s; MA-GAIL / PS-MAPPO {:.2} (CPU time {:.1} s / {:.1} s = {:.2})",
            m.magail_paper_episodes,
            m.magail_paper_wall_s,
            m.magail_paper_disc_trainings,
            m.magail_paper_mappo_wall_s,
            m.magail_over_mappo,
            m.magail_paper_cpu_s,
            m.magail_paper_mappo_cpu_s,
            m.magail_over_mappo_cpu
        );
        for f in &m.magail {
            println!(
                "MA-GAIL {:<18} {:>4} agents: {:>9.0} agent-steps/s ({:.1} s for {} episodes; peak memory {:.0} MiB)",
                f.scenario,
                f.agents,
                f.agent_steps_per_s,
                f.wall_s,
                m.magail_episodes,
                f.peak_rss_mib
            );
        }
        println!(
            "MA-GAIL throughput at 100 agents / at 3: {:.3}",
            m.magail_throughput_n100_over_n3
        );
    }
    merge(json, serde_json::to_value(&m)?);
    for f in &m.magail {
        json.insert(
            format!("magail_agent_steps_per_s_n{}", f.agents),
            f.agent_steps_per_s.into(),
        );
        json.insert(
            format!("magail_peak_rss_mib_n{}", f.agents),
            f.peak_rss_mib.into(),
        );
    }
    Ok(())
}

fn merge(into: &mut Json, value: serde_json::Value) {
    if let serde_json::Value::Object(map) = value {
        into.extend(map);
    }
}
