//! `swarmtwin reconstruct`: bags in, a reconstructed policy out (MA-GAIL).

use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use swarm_learn::magail::{Magail, MagailConfig};
use swarm_learn::model::{ModelCard, TrainingCard};
use swarm_sim::{N_ACTIONS, Scenario};

use crate::Outcome;
use crate::bags_cmd::load_demonstrations;
use crate::cli::{Algo, ReconstructArgs};
use crate::model_io::save_model;
use crate::plot::{Series, line_chart};

/// What `reconstruct --json` prints.
#[derive(Debug, Serialize)]
pub struct ReconstructReport {
    /// Scenario.
    pub scenario: String,
    /// Algorithm.
    pub algo: &'static str,
    /// Demonstrations used.
    pub demos: usize,
    /// Learner episodes.
    pub episodes: u64,
    /// Wall time, seconds.
    pub wall_time_s: f64,
    /// True return of the last rollouts (the scenario's reward, never trained on).
    pub final_true_return: f64,
    /// The model folder.
    pub out: String,
}

/// Runs a reconstruction.
pub fn reconstruct(args: &ReconstructArgs) -> anyhow::Result<ReconstructReport> {
    if args.algo != Algo::MaGail {
        return Err(Outcome::NotBuilt {
            command: "reconstruct --algo bc|ps-airl",
            issue: "the baselines of issue 5",
        }
        .into());
    }
    let scenario = Scenario::resolve(&args.scenario)?;
    if args.out.join(crate::model_io::CARD).exists() {
        bail!(
            "{} already holds a model; choose another --out (nothing was overwritten)",
            args.out.display()
        );
    }
    let mut demos = load_demonstrations(&args.bags, &scenario, &args.source)?;
    if demos.len() < args.demos {
        eprintln!(
            "reconstruct: the bags hold {} complete demonstrations; using all of them (--demos {} asked for more)",
            demos.len(),
            args.demos
        );
    }
    demos.truncate(args.demos.max(1));
    let config = MagailConfig {
        episodes: args.episodes,
        ..MagailConfig::default()
    };
    let mut magail = Magail::new(&scenario, &demos, config.clone(), args.seed)?;
    let bar = ProgressBar::new(args.episodes);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} episodes, {per_sec}, {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_prefix(format!("reconstruct {} (ma-gail)", scenario.name));
    let start = Instant::now();
    let mut csv = String::from(
        "episodes,wall_s,true_return,disc_reward,disc_accuracy,policy_loss,value_loss,entropy\n",
    );
    let (mut truth, mut disc) = (Vec::new(), Vec::new());
    let mut last = Vec::new();
    while !magail.done() {
        let s = magail.iterate()?;
        let wall = start.elapsed().as_secs_f64();
        csv.push_str(&format!(
            "{},{:.3},{:.5},{:.5},{},{:.6},{:.6},{:.6}\n",
            s.episodes,
            wall,
            s.true_return,
            s.disc_reward,
            if s.disc_accuracy.is_finite() {
                format!("{:.4}", s.disc_accuracy)
            } else {
                String::new()
            },
            s.update.policy_loss,
            s.update.value_loss,
            s.update.entropy
        ));
        truth.push((s.episodes as f64, s.true_return));
        disc.push((s.episodes as f64, s.disc_reward));
        last.push(s.true_return);
        bar.set_position(s.episodes);
        bar.set_message(format!("true return {:.2}", s.true_return));
    }
    bar.finish_and_clear();
    let wall_time_s = start.elapsed().as_secs_f64();
    let tail: Vec<f64> = last.iter().rev().take(10).copied().collect();
    let final_true_return = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
    let generator = magail.generator();
    let record = generator.actor_record()?;
    let hidden = config.mappo.hidden;
    let mut card = ModelCard::new(
        "ma-gail",
        &scenario,
        vec![scenario.obs_dim(), hidden, hidden, N_ACTIONS],
        serde_json::json!({
            "algorithm": config,
            "data": {
                "bags": args.bags.iter().map(|b| b.display().to_string()).collect::<Vec<_>>(),
                "demonstrations": demos.len(),
                "demonstrations_digest": swarm_learn::model::content_hash(serde_json::to_string(&demos)?.as_bytes()),
            },
        }),
        TrainingCard {
            seed: args.seed,
            episodes: generator.episodes(),
            updates: generator.updates(),
            wall_time_s,
            final_return: final_true_return,
        },
        &record,
    );
    // The learner imitates the experts' state distribution under its stochastic
    // policy, so it flies as it was trained.
    card.action_selection = swarm_learn::eval::SAMPLE.into();
    save_model(&args.out, &card, &record)?;
    std::fs::write(args.out.join("training_curve.csv"), csv)
        .with_context(|| format!("writing {}", args.out.join("training_curve.csv").display()))?;
    line_chart(
        &args.out.join("training_curve.png"),
        &format!("MA-GAIL, {}", scenario.name),
        "learner episodes",
        "per episode",
        &[
            Series {
                label: "true return (never trained on)",
                points: truth,
            },
            Series {
                label: "discriminator reward per agent-step",
                points: disc,
            },
        ],
    )?;
    Ok(ReconstructReport {
        scenario: scenario.name.clone(),
        algo: "ma-gail",
        demos: demos.len(),
        episodes: generator.episodes(),
        wall_time_s,
        final_true_return,
        out: args.out.display().to_string(),
    })
}

/// `swarmtwin reconstruct`.
pub fn run(args: &ReconstructArgs) -> anyhow::Result<()> {
    let r = reconstruct(args)?;
    if args.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "reconstructed {} with {} from {} demonstrations: {} learner episodes in {:.1} s, true return {:.3}; model in {}",
            r.scenario, r.algo, r.demos, r.episodes, r.wall_time_s, r.final_true_return, r.out
        );
    }
    Ok(())
}
