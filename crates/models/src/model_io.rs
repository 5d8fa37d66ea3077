//! Model and checkpoint folders on disk.
//!
//! A model folder holds `card.json` and `actor.bpk` (the burn record); a training
//! run's folder adds `checkpoint/` with everything `--resume` needs.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use swarm_learn::mappo::{Checkpoint, TrainerState};
use swarm_learn::model::{ModelCard, PolicyModel};

/// The card's file name.
pub const CARD: &str = "card.json";
/// The actor record's file name.
pub const ACTOR: &str = "actor.bpk";
/// The checkpoint folder's name.
pub const CHECKPOINT: &str = "checkpoint";

/// Writes `bytes` to `path` atomically (a temporary file, then a rename), so a
/// crash never leaves a half-written model or checkpoint behind.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("moving {} into place", path.display()))
}

/// Saves a model folder.
pub fn save_model(dir: &Path, card: &ModelCard, record: &[u8]) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_atomic(&dir.join(ACTOR), record)?;
    write_atomic(
        &dir.join(CARD),
        serde_json::to_string_pretty(card)?.as_bytes(),
    )
}

/// Loads a model folder, checking the record against the card.
pub fn load_model(dir: &Path) -> anyhow::Result<PolicyModel> {
    let card_path = dir.join(CARD);
    if !dir.is_dir() {
        bail!(
            "model folder {} does not exist (a model folder holds {CARD} and {ACTOR})",
            dir.display()
        );
    }
    let text = std::fs::read_to_string(&card_path).with_context(|| {
        format!(
            "reading {} (is {} a model folder?)",
            card_path.display(),
            dir.display()
        )
    })?;
    let card: ModelCard = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a swarmtwin model card", card_path.display()))?;
    let record_path = dir.join(ACTOR);
    let record = std::fs::read(&record_path)
        .with_context(|| format!("reading {}", record_path.display()))?;
    PolicyModel::from_parts(card, &record)
        .with_context(|| format!("loading the model in {}", dir.display()))
}

fn checkpoint_dir(run: &Path) -> PathBuf {
    run.join(CHECKPOINT)
}

/// Writes a training checkpoint under `run/checkpoint/`, as a whole new folder
/// that replaces the old one, so a crash never leaves a mix of two checkpoints.
pub fn save_checkpoint(run: &Path, checkpoint: &Checkpoint, curve_csv: &str) -> anyhow::Result<()> {
    swap_in_checkpoint(run, |dir| {
        write_atomic(&dir.join("actor.bpk"), &checkpoint.actor)?;
        write_atomic(&dir.join("critic.bpk"), &checkpoint.critic)?;
        write_atomic(&dir.join("actor_optim.bin"), &checkpoint.actor_optim)?;
        write_atomic(&dir.join("critic_optim.bin"), &checkpoint.critic_optim)?;
        write_atomic(&dir.join("curve.csv"), curve_csv.as_bytes())?;
        write_atomic(
            &dir.join("state.json"),
            serde_json::to_string_pretty(&checkpoint.state)?.as_bytes(),
        )
    })
}

/// Reads a training checkpoint and the curve recorded up to it.
pub fn load_checkpoint(run: &Path) -> anyhow::Result<(Checkpoint, String)> {
    let dir = checkpoint_folder(run);
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read(&path).with_context(|| {
            format!(
                "reading {} (resume needs a run folder written by train-expert)",
                path.display()
            )
        })
    };
    let state: TrainerState = serde_json::from_slice(&read("state.json")?).with_context(|| {
        format!(
            "{}: not a swarmtwin checkpoint state",
            dir.join("state.json").display()
        )
    })?;
    let curve = String::from_utf8(read("curve.csv")?).context("curve.csv is not text")?;
    Ok((
        Checkpoint {
            actor: read("actor.bpk")?,
            critic: read("critic.bpk")?,
            actor_optim: read("actor_optim.bin")?,
            critic_optim: read("critic_optim.bin")?,
            state,
        },
        curve,
    ))
}

/// Settings from a TOML file (any field, the rest default), or the defaults
/// without one. Unknown fields are refused by the settings' own serde attributes.
pub fn load_toml<T: serde::de::DeserializeOwned + Default>(
    path: Option<&Path>,
) -> anyhow::Result<T> {
    let Some(path) = path else {
        return Ok(T::default());
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.message().trim()))
}

/// `base`, with the fields a TOML file sets replaced (tables merge field by
/// field, so `[mappo]` with one key keeps the other generator settings).
pub fn load_toml_over<T: serde::Serialize + serde::de::DeserializeOwned>(
    base: T,
    path: Option<&Path>,
) -> anyhow::Result<T> {
    let Some(path) = path else {
        return Ok(base);
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    // Parsed alone first, for errors that name the field and line.
    toml::from_str::<T>(&text).map_err(|e| toml_error(path, &e))?;
    let over: toml::Table = toml::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.message().trim()))?;
    let mut merged = toml::Table::try_from(base).context("settings as TOML")?;
    merge(&mut merged, over);
    merged
        .try_into()
        .map_err(|e: toml::de::Error| anyhow::anyhow!("{}: {}", path.display(), e.message().trim()))
}

fn toml_error(path: &Path, e: &toml::de::Error) -> anyhow::Error {
    let line = e.span().map(|span| {
        std::fs::read_to_string(path)
            .map(|t| t[..span.start.min(t.len())].matches('\n').count() + 1)
            .unwrap_or(0)
    });
    match line {
        Some(line) if line > 0 => {
            anyhow::anyhow!("{}, line {line}: {}", path.display(), e.message().trim())
        }
        _ => anyhow::anyhow!("{}: {}", path.display(), e.message().trim()),
    }
}

fn merge(into: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (into.get_mut(&key), value) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, value) => {
                into.insert(key, value);
            }
        }
    }
}

/// Writes a complete checkpoint folder at `run/checkpoint` without ever leaving
/// a mixed one: `fill` writes into `checkpoint.new`, which then replaces the old
/// folder (moved aside to `checkpoint.old` for the instant between two renames;
/// [`checkpoint_folder`] falls back to it).
pub fn swap_in_checkpoint(
    run: &Path,
    fill: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let dir = checkpoint_dir(run);
    let new = run.join(format!("{CHECKPOINT}.new"));
    let old = run.join(format!("{CHECKPOINT}.old"));
    let _ = std::fs::remove_dir_all(&new);
    std::fs::create_dir_all(&new).with_context(|| format!("creating {}", new.display()))?;
    fill(&new)?;
    if dir.exists() {
        let _ = std::fs::remove_dir_all(&old);
        std::fs::rename(&dir, &old).with_context(|| format!("moving {} aside", dir.display()))?;
    }
    std::fs::rename(&new, &dir).with_context(|| format!("moving {} into place", new.display()))?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}

/// The checkpoint folder of `run`: `checkpoint`, or `checkpoint.old` when a
/// crash fell between the two renames of a save.
pub fn checkpoint_folder(run: &Path) -> PathBuf {
    let dir = checkpoint_dir(run);
    let old = run.join(format!("{CHECKPOINT}.old"));
    if !dir.exists() && old.exists() {
        old
    } else {
        dir
    }
}

/// Rows of floats as bytes: the row count, then each row's length and values
/// (little-endian), as a learner-row file holds them.
pub fn f32_bytes(rows: &[Vec<f32>]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&(rows.len() as u64).to_le_bytes());
    for r in rows {
        out.extend_from_slice(&(r.len() as u64).to_le_bytes());
        for v in r {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// The rows of [`f32_bytes`]; an error naming `what` for a truncated file.
pub fn f32_rows(bytes: &[u8], what: &Path) -> anyhow::Result<Vec<Vec<f32>>> {
    let bad = || anyhow::anyhow!("{}: truncated or not a learner-row file", what.display());
    let mut at = 0usize;
    let word = |at: &mut usize| -> anyhow::Result<u64> {
        let b = bytes.get(*at..*at + 8).ok_or_else(bad)?;
        *at += 8;
        Ok(u64::from_le_bytes(b.try_into().map_err(|_| bad())?))
    };
    let n = word(&mut at)?;
    if n > 1 << 20 {
        return Err(bad());
    }
    let mut rows = Vec::new();
    for _ in 0..n {
        let len = usize::try_from(word(&mut at)?).map_err(|_| bad())?;
        let end = len
            .checked_mul(4)
            .and_then(|b| b.checked_add(at))
            .filter(|&e| e <= bytes.len())
            .ok_or_else(bad)?;
        rows.push(
            bytes[at..end]
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
        );
        at = end;
    }
    Ok(rows)
}
