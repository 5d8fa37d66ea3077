//! `swarmtwin train-expert`: PS-MAPPO on a scenario's true reward until the return
//! plateaus, with a progress bar, a training-curve CSV and PNG, periodic
//! checkpoints and `--resume`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use serde::Serialize;
use swarm_learn::eval::choose_action_selection;
use swarm_learn::model::{ModelCard, PolicyModel, TrainingCard};
use swarm_learn::{Mappo, MappoConfig};
use swarm_sim::stats::mean;
use swarm_sim::{N_ACTIONS, Scenario};

use swarm_figures::plot::{Series, line_chart};
use swarm_models::model_io::{load_checkpoint, save_checkpoint, save_model};
use swarm_reconstruction::progress::bar;

/// What `swarmtwin train-expert` trains.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Scenario name or file.
    pub scenario: String,
    /// Stop after this many learner episodes at the latest.
    pub episodes: u64,
    /// Seed of the networks and of every episode.
    pub seed: u64,
    /// The model folder to write.
    pub out: Option<PathBuf>,
    /// Continue the run in this folder from its last checkpoint.
    pub resume: Option<PathBuf>,
    /// PS-MAPPO settings (TOML; any field of the config, the rest default).
    pub config: Option<PathBuf>,
    /// Stop once the smoothed return has not improved for this many episodes.
    pub patience: u64,
    /// Never stop for a plateau before this many episodes.
    pub min_episodes: u64,
    /// Seconds between checkpoints.
    pub checkpoint_every_s: f64,
}

/// One row of the training curve.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveRow {
    /// Learner episodes so far.
    pub episodes: u64,
    /// Wall seconds of training so far (across resumes).
    pub wall_s: f64,
    /// Mean true return of this update's rollout (sampled actions).
    pub mean_return: f64,
    /// Mean of the last [`SMOOTHING`] rows' returns.
    pub smoothed_return: f64,
    /// Surrogate policy loss.
    pub policy_loss: f64,
    /// Value loss.
    pub value_loss: f64,
    /// Policy entropy, nats.
    pub entropy: f64,
}

/// Validation episodes that decide between greedy and sampled actions.
pub const VALIDATION_EPISODES: usize = 200;
/// Seed of the validation episodes (evaluations report other seeds).
pub const VALIDATION_SEED: u64 = 0x7A11_DA7E;

/// Rows averaged into the smoothed return.
pub const SMOOTHING: usize = 10;

const HEADER: &str = "episodes,wall_s,mean_return,smoothed_return,policy_loss,value_loss,entropy";

/// The curve as CSV text.
pub fn curve_csv(rows: &[CurveRow]) -> String {
    let mut out = String::from(HEADER);
    out.push('\n');
    for r in rows {
        out.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            r.episodes,
            r.wall_s,
            r.mean_return,
            r.smoothed_return,
            r.policy_loss,
            r.value_loss,
            r.entropy
        ));
    }
    out
}

/// Parses a curve written by [`curve_csv`].
pub fn parse_curve(text: &str) -> anyhow::Result<Vec<CurveRow>> {
    let mut lines = text.lines();
    if lines.next() != Some(HEADER) {
        bail!("curve.csv does not start with `{HEADER}`");
    }
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, line)| {
            let f: Vec<&str> = line.split(',').collect();
            let num = |k: usize| -> anyhow::Result<f64> {
                f.get(k).and_then(|v| v.parse().ok()).with_context(|| {
                    format!("curve.csv line {}: field {} is not a number", i + 2, k + 1)
                })
            };
            Ok(CurveRow {
                episodes: num(0)? as u64,
                wall_s: num(1)?,
                mean_return: num(2)?,
                smoothed_return: num(3)?,
                policy_loss: num(4)?,
                value_loss: num(5)?,
                entropy: num(6)?,
            })
        })
        .collect()
}

/// The first wall time at which the smoothed return covered 95% of the way from
/// its first value to its final (plateau) value.
pub fn time_to_95(rows: &[CurveRow]) -> Option<f64> {
    let first = rows.first()?.smoothed_return;
    let last = rows.last()?.smoothed_return;
    let target = first + 0.95 * (last - first);
    let rising = last >= first;
    rows.iter()
        .find(|r| {
            if rising {
                r.smoothed_return >= target
            } else {
                r.smoothed_return <= target
            }
        })
        .map(|r| r.wall_s)
}

/// The plateau rule: the best smoothed return so far, and when it was set; a
/// row improves on it only by rising more than 0.01 above it.
fn improve(best: &mut f64, best_at: &mut u64, row: &CurveRow) {
    let gain = row.smoothed_return - *best;
    if !best.is_finite() || row.smoothed_return > *best + 0.01 * gain.abs().max(1.0) {
        *best = best.max(row.smoothed_return);
        *best_at = row.episodes;
    }
}

/// The mean of the last [`SMOOTHING`] returns: those of `rows` before, then
/// `latest`.
fn smoothed(rows: &[CurveRow], latest: f64) -> f64 {
    let window: Vec<f64> = rows
        .iter()
        .rev()
        .take(SMOOTHING - 1)
        .map(|r| r.mean_return)
        .chain([latest])
        .collect();
    mean(&window)
}

/// What `train-expert` reports.
#[derive(Debug, Serialize)]
pub struct TrainReport {
    /// Scenario.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Learner episodes in total.
    pub episodes: u64,
    /// Wall time in total, seconds (across resumes).
    pub wall_time_s: f64,
    /// Smoothed true return at the end (sampled actions).
    pub final_return: f64,
    /// When the smoothed return first covered 95% of its rise to the plateau.
    pub time_to_95pct_s: Option<f64>,
    /// Why training stopped: `plateau` or `episodes`.
    pub stopped: &'static str,
    /// Agent-steps of experience consumed per wall second in this run of the command (since its start or its resume).
    pub train_agent_steps_per_s: f64,
    /// Share of this run's wall time spent rolling out.
    pub rollout_share: f64,
    /// How the model chooses actions (`greedy` or `sample`).
    pub action_selection: String,
    /// Validation mean return with greedy actions.
    pub validation_greedy_return: f64,
    /// Validation mean return with sampled actions.
    pub validation_sampled_return: f64,
    /// The model folder.
    pub out: PathBuf,
}

fn load_config(path: Option<&Path>) -> anyhow::Result<MappoConfig> {
    let config: MappoConfig = swarm_models::model_io::load_toml(path)?;
    if let Some(path) = path {
        config
            .validate()
            .with_context(|| format!("{}", path.display()))?;
    }
    Ok(config)
}

/// The run `args` asks for: its folder, and the trainer with its curve so far
/// (restored from the checkpoint when resuming, else fresh).
fn open_run(
    args: &Settings,
    scenario: &Scenario,
) -> anyhow::Result<(PathBuf, Mappo, Vec<CurveRow>)> {
    let out = match (&args.out, &args.resume) {
        (Some(out), _) => out.clone(),
        (None, Some(resume)) => resume.clone(),
        (None, None) => {
            bail!("say where the model goes with --out DIR (or continue a run with --resume DIR)")
        }
    };
    let (mappo, rows) = match &args.resume {
        Some(run) => {
            let (checkpoint, curve) = load_checkpoint(run)?;
            let mappo = Mappo::resume(scenario, &checkpoint)
                .with_context(|| format!("resuming from {}", run.display()))?;
            (mappo, parse_curve(&curve)?)
        }
        None => {
            if out.join(swarm_models::model_io::CHECKPOINT).exists() {
                bail!(
                    "{} already holds a training run; continue it with --resume {} or choose another --out",
                    out.display(),
                    out.display()
                );
            }
            let config = load_config(args.config.as_deref())?;
            (Mappo::new(scenario, config, args.seed)?, Vec::new())
        }
    };
    Ok((out, mappo, rows))
}

/// How this run of the command trained (a resumed run counts from its resume).
struct Stint {
    /// Why it stopped: `plateau` or `episodes`.
    stopped: &'static str,
    /// Its wall seconds.
    wall_s: f64,
    /// Of those, the time spent rolling out.
    rollout_time: Duration,
    /// Agent-steps of experience consumed.
    agent_steps: u64,
}

/// Trains `mappo` until the plateau rule or the episode budget stops it,
/// appending to `rows` and checkpointing into `out` as `args` says.
fn train_stint(
    args: &Settings,
    scenario: &Scenario,
    mappo: &mut Mappo,
    rows: &mut Vec<CurveRow>,
    out: &Path,
) -> anyhow::Result<Stint> {
    let max_episodes = args.episodes;
    let wall_before = rows.last().map_or(0.0, |r| r.wall_s);
    let bar = bar(
        max_episodes,
        format!("train-expert {}", scenario.name),
        "episodes",
        false,
    );
    bar.set_position(mappo.episodes());

    let started = Instant::now();
    let mut last_checkpoint = Instant::now();
    let (mut rollout_time, mut agent_steps) = (Duration::ZERO, 0u64);
    // Replay the plateau rule over the restored curve, so a resumed run stops
    // where the uninterrupted one would.
    let (mut best, mut best_at) = (f64::NEG_INFINITY, 0u64);
    for r in rows.iter() {
        improve(&mut best, &mut best_at, r);
    }
    let stopped = loop {
        if mappo.episodes() >= max_episodes {
            break "episodes";
        }
        let t0 = Instant::now();
        let rollout = mappo.collect()?;
        let rewards = rollout.true_rewards.clone();
        let returns: Vec<f64> = rollout
            .episode_returns
            .iter()
            .map(|&r| f64::from(r))
            .collect();
        let mean_return = mean(&returns);
        agent_steps += rewards.len() as u64;
        rollout_time += t0.elapsed();
        let stats = mappo.update(&rewards)?;
        let smoothed = smoothed(rows, mean_return);
        rows.push(CurveRow {
            episodes: mappo.episodes(),
            wall_s: wall_before + started.elapsed().as_secs_f64(),
            mean_return,
            smoothed_return: smoothed,
            policy_loss: f64::from(stats.policy_loss),
            value_loss: f64::from(stats.value_loss),
            entropy: f64::from(stats.entropy),
        });
        bar.set_position(mappo.episodes());
        bar.set_message(format!("mean return {smoothed:.2}"));

        if let Some(row) = rows.last() {
            improve(&mut best, &mut best_at, row);
        }
        if mappo.episodes() >= args.min_episodes && mappo.episodes() - best_at >= args.patience {
            break "plateau";
        }
        if last_checkpoint.elapsed() >= Duration::from_secs_f64(args.checkpoint_every_s) {
            save_checkpoint(out, &mappo.checkpoint()?, &curve_csv(rows))?;
            last_checkpoint = Instant::now();
        }
    };
    bar.finish_and_clear();
    Ok(Stint {
        stopped,
        wall_s: started.elapsed().as_secs_f64(),
        rollout_time,
        agent_steps,
    })
}

/// How the expert chooses actions, and its validation returns greedy and sampled.
type Selection = (&'static str, f64, f64);

/// Cards the trained expert (its actions greedy or sampled, whichever does
/// better on validation episodes) and writes the model folder with its curve.
fn save_expert(
    out: &Path,
    scenario: &Scenario,
    mappo: &Mappo,
    rows: &[CurveRow],
    seed: u64,
) -> anyhow::Result<Selection> {
    let final_return = rows.last().map_or(f64::NAN, |r| r.smoothed_return);
    let wall_time_s = rows.last().map_or(0.0, |r| r.wall_s);
    let record = mappo.actor_record()?;
    let config = serde_json::to_value(mappo.config())?;
    let mut card = ModelCard::new(
        "ps-mappo",
        scenario,
        vec![
            scenario.obs_dim(),
            mappo.config().hidden,
            mappo.config().hidden,
            N_ACTIONS,
        ],
        config,
        TrainingCard {
            seed,
            episodes: mappo.episodes(),
            updates: mappo.updates(),
            wall_time_s,
            final_return: Some(final_return),
        },
        &record,
    );
    // Greedy or sampled actions: whichever does better on validation episodes
    // (a seed stream no report uses).
    let model = PolicyModel::from_actor(card.clone(), mappo.policy());
    let selection = choose_action_selection(
        &model,
        scenario,
        VALIDATION_EPISODES,
        VALIDATION_SEED ^ seed,
    )?;
    card.action_selection = selection.0.into();
    save_model(out, &card, &record)?;
    std::fs::write(out.join("training_curve.csv"), curve_csv(rows))
        .with_context(|| format!("writing {}", out.join("training_curve.csv").display()))?;
    let points = |f: fn(&CurveRow) -> f64| rows.iter().map(|r| (r.episodes as f64, f(r))).collect();
    line_chart(
        &out.join("training_curve.png"),
        &format!("PS-MAPPO expert, {}", scenario.name),
        "learner episodes",
        "true episode return",
        &[
            Series {
                label: "mean return per update",
                points: points(|r| r.mean_return),
            },
            Series {
                label: "smoothed (10 updates)",
                points: points(|r| r.smoothed_return),
            },
        ],
    )?;
    Ok(selection)
}

/// Trains an expert as `args` says and writes the model folder.
pub fn train_expert(args: &Settings) -> anyhow::Result<TrainReport> {
    let scenario = Scenario::resolve(&args.scenario)?;
    let (out, mut mappo, mut rows) = open_run(args, &scenario)?;
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let seed = mappo.checkpoint()?.state.seed;
    let stint = train_stint(args, &scenario, &mut mappo, &mut rows, &out)?;
    save_checkpoint(&out, &mappo.checkpoint()?, &curve_csv(&rows))?;
    let (selection, greedy_return, sampled_return) =
        save_expert(&out, &scenario, &mappo, &rows, seed)?;
    Ok(TrainReport {
        scenario: scenario.name.clone(),
        seed,
        episodes: mappo.episodes(),
        wall_time_s: rows.last().map_or(0.0, |r| r.wall_s),
        final_return: rows.last().map_or(f64::NAN, |r| r.smoothed_return),
        time_to_95pct_s: time_to_95(&rows),
        stopped: stint.stopped,
        train_agent_steps_per_s: stint.agent_steps as f64 / stint.wall_s.max(1e-9),
        rollout_share: stint.rollout_time.as_secs_f64() / stint.wall_s.max(1e-9),
        action_selection: selection.into(),
        validation_greedy_return: greedy_return,
        validation_sampled_return: sampled_return,
        out,
    })
}

/// The report as `swarmtwin train-expert` prints it.
pub fn text(report: &TrainReport) -> String {
    format!(
        "trained {} expert: {} episodes in {:.1} s (stopped at {}), smoothed return {:.3}, 95% of the rise after {}; model in {}\n",
        report.scenario,
        report.episodes,
        report.wall_time_s,
        report.stopped,
        report.final_return,
        report
            .time_to_95pct_s
            .map_or("-".to_string(), |t| format!("{t:.1} s")),
        report.out.display()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(episodes: u64, wall_s: f64, smoothed: f64) -> CurveRow {
        CurveRow {
            episodes,
            wall_s,
            mean_return: smoothed,
            smoothed_return: smoothed,
            policy_loss: 0.1,
            value_loss: 0.2,
            entropy: 1.5,
        }
    }

    #[test]
    fn curve_round_trips_through_csv() {
        let rows = vec![row(32, 0.5, -20.0), row(64, 1.0, 3.25)];
        assert_eq!(parse_curve(&curve_csv(&rows)).unwrap(), rows);
        assert!(parse_curve("nope\n1,2").is_err());
    }

    #[test]
    fn time_to_95_finds_the_first_crossing() {
        let rows = vec![
            row(1, 1.0, -30.0),
            row(2, 2.0, 50.0),
            row(3, 3.0, 97.0),
            row(4, 4.0, 100.0),
        ];
        // 95% of the way from -30 to 100 is 93.5: first reached at 3 s.
        assert_eq!(time_to_95(&rows), Some(3.0));
    }
}
