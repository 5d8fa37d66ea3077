//! The observer on DDS: discovery of the topics that match, one subscription
//! and listener task per topic, and the loop that hands each received message
//! to admission and writes what it admits to the bag.

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use futures::StreamExt as _;
use ros2_client::Node;
use ros2_client::dds::rustdds::policy::{
    Durability as DdsDurability, Reliability as DdsReliability,
};
use ros2_client::qos::QosProfile as RosQos;
use swarm_bags::qos::QosProfile;
use swarm_bags::{BagWriter, TopicId};
use swarm_msgs::RosMessage;
use swarm_msgs::diagnostic_msgs::DiagnosticArray;
use swarm_msgs::geometry_msgs::{PoseArray, PoseStamped};
use swarm_msgs::motion_capture_tracking_interfaces::NamedPoseArray;
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::tf2_msgs::TFMessage;
use swarm_msgs::visualization_msgs::MarkerArray;
use tokio::sync::mpsc;

use swarm_ros as ros;

use crate::Settings;
use crate::admission::{Kind, Received, Sample, TopicState};
use crate::patterns::glob_match;
use crate::qos::{Offer, bag_qos, subscription_qos};
use crate::report::{ObserveReport, TopicReport};

/// Passes every sample of `sub` on to the observer's loop.
async fn listen<M>(
    sub: ros2_client::Subscription<M>,
    topic: usize,
    tx: mpsc::UnboundedSender<Received>,
    wrap: fn(M) -> Sample,
) where
    M: serde::de::DeserializeOwned + 'static,
{
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    while let Some(item) = stream.next().await {
        let log_ns = ros::now_ns();
        let received = match item {
            Ok((msg, info)) => Received {
                topic,
                log_ns,
                sample: wrap(msg),
                writer: Some((info.publisher_gid().to_bytes16(), info.sequence_number())),
            },
            Err(e) => Received {
                topic,
                log_ns,
                sample: Sample::Undecodable(format!("{e:?}")),
                writer: None,
            },
        };
        if tx.send(received).is_err() {
            break;
        }
    }
}

/// A recorded topic: its bag topic and its counters.
struct Recorded {
    id: TopicId,
    state: TopicState,
}

/// The ROS QoS to subscribe with.
fn ros_qos(reliable: bool, transient: bool) -> RosQos {
    let base = if reliable {
        ros::reliable(1000)
    } else {
        ros::best_effort(1000)
    };
    if transient {
        base.durability(ros2_client::qos::Durability::TransientLocal)
    } else {
        base
    }
}

/// What every publisher on each topic offers, from DDS discovery: topic name to
/// (DDS type name, offers).
fn discovered_offers(
    participant: &ros2_client::dds::rustdds::DomainParticipant,
) -> BTreeMap<String, (String, Vec<Offer>)> {
    let mut offers: BTreeMap<String, (String, Vec<Offer>)> = BTreeMap::new();
    for w in participant.discovered_writers() {
        let d = &w.publication_topic_data;
        let Some(rest) = d.topic_name.strip_prefix("rt/") else {
            continue;
        };
        let reliable = !matches!(d.reliability, Some(DdsReliability::BestEffort));
        let transient = matches!(d.durability, Some(DdsDurability::TransientLocal));
        offers
            .entry(format!("/{rest}"))
            .or_insert_with(|| (d.type_name.clone(), Vec::new()))
            .1
            .push((reliable, transient));
    }
    offers
}

struct Observer {
    node: Node,
    patterns: Vec<String>,
    writer: BagWriter,
    topics: Vec<Recorded>,
    by_name: BTreeMap<String, usize>,
    ignored: BTreeSet<String>,
    seen: BTreeSet<String>,
    tx: mpsc::UnboundedSender<Received>,
}

impl Observer {
    /// Subscribes to every newly discovered topic that matches.
    fn discover(&mut self, participant: &ros2_client::dds::rustdds::DomainParticipant) {
        for (topic, (dds_type, offered)) in discovered_offers(participant) {
            self.seen.insert(topic.clone());
            if let Some(&k) = self.by_name.get(&topic) {
                self.publishers_changed(k, &topic, &offered);
                continue;
            }
            if self.ignored.contains(&topic) || !self.patterns.iter().any(|p| glob_match(p, &topic))
            {
                continue;
            }
            let Some(kind) = Kind::of_dds(&dds_type) else {
                log::warn!(
                    "{topic} matches but its type `{dds_type}` is not one the observer records (PoseStamped, PoseArray, UInt32, TFMessage, Odometry, DiagnosticArray, MarkerArray, NamedPoseArray); skipped"
                );
                self.ignored.insert(topic);
                continue;
            };
            if let Err(e) = self.subscribe(&topic, kind, &offered) {
                log::warn!("{topic}: {e:#}; skipped");
                self.ignored.insert(topic);
            }
        }
    }

    /// Counts the publishers of recorded topic `k`, warning of a best-effort one
    /// that joined a reliable subscription.
    fn publishers_changed(&mut self, k: usize, topic: &str, offered: &[Offer]) {
        let state = &mut self.topics[k].state;
        if offered.len() > state.report.publishers {
            if state.report.reliability == "reliable" && offered.iter().any(|o| !o.0) {
                log::warn!(
                    "{topic}: a best-effort publisher joined a topic recorded as reliable; its samples are not heard"
                );
            }
            state.report.publishers = offered.len();
        }
    }

    /// Subscribes to `topic` with the QoS its publishers offer, adds it to the
    /// bag and starts counting it.
    fn subscribe(&mut self, topic: &str, kind: Kind, offered: &[Offer]) -> anyhow::Result<()> {
        let (reliable, transient) = subscription_qos(offered);
        let qos = ros_qos(reliable, transient);
        let index = self.topics.len();
        let qos_list = bag_qos(offered);
        let id = self.listen_to(topic, kind, &qos, index, qos_list)?;
        let reliability = if reliable { "reliable" } else { "best_effort" };
        log::info!(
            "recording {topic} ({}, {reliability}{}, {} publisher{})",
            kind.ros_type(),
            if transient { ", transient local" } else { "" },
            offered.len(),
            if offered.len() == 1 { "" } else { "s" }
        );
        let report = TopicReport::new(
            topic,
            kind.ros_type(),
            reliability,
            transient,
            offered.len(),
        );
        self.topics.push(Recorded {
            id,
            state: TopicState::new(report),
        });
        self.by_name.insert(topic.to_string(), index);
        Ok(())
    }

    /// Subscribes to `topic` as a topic of `kind`, starts its listener and adds
    /// the topic to the bag.
    fn listen_to(
        &mut self,
        topic: &str,
        kind: Kind,
        qos: &RosQos,
        index: usize,
        qos_list: Vec<QosProfile>,
    ) -> anyhow::Result<TopicId> {
        let on = Topic {
            name: topic,
            qos,
            index,
            qos_list,
        };
        match kind {
            Kind::Pose => self.listen_as::<PoseStamped>(on, Sample::Pose),
            Kind::Array => self.listen_as::<PoseArray>(on, Sample::Array),
            Kind::Episode => self.listen_as::<UInt32>(on, Sample::Episode),
            Kind::Tf => self.listen_as::<TFMessage>(on, Sample::Tf),
            Kind::Odom => self.listen_as::<Odometry>(on, |m| Sample::Odom(Box::new(m))),
            Kind::Diagnostics => {
                self.listen_as::<DiagnosticArray>(on, |m| Sample::Diagnostics(Box::new(m)))
            }
            Kind::Markers => self.listen_as::<MarkerArray>(on, |m| Sample::Markers(Box::new(m))),
            Kind::Named => self.listen_as::<NamedPoseArray>(on, |m| Sample::Named(Box::new(m))),
        }
    }

    /// [`Observer::listen_to`] for message type `M`, each sample wrapped by `wrap`.
    /// `M` is always one of our `swarm_msgs` types, so the reader announces its
    /// type hash ([`ros::subscription`]); a discovered topic of a type we do not
    /// carry gets no reader, and so no hash to announce.
    fn listen_as<M>(&mut self, on: Topic<'_>, wrap: fn(M) -> Sample) -> anyhow::Result<TopicId>
    where
        M: RosMessage + serde::de::DeserializeOwned + Send + Sync + 'static,
    {
        let sub = ros::subscription::<M>(&mut self.node, on.name, on.qos)?;
        tokio::spawn(listen(sub, on.index, self.tx.clone(), wrap));
        Ok(self.writer.add_topic::<M>(on.name, on.qos_list))
    }

    fn record(&mut self, r: Received) -> anyhow::Result<()> {
        let Some(recorded) = self.topics.get_mut(r.topic) else {
            return Ok(());
        };
        let Some(publish_ns) = recorded.state.admit(&r) else {
            return Ok(());
        };
        let id = recorded.id;
        let written = match &r.sample {
            Sample::Pose(m) => self.writer.write(id, r.log_ns, publish_ns, m),
            Sample::Array(m) => self.writer.write(id, r.log_ns, publish_ns, m),
            Sample::Episode(m) => self.writer.write(id, r.log_ns, publish_ns, m),
            Sample::Tf(m) => self.writer.write(id, r.log_ns, publish_ns, m),
            Sample::Odom(m) => self.writer.write(id, r.log_ns, publish_ns, m.as_ref()),
            Sample::Diagnostics(m) => self.writer.write(id, r.log_ns, publish_ns, m.as_ref()),
            Sample::Markers(m) => self.writer.write(id, r.log_ns, publish_ns, m.as_ref()),
            Sample::Named(m) => self.writer.write(id, r.log_ns, publish_ns, m.as_ref()),
            Sample::Undecodable(_) => Ok(()),
        };
        written.with_context(|| {
            let dir = self.writer.dir().display();
            format!(
                "recording to {dir} stopped (everything before this message is in the bag; `swarmtwin bag recover {dir} --out ELSEWHERE` copies it out)"
            )
        })
    }

    fn status(&mut self, elapsed: Duration, every: Duration) {
        let now = ros::now_ns();
        if self.topics.is_empty() {
            log::info!(target: crate::PROGRESS,
                "{:>6.1} s: no topic matches {} yet ({} topics seen)",
                elapsed.as_secs_f64(),
                self.patterns.join(", "),
                self.seen.len()
            );
        }
        for t in &mut self.topics {
            log::info!(target: crate::PROGRESS, "{}", t.state.status_line(elapsed, every, now));
        }
    }

    fn report(&self, started: Instant, stopped_by: &'static str) -> ObserveReport {
        let topics: Vec<TopicReport> = self.topics.iter().map(|t| t.state.final_report()).collect();
        let unmatched_patterns = self
            .patterns
            .iter()
            .filter(|p| {
                !self
                    .topics
                    .iter()
                    .any(|t| glob_match(p, &t.state.report.topic))
            })
            .cloned()
            .collect();
        ObserveReport {
            bag: self.writer.dir().display().to_string(),
            duration_s: started.elapsed().as_secs_f64(),
            messages: topics.iter().map(|t| t.messages).sum(),
            topics,
            unmatched_patterns,
            topics_seen: self.seen.iter().cloned().collect(),
            stopped_by,
        }
    }
}

/// One topic to subscribe to: its name, the QoS to subscribe with, its index
/// among the recorded topics and the offered profiles for the bag.
struct Topic<'a> {
    name: &'a str,
    qos: &'a RosQos,
    index: usize,
    qos_list: Vec<QosProfile>,
}

/// `--until-idle`: the swarm has gone quiet once no message arrived for `limit`
/// after the first one.
struct Idle {
    limit: Option<Duration>,
    last: Option<Instant>,
}

impl Idle {
    fn new(limit_s: Option<f64>) -> Self {
        Self {
            limit: limit_s.map(Duration::from_secs_f64),
            last: None,
        }
    }

    /// Whether there is a limit to watch.
    fn armed(&self) -> bool {
        self.limit.is_some()
    }

    fn heard(&mut self, now: Instant) {
        self.last = Some(now);
    }

    /// Whether the limit has passed since the last message (never before the first).
    fn expired(&self, now: Instant) -> bool {
        match (self.limit, self.last) {
            (Some(limit), Some(last)) => now.saturating_duration_since(last) >= limit,
            _ => false,
        }
    }
}

/// Records until SIGINT, SIGTERM, `--duration`, `--until-idle` or a failure to write; returns
/// the report and the failure, if any.
pub(crate) async fn observe(
    args: &Settings,
    writer: BagWriter,
) -> anyhow::Result<(ObserveReport, Option<anyhow::Error>)> {
    let context = ros::context()?;
    let node = ros::node(&context, "swarmtwin_observer")?;
    let participant = context.domain_participant();
    let (tx, mut rx) = mpsc::unbounded_channel();
    let mut observer = Observer {
        node,
        patterns: args.topics.clone(),
        writer,
        topics: Vec::new(),
        by_name: BTreeMap::new(),
        ignored: BTreeSet::new(),
        seen: BTreeSet::new(),
        tx,
    };
    let started = Instant::now();
    let every = Duration::from_secs_f64(args.status_every_s);
    let mut discovery = tokio::time::interval(Duration::from_millis(200));
    let mut status = tokio::time::interval_at(tokio::time::Instant::now() + every, every);
    let deadline = async {
        match args.duration_s {
            Some(s) => tokio::time::sleep(Duration::from_secs_f64(s)).await,
            None => std::future::pending().await,
        }
    };
    tokio::pin!(deadline);
    let stop = ros::shutdown_signal();
    tokio::pin!(stop);
    let mut idle = Idle::new(args.until_idle_s);
    let mut idle_check = tokio::time::interval(Duration::from_millis(100));
    let mut failure = None;
    let stopped_by = loop {
        tokio::select! {
            biased;
            () = &mut stop => break "signal",
            () = &mut deadline => break "duration",
            Some(r) = rx.recv() => {
                idle.heard(Instant::now());
                if let Err(e) = observer.record(r) {
                    failure = Some(e);
                    break "error";
                }
            }
            _ = idle_check.tick(), if idle.armed() => {
                if idle.expired(Instant::now()) {
                    break "idle";
                }
            }
            _ = discovery.tick() => observer.discover(&participant),
            _ = status.tick() => {
                observer.status(started.elapsed(), every);

            }
        }
    };
    if failure.is_none() {
        // What already arrived goes into the bag too.
        while let Ok(r) = rx.try_recv() {
            if let Err(e) = observer.record(r) {
                failure = Some(e);
                break;
            }
        }
    }
    let report = observer.report(started, stopped_by);
    finish(observer.writer, report, failure)
}

/// Finishes the bag; the first failure says what happened (finishing after one
/// fails the same way).
fn finish(
    writer: BagWriter,
    report: ObserveReport,
    failure: Option<anyhow::Error>,
) -> anyhow::Result<(ObserveReport, Option<anyhow::Error>)> {
    let dir = writer.dir().to_path_buf();
    let finished = writer.finish();
    match (finished, failure) {
        (Ok(_), failure) => Ok((report, failure)),
        (Err(e), None) => {
            Err(anyhow::Error::new(e).context(format!("finishing the bag at {}", dir.display())))
        }
        (Err(_), Some(first)) => Ok((report, Some(first))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn idle_waits_for_the_first_message_then_for_the_silence() {
        let t0 = Instant::now();
        let mut idle = Idle::new(Some(2.0));
        assert!(idle.armed());
        assert!(
            !idle.expired(t0 + Duration::from_secs(60)),
            "nothing heard yet"
        );
        idle.heard(t0);
        assert!(!idle.expired(t0 + Duration::from_millis(1999)));
        assert!(idle.expired(t0 + Duration::from_secs(2)));
        idle.heard(t0 + Duration::from_secs(3));
        assert!(
            !idle.expired(t0 + Duration::from_secs(4)),
            "a new message restarts it"
        );
        assert!(!Idle::new(None).armed());
        assert!(!Idle::new(None).expired(t0 + Duration::from_secs(9)));
    }
}
