//! `bench magail`: MA-GAIL's throughput at 3, 10, 30 and 100 agents, and a
//! reconstruction with the paper's preset timed against its own generator's
//! PS-MAPPO alone, in the same process.

use std::time::{Duration, Instant};

use serde::Serialize;
use swarm_learn::magail::{Magail, MagailConfig};
use swarm_learn::{Mappo, MappoConfig};
use swarm_sim::{Init, RandomPolicy, Scenario, Track};

use super::own_peak_rss_mib;

/// MA-GAIL throughput at one swarm size.
#[derive(Debug, Serialize)]
pub struct MagailFigure {
    /// Scenario.
    pub scenario: String,
    /// Agents (and discriminators).
    pub agents: usize,
    /// Learner agent-steps per wall second, rollouts, discriminator trainings and
    /// generator updates included.
    pub agent_steps_per_s: f64,
    /// Wall seconds of the run.
    pub wall_s: f64,
    /// This run's peak resident memory, MiB.
    pub peak_rss_mib: f64,
}

/// What `bench magail` measures.
#[derive(Debug, Serialize)]
pub struct MagailBench {
    /// `aggregation` (3 agents) and the larger swarms, in order of size.
    pub magail: Vec<MagailFigure>,
    /// Agent-steps per second at 100 agents over that at 3.
    pub magail_throughput_n100_over_n3: f64,
    /// Learner episodes per run.
    pub magail_episodes: u64,
    /// How: the default preset without the BC warm start (so the figure is the
    /// adversarial loop's), on 8 random-swarm demonstrations; one discriminator
    /// head per agent, the heads grouped into networks of half of them (three
    /// of one at 3 agents), each trained and scoring on a thread of its own.
    pub magail_setting: &'static str,
    /// Wall time of MA-GAIL with the paper's preset over that of its generator's
    /// PS-MAPPO alone (the environment's reward instead of the discriminators'),
    /// for the same learner episodes on aggregation.
    pub magail_over_mappo: f64,
    /// Learner episodes of both runs (whole rollouts of the generator's
    /// `n_envs`).
    pub magail_paper_episodes: u64,
    /// Wall seconds of the MA-GAIL run: its construction, every iteration and
    /// the final policy's scoring.
    pub magail_paper_wall_s: f64,
    /// Wall seconds of PS-MAPPO alone: its construction, rollouts and updates.
    pub magail_paper_mappo_wall_s: f64,
    /// CPU seconds of the MA-GAIL run over those of PS-MAPPO alone (every
    /// thread of the process; less sensitive to other processes on the machine
    /// than the wall times; NaN where `/proc/self/stat` cannot be read).
    pub magail_over_mappo_cpu: f64,
    /// CPU seconds of the MA-GAIL run (every thread of the process).
    pub magail_paper_cpu_s: f64,
    /// CPU seconds of PS-MAPPO alone.
    pub magail_paper_mappo_cpu_s: f64,
    /// Discriminator trainings in the MA-GAIL run.
    pub magail_paper_disc_trainings: u64,
    /// How the two runs are made.
    pub magail_paper_setting: &'static str,
}

/// Times MA-GAIL for `episodes` learner episodes at 3, 10, 30 and 100 agents,
/// then MA-GAIL with the paper's preset against its generator alone for
/// `paper_episodes` ([`paper_against_generator`]).
pub fn bench_magail(episodes: u64, paper_episodes: u64) -> anyhow::Result<MagailBench> {
    let paper = paper_against_generator(paper_episodes)?;
    let mut scenarios = vec![Scenario::resolve("aggregation")?];
    scenarios.extend(Scenario::large()?);
    let mut figures = Vec::new();
    for scenario in &scenarios {
        let demos = random_demos(scenario, 8)?;
        let config = MagailConfig {
            episodes,
            warm_start_epochs: 0,
            ..MagailConfig::default()
        };
        swarm_proc::reset_peak_rss();
        let start = Instant::now();
        let mut run = Magail::new(scenario, &demos, config, 1)?;
        while !run.done() {
            run.iterate()?;
        }
        let wall = start.elapsed().as_secs_f64();
        let steps = run.episodes() * u64::from(scenario.episode.steps) * scenario.n_agents() as u64;
        figures.push(MagailFigure {
            scenario: scenario.name.clone(),
            agents: scenario.n_agents(),
            agent_steps_per_s: steps as f64 / wall,
            wall_s: wall,
            peak_rss_mib: own_peak_rss_mib(),
        });
    }
    let rate = |n: usize| {
        figures
            .iter()
            .find(|f| f.agents == n)
            .map_or(f64::NAN, |f| f.agent_steps_per_s)
    };
    Ok(MagailBench {
        magail_throughput_n100_over_n3: rate(100) / rate(3),
        magail: figures,
        magail_episodes: episodes,
        magail_setting: "default preset (learner memory 512 MiB), no warm start, 8 random-swarm demonstrations; n discriminator heads as grouped networks of n / 2 heads (3 of one at 3 agents), one thread each",
        magail_over_mappo: paper.magail.as_secs_f64() / paper.mappo.as_secs_f64(),
        magail_paper_episodes: paper.episodes,
        magail_paper_wall_s: paper.magail.as_secs_f64(),
        magail_paper_mappo_wall_s: paper.mappo.as_secs_f64(),
        magail_over_mappo_cpu: paper.magail_cpu_s / paper.mappo_cpu_s,
        magail_paper_cpu_s: paper.magail_cpu_s,
        magail_paper_mappo_cpu_s: paper.mappo_cpu_s,
        magail_paper_disc_trainings: paper.disc_trainings,
        magail_paper_setting: "aggregation, MA-GAIL with the paper's preset (seed 1) on 400 random-swarm demonstrations, against PS-MAPPO with the same generator settings and seed on the environment's reward; one iteration of each in turn, each timed alone",
    })
}

/// Episodes of the random swarm in `scenario`, as demonstrations.
fn random_demos(scenario: &Scenario, count: usize) -> anyhow::Result<Vec<Track>> {
    Ok(
        swarm_sim::run_episodes(scenario, &mut RandomPolicy, count, 3, &Init::Random, true)?
            .into_iter()
            .filter_map(|e| e.cells)
            .collect(),
    )
}

/// The two runs' wall times and CPU seconds.
struct PaperTimes {
    magail: Duration,
    mappo: Duration,
    magail_cpu_s: f64,
    mappo_cpu_s: f64,
    episodes: u64,
    disc_trainings: u64,
}

/// MA-GAIL with the paper's preset for `episodes` learner episodes on
/// aggregation, and PS-MAPPO with its generator's settings and seed on the
/// environment's reward for as many: an iteration of one, then of the other,
/// each timed on its own, so that a change in the machine's load falls on both.
fn paper_against_generator(episodes: u64) -> anyhow::Result<PaperTimes> {
    let scenario = Scenario::resolve("aggregation")?;
    let demos = random_demos(&scenario, 400)?;
    let config = MagailConfig {
        episodes,
        ..MagailConfig::paper()
    };
    let generator: MappoConfig = config.mappo.clone();
    let (mut magail, mut mappo) = (Clock::default(), Clock::default());
    let mut run = magail.time(|| Magail::new(&scenario, &demos, config, 1))?;
    let mut alone = mappo.time(|| Mappo::new(&scenario, generator, 1))?;
    let mut disc_trainings = 0;
    while !run.done() {
        let stats = magail.time(|| run.iterate())?;
        disc_trainings += u64::from(stats.disc_trained);
        mappo.time(|| -> Result<_, swarm_learn::LearnError> {
            let rewards = alone.collect()?.true_rewards.clone();
            alone.update(&rewards)
        })?;
    }
    anyhow::ensure!(
        alone.episodes() == run.episodes(),
        "the benchmark's PS-MAPPO ran {} episodes where MA-GAIL ran {}",
        alone.episodes(),
        run.episodes()
    );
    Ok(PaperTimes {
        magail: magail.wall,
        mappo: mappo.wall,
        magail_cpu_s: magail.cpu_s,
        mappo_cpu_s: mappo.cpu_s,
        episodes: run.episodes(),
        disc_trainings,
    })
}

/// Wall time and CPU seconds summed over the calls it timed.
#[derive(Default)]
struct Clock {
    wall: Duration,
    cpu_s: f64,
}

impl Clock {
    /// Runs `f`, adding its wall time and the process's CPU seconds to the sums.
    fn time<T>(&mut self, f: impl FnOnce() -> T) -> T {
        let (cpu, start) = (process_cpu_s(), Instant::now());
        let out = f();
        self.wall += start.elapsed();
        self.cpu_s += process_cpu_s() - cpu;
        out
    }
}

/// CPU seconds (user and system) of this process so far, every thread that
/// ever ran included: `/proc/self/stat`, in Linux's fixed 100 ticks a second;
/// NaN where it cannot be read.
fn process_cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // The fields after the command name, which is in parentheses: state is the
    // first of them, utime the 12th, stime the 13th.
    let ticks = stat.rsplit_once(')').map(|(_, rest)| {
        let fields: Vec<&str> = rest.split_whitespace().collect();
        let field = |k: usize| fields.get(k).and_then(|v| v.parse::<f64>().ok());
        field(11).zip(field(12)).map(|(user, system)| user + system)
    });
    ticks.flatten().map_or(f64::NAN, |t| t / 100.0)
}
