//! `swarmtwin swarm`: the black-box swarm. A hidden controller (a shipped expert,
//! a model folder or a scripted controller) flies the motion layer; the node
//! publishes what a motion-capture system would see of it, and nothing else:
//! `/cf{i}/pose` at 20 Hz of simulated time, `/arena/entities` and, at each
//! episode's start, `/arena/episode`.

/// The log target of progress lines, which `--quiet` hides (warnings stay).
pub const PROGRESS: &str = concat!(module_path!(), "::progress");

use std::time::{Duration, Instant};

use swarm_models::Controller;
use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::topics::{
    ENTITIES_TOPIC, EPISODE_TOPIC, entities_message, pose_message, pose_topic,
};
use swarm_ros as ros;
use swarm_sim::Scenario;
use swarm_sim::motion::entity_positions;

pub mod timeline;

pub use timeline::{Flight, Timeline, stamp_ns};

/// What `swarmtwin swarm` flies.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Scenario name or file.
    pub scenario: String,
    /// The hidden controller.
    pub controller: Controller,
    /// Episodes to fly.
    pub episodes: u64,
    /// Simulated seconds per wall second.
    pub time_scale: f64,
    /// Probability of replacing each action by a random one.
    pub epsilon: f64,
    /// Seed of the initial states and of every random choice.
    pub seed: u64,
    /// Stop after this many wall seconds.
    pub duration_s: Option<f64>,
    /// Wall seconds to wait before the first episode.
    pub delay_s: f64,
}

/// Runs the swarm node until its episodes are flown, `--duration` passes, or
/// SIGINT/SIGTERM.
pub fn run(args: &Settings) -> anyhow::Result<()> {
    let scenario = Scenario::resolve(&args.scenario)?;
    let model = args.controller.model(&scenario)?;
    let inner = args.controller.policy(&scenario, model.as_ref())?;
    let episodes = swarm_models::noisy_episodes(
        &scenario,
        inner,
        args.epsilon as f32,
        args.episodes as usize,
        args.seed,
        true,
    )?;
    let runtime = ros::runtime()?;
    runtime.block_on(fly(&scenario, &episodes, args))
}

async fn fly(
    scenario: &Scenario,
    episodes: &[swarm_sim::Episode],
    args: &Settings,
) -> anyhow::Result<()> {
    let context = ros::context()?;
    let mut node = ros::node(&context, "swarmtwin_swarm")?;
    let n = scenario.n_agents();
    let poses: Vec<_> = (0..n)
        .map(|i| ros::publisher::<PoseStamped>(&mut node, &pose_topic(i), &ros::reliable(10)))
        .collect::<anyhow::Result<_>>()?;
    let entities = ros::publisher::<PoseArray>(&mut node, ENTITIES_TOPIC, &ros::latched())?;
    let marker = ros::publisher::<UInt32>(&mut node, EPISODE_TOPIC, &ros::latched())?;
    let scale = args.time_scale;
    let stop = ros::shutdown_signal();
    tokio::pin!(stop);
    if args.delay_s > 0.0 {
        tokio::select! {
            () = tokio::time::sleep(Duration::from_secs_f64(args.delay_s)) => {}
            () = &mut stop => return Ok(()),
        }
    }
    let wall0 = Instant::now();
    let stamp0 = ros::now_ns();
    let deadline = args.duration_s.map(Duration::from_secs_f64);
    let mut published = 0u64;
    // Samples a full send window refused, and episode markers or entity arrays
    // that could not be sent: counted and reported with each episode.
    let mut dropped = 0u64;
    let mut unsent = 0u64;
    let mut timeline = Timeline::new(scenario, episodes);
    let total = timeline.len();
    'episodes: for flight in &mut timeline {
        let flight = flight?;
        let sent_marker = marker.publish(UInt32 {
            data: flight.index as u32,
        });
        let sent_entities = entities.publish(entities_message(
            stamp_ns(stamp0, flight.start_s),
            &entity_positions(scenario),
        ));
        for (topic, sent) in [
            (EPISODE_TOPIC, sent_marker.err().map(|e| format!("{e:?}"))),
            (
                ENTITIES_TOPIC,
                sent_entities.err().map(|e| format!("{e:?}")),
            ),
        ] {
            if let Some(e) = sent {
                unsent += 1;
                log::warn!(
                    "episode {}: {topic} was not sent ({e}); an observer cuts episodes at markers, so this episode may be read as part of the one before",
                    flight.index + 1
                );
            }
        }
        for (sim_s, positions) in flight.samples() {
            let due = Duration::from_secs_f64(sim_s / scale);
            tokio::select! {
                () = tokio::time::sleep_until(tokio::time::Instant::from_std(wall0 + due)) => {}
                () = &mut stop => break 'episodes,
            }
            if deadline.is_some_and(|d| wall0.elapsed() >= d) {
                break 'episodes;
            }
            let stamp = stamp_ns(stamp0, sim_s);
            for (publisher, p) in poses.iter().zip(positions) {
                // A full send window (no reader keeping up) drops this sample
                // rather than stalling the swarm: real robots do not wait either.
                if publisher
                    .publish(pose_message(stamp, p.x, p.y, p.z))
                    .is_ok()
                {
                    published += 1;
                } else {
                    dropped += 1;
                }
            }
        }
        log::info!(target: crate::PROGRESS,
            "{}: episode {} of {total} flown ({published} poses published, {dropped} dropped by a full send window, {unsent} markers or entity arrays not sent, {:.0} s of simulated time)",
            scenario.name,
            flight.index + 1,
            flight.end_s()
        );
    }
    Ok(())
}
