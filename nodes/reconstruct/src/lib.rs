//! `swarmtwin reconstruct --node`: the reconstruction as the ROS 2 node
//! `swarmtwin_reconstruct`. The reconstruction runs on a thread of its
//! own; each [`Progress`] it reports goes out on `/reconstruct/status` (a
//! `diagnostic_msgs/msg/DiagnosticArray`, reliable), and the model folder, as
//! an absolute path, on `/reconstruct/model` (`std_msgs/msg/String`, latched:
//! a subscriber that joins later still gets it). The node then stays up for
//! late subscribers until SIGINT, SIGTERM or `--linger`. A failed run
//! publishes an ERROR status and ends with its error.
//!
//! Ctrl-C during a checkpointing run (MA-GAIL) lets the iteration in progress
//! finish and saves a checkpoint, as the command does without `--node`; a
//! second one stops at once. Before such a run has started training, and for
//! BC and PS-AIRL, the first one stops at once.
//!
//! The messages are the core (`core`, no DDS); this module is the node.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use anyhow::Context as _;
use ros2_client::Publisher;
use swarm_msgs::diagnostic_msgs::DiagnosticArray;
use swarm_msgs::std_msgs::StringMsg;
use swarm_msgs::topics::{RECONSTRUCT_MODEL_TOPIC, RECONSTRUCT_NODE, RECONSTRUCT_STATUS_TOPIC};
use swarm_reconstruction as reconstruct;
use swarm_ros as ros;
use tokio::sync::mpsc;

mod core;

pub use crate::core::{failure, model_message, status, status_name, summary};
pub use swarm_reconstruction::{Phase, Progress};

/// What `swarmtwin reconstruct --node` runs.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The reconstruction (its `progress` and `interrupt` are the node's own).
    pub reconstruction: reconstruct::Settings,
    /// Seconds to stay up once the model is announced (none: until SIGINT or
    /// SIGTERM).
    pub linger_s: Option<f64>,
}

/// How long a failed node stays up so that its ERROR status reaches the
/// subscribers already matched (reliable writers resend what was lost).
const FAILURE_GRACE: Duration = Duration::from_secs(1);

/// How often a lingering node publishes its final status again.
const STATUS_AGAIN: Duration = Duration::from_secs(2);

/// What the node's loop waits on.
enum Event {
    Progress(Box<Progress>),
    Finished(anyhow::Result<reconstruct::ReconstructReport>),
    Signal,
}

/// The flag a checkpointing run stops on; set once that run has installed it.
static CHECKPOINT_FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The reconstruction's interrupt handler for the node: the node's own loop hears the
/// signals and raises the flag.
fn checkpoint_flag() -> Arc<AtomicBool> {
    CHECKPOINT_FLAG.get_or_init(Arc::default).clone()
}

/// `swarmtwin reconstruct --node`.
pub fn run(
    args: &Settings,
    show: impl FnOnce(&reconstruct::ReconstructReport) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let runtime = ros::runtime()?;
    runtime.block_on(serve(args, show))
}

/// The node's publishers.
struct Topics {
    status: Publisher<DiagnosticArray>,
    model: Publisher<StringMsg>,
}

impl Topics {
    fn status(&self, msg: DiagnosticArray) {
        if let Err(e) = self.status.publish(msg) {
            log::warn!("publishing on {RECONSTRUCT_STATUS_TOPIC}: {e:?}");
        }
    }
}

async fn serve(
    args: &Settings,
    show: impl FnOnce(&reconstruct::ReconstructReport) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let context = ros::context()?;
    let mut node = ros::node(&context, RECONSTRUCT_NODE)?;
    let topics = Topics {
        status: ros::publisher(&mut node, RECONSTRUCT_STATUS_TOPIC, &ros::reliable(10))?,
        model: ros::publisher(&mut node, RECONSTRUCT_MODEL_TOPIC, &ros::latched())?,
    };
    log::info!(
        "node {RECONSTRUCT_NODE}: progress on {RECONSTRUCT_STATUS_TOPIC}, the model folder on {RECONSTRUCT_MODEL_TOPIC} (latched)"
    );
    let (tx, mut events) = mpsc::unbounded_channel();
    start_training(args, tx.clone())?;
    tokio::spawn(signals(tx));
    let scenario = args
        .reconstruction
        .scenario
        .as_deref()
        .unwrap_or("resumed run");
    let mut last = Progress::start(scenario, args.reconstruction.algo.name());
    let result = loop {
        match events.recv().await {
            Some(Event::Progress(p)) => {
                topics.status(status(&p, ros::now_ns()));
                let announced = p.model.as_ref().map(|model| {
                    topics.model.publish(model_message(model)).map_err(|e| {
                        anyhow::anyhow!(
                            "announcing the model folder {} on {RECONSTRUCT_MODEL_TOPIC}: {e:?}",
                            model.display()
                        )
                    })
                });
                last = *p;
                if let Some(Err(e)) = announced {
                    break Err(e);
                }
            }
            Some(Event::Finished(result)) => break result,
            Some(Event::Signal) => {
                if let Err(e) = interrupted() {
                    break Err(e);
                }
            }
            None => {
                break Err(anyhow::anyhow!(
                    "the reconstruction thread ended without a result"
                ));
            }
        }
    };
    match result.and_then(|report| show(&report)) {
        Ok(()) => linger(&topics, &last, args.linger_s, &mut events).await,
        Err(e) => {
            topics.status(failure(&last, &format!("{e:#}"), ros::now_ns()));
            tokio::time::sleep(FAILURE_GRACE).await;
            Err(e)
        }
    }
}

/// Runs the reconstruction on a thread of its own, passing its progress and
/// then its outcome to `tx`, in that order.
fn start_training(args: &Settings, tx: mpsc::UnboundedSender<Event>) -> anyhow::Result<()> {
    let (progress_tx, progress_rx) = std::sync::mpsc::channel();
    let mut run = args.reconstruction.clone();
    run.progress = Some(progress_tx);
    run.interrupt = Some(checkpoint_flag);
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("reconstruct".into())
        .spawn(move || {
            let result = reconstruct::reconstruct(&run);
            // The progress channel closes with the settings, before the outcome.
            drop(run);
            let _ = done_tx.send(result);
        })
        .context("starting the reconstruction thread")?;
    std::thread::Builder::new()
        .name("reconstruct-progress".into())
        .spawn(move || {
            for p in progress_rx {
                if tx.send(Event::Progress(Box::new(p))).is_err() {
                    return;
                }
            }
            let result = done_rx.recv().unwrap_or_else(|_| {
                Err(anyhow::anyhow!(
                    "the reconstruction thread stopped without a result (it panicked)"
                ))
            });
            let _ = tx.send(Event::Finished(result));
        })
        .context("starting the progress thread")?;
    Ok(())
}

/// Passes every SIGINT and SIGTERM on to the node's loop.
async fn signals(tx: mpsc::UnboundedSender<Event>) {
    loop {
        ros::shutdown_signal().await;
        if tx.send(Event::Signal).is_err() {
            return;
        }
    }
}

/// A signal during training: the first asks a checkpointing run to save and
/// stop after this iteration; a second, or one while no run checkpoints,
/// stops at once.
fn interrupted() -> anyhow::Result<()> {
    match CHECKPOINT_FLAG.get() {
        Some(flag) if !flag.swap(true, Ordering::SeqCst) => {
            log::info!(
                "interrupted; saving a checkpoint after this iteration (interrupt again to stop at once, losing what the last checkpoint does not hold)"
            );
            Ok(())
        }
        Some(_) => anyhow::bail!(
            "interrupted again: stopped at once; the last checkpoint saved is what `swarmtwin reconstruct --resume` continues from"
        ),
        None => anyhow::bail!(
            "interrupted; nothing was saved (BC and PS-AIRL keep no checkpoint, nor MA-GAIL before its training starts)"
        ),
    }
}

/// After the model is announced: stays up until a signal or `linger_s`,
/// publishing the final status again every [`STATUS_AGAIN`] (diagnostics are
/// periodic in ROS: `ros2 topic echo` started now still sees the outcome).
async fn linger(
    topics: &Topics,
    last: &Progress,
    linger_s: Option<f64>,
    events: &mut mpsc::UnboundedReceiver<Event>,
) -> anyhow::Result<()> {
    let model = last
        .model
        .as_ref()
        .map_or_else(|| "(none)".into(), |m| m.display().to_string());
    let until = match linger_s {
        Some(s) => format!("for {s} s"),
        None => "until ctrl-c or SIGTERM".into(),
    };
    log::info!(
        "{model} announced on {RECONSTRUCT_MODEL_TOPIC}; staying up {until} for late subscribers"
    );
    let signal = async {
        let mut again =
            tokio::time::interval_at(tokio::time::Instant::now() + STATUS_AGAIN, STATUS_AGAIN);
        loop {
            tokio::select! {
                event = events.recv() => match event {
                    Some(Event::Signal) | None => return,
                    Some(_) => {}
                },
                _ = again.tick() => topics.status(status(last, ros::now_ns())),
            }
        }
    };
    match linger_s {
        Some(s) => {
            tokio::select! {
                () = tokio::time::sleep(Duration::from_secs_f64(s)) => {}
                () = signal => {}
            }
        }
        None => signal.await,
    }
    Ok(())
}
