//! MA-GAIL checkpoints: everything a run needs to go on where it stopped
//! (generator, discriminators and their optimisers, the learner's rows, the
//! best snapshot, the curve so far and the job), written as one folder that is
//! swapped in whole.

use std::path::Path;

use anyhow::Context;
use swarm_learn::magail::{MagailCheckpoint, MagailState};
use swarm_learn::mappo::{Checkpoint, TrainerState};
use swarm_models::model_io::{
    checkpoint_folder, f32_bytes, f32_rows, swap_in_checkpoint, write_atomic,
};

use crate::ResumeJob;

/// Saves an MA-GAIL checkpoint under `run/checkpoint/`, with the training curve
/// so far and `job` (what the run was asked to do, for `--resume`).
pub fn save_magail_checkpoint(
    run: &Path,
    checkpoint: &MagailCheckpoint,
    curve_csv: &str,
    job: &ResumeJob,
) -> anyhow::Result<()> {
    swap_in_checkpoint(run, |dir| {
        let g = &checkpoint.generator;
        write_atomic(&dir.join("actor.bpk"), &g.actor)?;
        write_atomic(&dir.join("critic.bpk"), &g.critic)?;
        write_atomic(&dir.join("actor_optim.bin"), &g.actor_optim)?;
        write_atomic(&dir.join("critic_optim.bin"), &g.critic_optim)?;
        write_atomic(
            &dir.join("state.json"),
            serde_json::to_string_pretty(&g.state)?.as_bytes(),
        )?;
        for (k, (net, optim)) in checkpoint
            .discriminators
            .iter()
            .zip(&checkpoint.disc_optims)
            .enumerate()
        {
            write_atomic(&dir.join(format!("disc_block_{k}.bpk")), net)?;
            write_atomic(&dir.join(format!("disc_block_optim_{k}.bin")), optim)?;
        }
        write_atomic(&dir.join("learner.bin"), &f32_bytes(&checkpoint.learner))?;
        if let Some(best) = &checkpoint.best_record {
            write_atomic(&dir.join("best.bpk"), best)?;
        }
        write_atomic(&dir.join("curve.csv"), curve_csv.as_bytes())?;
        write_atomic(
            &dir.join("job.json"),
            serde_json::to_string_pretty(job)?.as_bytes(),
        )?;
        write_atomic(
            &dir.join("magail.json"),
            serde_json::to_string_pretty(&checkpoint.state)?.as_bytes(),
        )
    })
}

/// Reads an MA-GAIL checkpoint, its curve and its job.
pub fn load_magail_checkpoint(run: &Path) -> anyhow::Result<(MagailCheckpoint, String, ResumeJob)> {
    let dir = checkpoint_folder(run);
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read(&path).with_context(|| {
            format!(
                "reading {} (--resume needs a run folder written by `reconstruct --algo ma-gail`)",
                path.display()
            )
        })
    };
    let json = |name: &str| -> anyhow::Result<serde_json::Value> {
        serde_json::from_slice(&read(name)?)
            .with_context(|| format!("{}: not JSON", dir.join(name).display()))
    };
    let state: MagailState = serde_json::from_value(json("magail.json")?).with_context(|| {
        format!(
            "{}: not an MA-GAIL checkpoint",
            dir.join("magail.json").display()
        )
    })?;
    let gstate: TrainerState = serde_json::from_value(json("state.json")?).with_context(|| {
        format!(
            "{}: not a generator state",
            dir.join("state.json").display()
        )
    })?;
    if dir.join("disc_0.bpk").exists() {
        anyhow::bail!(
            "{}: this checkpoint keeps one file per discriminator, as swarmtwin did before its \
             discriminators became one grouped network; it cannot be resumed by this version: \
             start the run again without --resume",
            dir.display()
        );
    }
    let blocks = (0..)
        .take_while(|k| dir.join(format!("disc_block_{k}.bpk")).exists())
        .count();
    let mut discriminators = Vec::with_capacity(blocks);
    let mut disc_optims = Vec::with_capacity(blocks);
    for k in 0..blocks {
        discriminators.push(read(&format!("disc_block_{k}.bpk"))?);
        disc_optims.push(read(&format!("disc_block_optim_{k}.bin"))?);
    }
    let learner = f32_rows(&read("learner.bin")?, &dir.join("learner.bin"))?;
    let best_record = if state.best.is_some() {
        Some(read("best.bpk")?)
    } else {
        None
    };
    let curve = String::from_utf8(read("curve.csv")?).context("curve.csv is not text")?;
    let job: ResumeJob = serde_json::from_value(json("job.json")?).with_context(|| {
        format!(
            "{}: not the job of a reconstruction",
            dir.join("job.json").display()
        )
    })?;
    Ok((
        MagailCheckpoint {
            generator: Checkpoint {
                actor: read("actor.bpk")?,
                critic: read("critic.bpk")?,
                actor_optim: read("actor_optim.bin")?,
                critic_optim: read("critic_optim.bin")?,
                state: gstate,
            },
            discriminators,
            disc_optims,
            learner,
            best_record,
            state,
        },
        curve,
        job,
    ))
}
