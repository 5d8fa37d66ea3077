//! `replay --model-topic`: the model folder another node announces (latched,
//! `std_msgs/msg/String`), such as `/reconstruct/model` from `reconstruct
//! --node`. Replay waits for the announcement under its own node name, checks
//! that the folder holds a model, and flies it.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use futures::StreamExt as _;
use swarm_msgs::std_msgs::StringMsg;
use swarm_ros as ros;

/// How often the wait says it is still waiting.
const REMIND_EVERY: Duration = Duration::from_secs(30);

/// The folder named by the first announcement on `topic`; SIGINT or SIGTERM
/// stops the wait with an error that says nothing was flown.
pub(crate) fn wait_for_model(topic: &str) -> anyhow::Result<PathBuf> {
    let runtime = ros::runtime()?;
    runtime.block_on(async {
        let context = ros::context()?;
        let mut node = ros::node(&context, swarm_msgs::topics::REPLAY_NODE)?;
        let sub = ros::subscription::<StringMsg>(&mut node, topic, &ros::latched())
            .with_context(|| format!("listening for the model on {topic}"))?;
        log::info!(target: crate::PROGRESS, "waiting for a model folder on {topic}");

        let stream = sub.async_stream();
        futures::pin_mut!(stream);
        let stop = ros::shutdown_signal();
        tokio::pin!(stop);
        let mut remind = tokio::time::interval_at(
            tokio::time::Instant::now() + REMIND_EVERY,
            REMIND_EVERY,
        );
        loop {
            tokio::select! {
                () = &mut stop => anyhow::bail!(
                    "stopped while waiting for a model on {topic}: nothing was flown"
                ),
                item = stream.next() => match item {
                    Some(Ok((msg, _))) => return announced_folder(topic, &msg.data),
                    Some(Err(e)) => log::warn!("an undecodable message on {topic}: {e:?}"),
                    None => anyhow::bail!("the subscription to {topic} ended before a model was announced"),
                },
                _ = remind.tick() => log::info!(target: crate::PROGRESS, "still waiting for a model folder on {topic}"),
            }
        }
    })
}

/// The announced text as a model folder: it must name a folder that holds a
/// model card.
fn announced_folder(topic: &str, text: &str) -> anyhow::Result<PathBuf> {
    let folder = PathBuf::from(text.trim());
    let card = folder.join(swarm_models::model_io::CARD);
    if !card.is_file() {
        anyhow::bail!(
            "{topic} announced `{text}`, which holds no model ({} is missing); is the announcing node on this machine?",
            card.display()
        );
    }
    log::info!(
        "flying the model announced on {topic}: {}",
        folder.display()
    );
    Ok(folder)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_announcement_must_name_a_model_folder() {
        let dir = std::env::temp_dir().join(format!("announced-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let err = announced_folder("/reconstruct/model", dir.to_str().unwrap()).unwrap_err();
        assert!(err.to_string().contains("holds no model"), "{err}");
        std::fs::write(dir.join(swarm_models::model_io::CARD), "{}").unwrap();
        let text = format!("{}\n", dir.display());
        assert_eq!(announced_folder("/reconstruct/model", &text).unwrap(), dir);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
