//! `swarmtwin observe`: the observer node. It watches DDS discovery for topics
//! that match its patterns, subscribes to each with the QoS its publishers offer
//! (reliable when all of them offer it, else best effort, as rosbag2 does; transient
//! local when all of them are), and records every message to a rosbag2 bag: the
//! receive time is the log time and the header stamp the publish time.
//!
//! Non-finite poses are rejected before the bag and counted; stamps out of order
//! and repeated samples are recorded as received and counted. The bag and its
//! `metadata.yaml` are finished at SIGINT, SIGTERM or `--duration`; chunks reach the
//! disk every second, so a killed observer loses at most the last one.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use futures::StreamExt as _;
use ros2_client::dds::rustdds::policy::{
    Durability as DdsDurability, Reliability as DdsReliability,
};
use ros2_client::{Gid, Node};
use serde::Serialize;
use swarm_bags::qos::{Durability, QosProfile, Reliability};
use swarm_bags::{BagWriter, TopicId, WriterOptions};
use swarm_msgs::RosMessage;
use swarm_msgs::diagnostic_msgs::DiagnosticArray;
use swarm_msgs::geometry_msgs::{Pose, PoseArray, PoseStamped};
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::tf2_msgs::TFMessage;
use swarm_msgs::visualization_msgs::MarkerArray;
use tokio::sync::mpsc;

use swarm_ros as ros;

pub mod bench;

/// What `swarmtwin observe` records.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The bag folder to write (a folder holding a bag already is continued).
    pub out: std::path::PathBuf,
    /// Topics to record: ROS names where `*` stands for any part of a name
    /// between slashes.
    pub topics: Vec<String>,
    /// Stop after this many seconds (else at SIGINT or SIGTERM).
    pub duration_s: Option<f64>,
    /// Start a new .mcap file once the current one reaches this many MB.
    pub max_bag_size_mb: Option<f64>,
    /// Start a new .mcap file once the current one spans this many seconds.
    pub max_bag_duration_s: Option<f64>,
    /// Seconds between live status lines on stderr.
    pub status_every_s: f64,
    /// No live lines.
    pub quiet: bool,
    /// Print the final summary as one JSON object on stdout.
    pub json: bool,
}

/// The message types the observer records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Pose,
    Array,
    Episode,
    Tf,
    Odom,
    Diagnostics,
    Markers,
}

impl Kind {
    const ALL: [Kind; 7] = [
        Kind::Pose,
        Kind::Array,
        Kind::Episode,
        Kind::Tf,
        Kind::Odom,
        Kind::Diagnostics,
        Kind::Markers,
    ];

    fn ros_type(self) -> &'static str {
        match self {
            Kind::Pose => PoseStamped::TYPE_NAME,
            Kind::Array => PoseArray::TYPE_NAME,
            Kind::Episode => UInt32::TYPE_NAME,
            Kind::Tf => TFMessage::TYPE_NAME,
            Kind::Odom => Odometry::TYPE_NAME,
            Kind::Diagnostics => DiagnosticArray::TYPE_NAME,
            Kind::Markers => MarkerArray::TYPE_NAME,
        }
    }

    /// The kind whose DDS type name (`pkg::msg::dds_::Type_`) is `dds`.
    fn of_dds(dds: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| {
            let mut parts = k.ros_type().split('/');
            match (parts.next(), parts.nth(1)) {
                (Some(pkg), Some(ty)) => dds == format!("{pkg}::msg::dds_::{ty}_"),
                _ => false,
            }
        })
    }
}

/// One received message.
enum Sample {
    Pose(PoseStamped),
    Array(PoseArray),
    Episode(UInt32),
    Tf(TFMessage),
    Odom(Box<Odometry>),
    Diagnostics(Box<DiagnosticArray>),
    Markers(Box<MarkerArray>),
    /// A sample that did not decode as its topic's type.
    Undecodable(String),
}

struct Received {
    topic: usize,
    log_ns: u64,
    sample: Sample,
    writer: Option<(Gid, i64)>,
}

/// Whether `name` matches `pattern`, where `*` stands for any run of characters
/// without a `/`.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    fn go(p: &[u8], n: &[u8]) -> bool {
        match p.split_first() {
            None => n.is_empty(),
            Some((b'*', rest)) => (0..=n.len())
                .take_while(|&k| k == 0 || n[k - 1] != b'/')
                .any(|k| go(rest, &n[k..])),
            Some((c, rest)) => n.first() == Some(c) && go(rest, &n[1..]),
        }
    }
    go(pattern.as_bytes(), name.as_bytes())
}

/// Checks that `pattern` can name ROS topics.
pub fn check_pattern(pattern: &str) -> anyhow::Result<()> {
    let ok = pattern.starts_with('/')
        && pattern.len() > 1
        && !pattern.contains("//")
        && !pattern.contains("**")
        && pattern
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'/' | b'*'));
    if ok {
        Ok(())
    } else {
        anyhow::bail!(
            "topic pattern `{pattern}` is not a ROS topic name: names start with `/` and hold letters, digits, `_` and `/`; one `*` stands for any part of a name between slashes, e.g. /cf*/pose"
        )
    }
}

fn finite(p: &Pose) -> bool {
    [
        p.position.x,
        p.position.y,
        p.position.z,
        p.orientation.x,
        p.orientation.y,
        p.orientation.z,
        p.orientation.w,
    ]
    .iter()
    .all(|v| v.is_finite())
}

/// One recorded topic's counters, as the summary reports them.
#[derive(Debug, Clone, Serialize)]
pub struct TopicReport {
    /// Topic name.
    pub topic: String,
    /// Message type.
    #[serde(rename = "type")]
    pub type_name: String,
    /// `reliable` or `best_effort`: what the observer subscribed with.
    pub reliability: &'static str,
    /// Whether the subscription is transient local (hears latched samples).
    pub transient_local: bool,
    /// Publishers seen on the topic.
    pub publishers: usize,
    /// Messages written to the bag.
    pub messages: u64,
    /// Messages per second over the recording.
    pub rate_hz: f64,
    /// Silences longer than five mean intervals (and at least 0.25 s).
    pub gaps: u64,
    /// The longest silence, seconds.
    pub longest_gap_s: f64,
    /// Poses with NaN or infinite values (not written).
    pub rejected_non_finite: u64,
    /// Samples that did not decode (not written).
    pub undecodable: u64,
    /// Header stamps earlier than the previous one (written, flagged).
    pub out_of_order: u64,
    /// Samples a publisher sent again: a sequence number already seen, or the
    /// same header stamp as its previous sample (written, flagged).
    pub duplicates: u64,
}

/// What `observe --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct ObserveReport {
    /// The bag folder.
    pub bag: String,
    /// Wall seconds recorded.
    pub duration_s: f64,
    /// Messages written.
    pub messages: u64,
    /// Per topic.
    pub topics: Vec<TopicReport>,
    /// Patterns that matched no topic.
    pub unmatched_patterns: Vec<String>,
    /// Every topic discovery showed (recorded or not).
    pub topics_seen: Vec<String>,
    /// Why the recording ended: `duration`, `signal` or `error`.
    pub stopped_by: &'static str,
}

struct TopicState {
    report: TopicReport,
    id: TopicId,
    first_log_ns: u64,
    last_log_ns: u64,
    last_stamp_ns: u64,
    mean_interval_ns: f64,
    window: u64,
    last_seq: HashMap<Gid, (i64, u64)>,
}

impl TopicState {
    /// Counts a sample and returns its publish time, or `None` to drop it.
    fn admit(&mut self, r: &Received) -> Option<u64> {
        let stamp_ns = match &r.sample {
            Sample::Pose(p) => {
                if !finite(&p.pose) {
                    return self.reject("a pose with a NaN or infinite value");
                }
                p.header.stamp.as_nanos()
            }
            Sample::Array(a) => {
                if !a.poses.iter().all(finite) {
                    return self.reject("a pose array with a NaN or infinite value");
                }
                a.header.stamp.as_nanos()
            }
            Sample::Odom(o) => {
                if !finite(&o.pose.pose) {
                    return self.reject("an odometry pose with a NaN or infinite value");
                }
                o.header.stamp.as_nanos()
            }
            Sample::Tf(tf) => {
                let ok = tf.transforms.iter().all(|t| {
                    let (v, q) = (t.transform.translation, t.transform.rotation);
                    [v.x, v.y, v.z, q.x, q.y, q.z, q.w]
                        .iter()
                        .all(|x| x.is_finite())
                });
                if !ok {
                    return self.reject("a transform with a NaN or infinite value");
                }
                tf.transforms
                    .first()
                    .map_or(0, |t| t.header.stamp.as_nanos())
            }
            Sample::Episode(_) => 0,
            Sample::Diagnostics(d) => d.header.stamp.as_nanos(),
            Sample::Markers(m) => m.markers.first().map_or(0, |m| m.header.stamp.as_nanos()),
            Sample::Undecodable(e) => {
                self.report.undecodable += 1;
                if self.report.undecodable <= 3 {
                    tracing_warn(&format!(
                        "{}: a sample did not decode as {} ({e}); not recorded",
                        self.report.topic, self.report.type_name
                    ));
                }
                return None;
            }
        };
        if let Some((gid, seq)) = r.writer {
            // A repeat: a sequence number seen again, or the publisher's previous
            // stamp sent again.
            let (last_seq, last_stamp) = self.last_seq.get(&gid).copied().unwrap_or((i64::MIN, 0));
            if seq <= last_seq || (stamp_ns != 0 && stamp_ns == last_stamp) {
                self.report.duplicates += 1;
            }
            self.last_seq.insert(gid, (seq.max(last_seq), stamp_ns));
        }
        if stamp_ns != 0 {
            if stamp_ns < self.last_stamp_ns {
                self.report.out_of_order += 1;
            }
            self.last_stamp_ns = self.last_stamp_ns.max(stamp_ns);
        }
        if self.report.messages == 0 {
            self.first_log_ns = r.log_ns;
        } else {
            let dt = r.log_ns.saturating_sub(self.last_log_ns) as f64;
            let long = (5.0 * self.mean_interval_ns).max(0.25e9);
            if self.report.messages >= 10 && dt > long {
                self.report.gaps += 1;
            }
            self.report.longest_gap_s = self.report.longest_gap_s.max(dt / 1e9);
            let k = self.report.messages.min(100) as f64;
            self.mean_interval_ns += (dt - self.mean_interval_ns) / k;
        }
        self.last_log_ns = self.last_log_ns.max(r.log_ns);
        self.report.messages += 1;
        self.window += 1;
        Some(if stamp_ns == 0 { r.log_ns } else { stamp_ns })
    }

    fn reject(&mut self, what: &str) -> Option<u64> {
        self.report.rejected_non_finite += 1;
        let n = self.report.rejected_non_finite;
        if n <= 3 || n.is_power_of_two() {
            tracing_warn(&format!(
                "{}: rejected {what} ({n} so far); it is not recorded",
                self.report.topic
            ));
        }
        None
    }
}

fn tracing_warn(line: &str) {
    eprintln!("observe: warning: {line}");
}

fn bag_qos(offers: &[(bool, bool)]) -> Vec<QosProfile> {
    offers
        .iter()
        .map(|&(reliable, transient)| {
            let mut q = QosProfile::new(
                if reliable {
                    Reliability::Reliable
                } else {
                    Reliability::BestEffort
                },
                if transient {
                    Durability::TransientLocal
                } else {
                    Durability::Volatile
                },
                0,
            );
            // Discovery does not carry the publisher's history (rosbag2 records
            // `unknown` with depth 0 too).
            q.history = "unknown".into();
            q
        })
        .collect()
}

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
                writer: Some((info.publisher_gid(), info.sequence_number())),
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

struct Observer {
    node: Node,
    patterns: Vec<String>,
    writer: BagWriter,
    topics: Vec<TopicState>,
    by_name: BTreeMap<String, usize>,
    ignored: BTreeSet<String>,
    seen: BTreeSet<String>,
    tx: mpsc::UnboundedSender<Received>,
}

impl Observer {
    /// Subscribes to every newly discovered topic that matches.
    fn discover(&mut self, participant: &ros2_client::dds::rustdds::DomainParticipant) {
        let mut offers: BTreeMap<String, (String, Vec<(bool, bool)>)> = BTreeMap::new();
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
        for (topic, (dds_type, offered)) in offers {
            self.seen.insert(topic.clone());
            if let Some(&k) = self.by_name.get(&topic) {
                let state = &mut self.topics[k];
                if offered.len() > state.report.publishers {
                    if state.report.reliability == "reliable" && offered.iter().any(|o| !o.0) {
                        tracing_warn(&format!(
                            "{topic}: a best-effort publisher joined a topic recorded as reliable; its samples are not heard"
                        ));
                    }
                    state.report.publishers = offered.len();
                }
                continue;
            }
            if self.ignored.contains(&topic) || !self.patterns.iter().any(|p| glob_match(p, &topic))
            {
                continue;
            }
            let Some(kind) = Kind::of_dds(&dds_type) else {
                tracing_warn(&format!(
                    "{topic} matches but its type `{dds_type}` is not one the observer records (PoseStamped, PoseArray, UInt32, TFMessage, Odometry, DiagnosticArray, MarkerArray); skipped"
                ));
                self.ignored.insert(topic);
                continue;
            };
            if let Err(e) = self.subscribe(&topic, kind, &offered) {
                tracing_warn(&format!("{topic}: {e:#}; skipped"));
                self.ignored.insert(topic);
            }
        }
    }

    fn subscribe(
        &mut self,
        topic: &str,
        kind: Kind,
        offered: &[(bool, bool)],
    ) -> anyhow::Result<()> {
        let reliable = offered.iter().all(|o| o.0);
        let transient = offered.iter().all(|o| o.1);
        let base = if reliable {
            ros::reliable(1000)
        } else {
            ros::best_effort(1000)
        };
        let qos = if transient {
            base.durability(ros2_client::qos::Durability::TransientLocal)
        } else {
            base
        };
        let index = self.topics.len();
        let tx = self.tx.clone();
        let qos_list = bag_qos(offered);
        let id = match kind {
            Kind::Pose => {
                let sub = ros::subscription::<PoseStamped>(&mut self.node, topic, &qos)?;
                tokio::spawn(listen(sub, index, tx, Sample::Pose));
                self.writer.add_topic::<PoseStamped>(topic, qos_list)
            }
            Kind::Array => {
                let sub = ros::subscription::<PoseArray>(&mut self.node, topic, &qos)?;
                tokio::spawn(listen(sub, index, tx, Sample::Array));
                self.writer.add_topic::<PoseArray>(topic, qos_list)
            }
            Kind::Episode => {
                let sub = ros::subscription::<UInt32>(&mut self.node, topic, &qos)?;
                tokio::spawn(listen(sub, index, tx, Sample::Episode));
                self.writer.add_topic::<UInt32>(topic, qos_list)
            }
            Kind::Tf => {
                let sub = ros::subscription::<TFMessage>(&mut self.node, topic, &qos)?;
                tokio::spawn(listen(sub, index, tx, Sample::Tf));
                self.writer.add_topic::<TFMessage>(topic, qos_list)
            }
            Kind::Odom => {
                let sub = ros::subscription::<Odometry>(&mut self.node, topic, &qos)?;
                tokio::spawn(listen(sub, index, tx, |m| Sample::Odom(Box::new(m))));
                self.writer.add_topic::<Odometry>(topic, qos_list)
            }
            Kind::Diagnostics => {
                let sub = ros::subscription::<DiagnosticArray>(&mut self.node, topic, &qos)?;
                tokio::spawn(listen(sub, index, tx, |m| Sample::Diagnostics(Box::new(m))));
                self.writer.add_topic::<DiagnosticArray>(topic, qos_list)
            }
            Kind::Markers => {
                let sub = ros::subscription::<MarkerArray>(&mut self.node, topic, &qos)?;
                tokio::spawn(listen(sub, index, tx, |m| Sample::Markers(Box::new(m))));
                self.writer.add_topic::<MarkerArray>(topic, qos_list)
            }
        };
        let reliability = if reliable { "reliable" } else { "best_effort" };
        eprintln!(
            "observe: recording {topic} ({}, {reliability}{}, {} publisher{})",
            kind.ros_type(),
            if transient { ", transient local" } else { "" },
            offered.len(),
            if offered.len() == 1 { "" } else { "s" }
        );
        self.topics.push(TopicState {
            report: TopicReport {
                topic: topic.to_string(),
                type_name: kind.ros_type().to_string(),
                reliability,
                transient_local: transient,
                publishers: offered.len(),
                messages: 0,
                rate_hz: 0.0,
                gaps: 0,
                longest_gap_s: 0.0,
                rejected_non_finite: 0,
                undecodable: 0,
                out_of_order: 0,
                duplicates: 0,
            },
            id,
            first_log_ns: 0,
            last_log_ns: 0,
            last_stamp_ns: 0,
            mean_interval_ns: 0.0,
            window: 0,
            last_seq: HashMap::new(),
        });
        self.by_name.insert(topic.to_string(), index);
        Ok(())
    }

    fn record(&mut self, r: Received) -> anyhow::Result<()> {
        let Some(state) = self.topics.get_mut(r.topic) else {
            return Ok(());
        };
        let Some(publish_ns) = state.admit(&r) else {
            return Ok(());
        };
        let id = state.id;
        let written = match &r.sample {
            Sample::Pose(m) => self.writer.write(id, r.log_ns, publish_ns, m),
            Sample::Array(m) => self.writer.write(id, r.log_ns, publish_ns, m),
            Sample::Episode(m) => self.writer.write(id, r.log_ns, publish_ns, m),
            Sample::Tf(m) => self.writer.write(id, r.log_ns, publish_ns, m),
            Sample::Odom(m) => self.writer.write(id, r.log_ns, publish_ns, m.as_ref()),
            Sample::Diagnostics(m) => self.writer.write(id, r.log_ns, publish_ns, m.as_ref()),
            Sample::Markers(m) => self.writer.write(id, r.log_ns, publish_ns, m.as_ref()),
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
            eprintln!(
                "observe {:>6.1} s: no topic matches {} yet ({} topics seen)",
                elapsed.as_secs_f64(),
                self.patterns.join(", "),
                self.seen.len()
            );
        }
        for t in &mut self.topics {
            let rate = t.window as f64 / every.as_secs_f64();
            t.window = 0;
            let silent_s = if t.report.messages > 0 {
                now.saturating_sub(t.last_log_ns) as f64 / 1e9
            } else {
                elapsed.as_secs_f64()
            };
            let silence = if silent_s > 2.0 {
                format!(", silent for {silent_s:.0} s")
            } else {
                String::new()
            };
            eprintln!(
                "observe {:>6.1} s: {} {} msgs, {rate:.1}/s, {} gaps, {} rejected{silence}",
                elapsed.as_secs_f64(),
                t.report.topic,
                t.report.messages,
                t.report.gaps,
                t.report.rejected_non_finite + t.report.undecodable,
            );
        }
    }

    fn report(&self, started: Instant, stopped_by: &'static str) -> ObserveReport {
        let topics: Vec<TopicReport> = self
            .topics
            .iter()
            .map(|t| {
                let mut r = t.report.clone();
                let span = t.last_log_ns.saturating_sub(t.first_log_ns) as f64 / 1e9;
                r.rate_hz = if span > 0.0 && r.messages > 1 {
                    (r.messages - 1) as f64 / span
                } else {
                    0.0
                };
                r
            })
            .collect();
        let unmatched_patterns = self
            .patterns
            .iter()
            .filter(|p| !self.topics.iter().any(|t| glob_match(p, &t.report.topic)))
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

/// A folder that holds nothing but the `metadata.yaml` of an empty bag (what a
/// run that matched no topic leaves) is taken as a fresh folder.
fn forget_empty_bag(dir: &std::path::Path) -> anyhow::Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    let names: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.file_name()))
        .collect();
    let meta = dir.join(swarm_bags::metadata::FILE_NAME);
    let empty = names.len() == 1
        && names[0] == swarm_bags::metadata::FILE_NAME
        && swarm_bags::metadata::read_foreign(&meta)
            .is_ok_and(|m| m.message_count == 0 && m.relative_file_paths.is_empty());
    if empty {
        std::fs::remove_file(&meta)
            .with_context(|| format!("removing the empty bag's {}", meta.display()))?;
    }
    Ok(())
}

/// `swarmtwin observe`.
pub fn run(args: &Settings) -> anyhow::Result<()> {
    for p in &args.topics {
        check_pattern(p)?;
    }
    let options = WriterOptions {
        max_bag_size_bytes: args.max_bag_size_mb.map(|mb| (mb * 1e6) as u64),
        max_bag_duration_ns: args.max_bag_duration_s.map(|s| (s * 1e9) as u64),
        ..WriterOptions::default()
    };
    let holds_bag = swarm_bags::reader::mcap_files_in(&args.out).is_ok_and(|f| !f.is_empty());
    forget_empty_bag(&args.out)?;
    let writer = if holds_bag {
        // A restart into the same folder (after a crash, say): recover what the
        // last run left, then continue in new files after it.
        let (writer, recovered) = BagWriter::resume(&args.out, options)
            .with_context(|| format!("continuing the bag at {}", args.out.display()))?;
        if recovered.rewritten {
            eprintln!(
                "observe: {} was left unfinished: recovered {} messages (originals kept in {})",
                args.out.display(),
                recovered.messages,
                recovered.originals_kept_in.as_deref().unwrap_or("?")
            );
        }
        eprintln!(
            "observe: continuing the bag at {} in a new file ({} messages already there)",
            args.out.display(),
            recovered.messages
        );
        writer
    } else {
        BagWriter::create(&args.out, options)
            .with_context(|| format!("starting a bag at {}", args.out.display()))?
    };
    let runtime = ros::runtime()?;
    let (report, failure) = runtime.block_on(observe(args, writer))?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_summary(&report);
    }
    if let Some(e) = failure {
        return Err(e);
    }
    if report.topics.is_empty() {
        anyhow::bail!(
            "no topic matched {} in {:.0} s, so nothing was recorded to {}{}; topics seen: {}. Check the pattern (--topics) and ROS_DOMAIN_ID",
            args.topics.join(", "),
            report.duration_s,
            report.bag,
            if holds_bag {
                " (what it held is untouched)"
            } else {
                ""
            },
            if report.topics_seen.is_empty() {
                "none (is anything publishing on this domain?)".to_string()
            } else {
                report.topics_seen.join(", ")
            }
        );
    }
    Ok(())
}

fn print_summary(report: &ObserveReport) {
    println!(
        "recorded {} messages in {:.1} s to {} (stopped by {})",
        report.messages, report.duration_s, report.bag, report.stopped_by
    );
    for t in &report.topics {
        println!(
            "  {:<24} {:>9} msgs {:>8.1} Hz  {} gaps (longest {:.2} s)  {} rejected  {} out of order  {} duplicates",
            t.topic,
            t.messages,
            t.rate_hz,
            t.gaps,
            t.longest_gap_s,
            t.rejected_non_finite + t.undecodable,
            t.out_of_order,
            t.duplicates
        );
    }
    for p in &report.unmatched_patterns {
        println!("  pattern {p} matched no topic");
    }
}

async fn observe(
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
    let mut failure = None;
    let stopped_by = loop {
        tokio::select! {
            biased;
            () = &mut stop => break "signal",
            () = &mut deadline => break "duration",
            Some(r) = rx.recv() => {
                if let Err(e) = observer.record(r) {
                    failure = Some(e);
                    break "error";
                }
            }
            _ = discovery.tick() => observer.discover(&participant),
            _ = status.tick() => {
                if !args.quiet {
                    observer.status(started.elapsed(), every);
                }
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
    let dir = observer.writer.dir().to_path_buf();
    let finished = observer.writer.finish();
    match (finished, failure) {
        (Ok(_), failure) => Ok((report, failure)),
        (Err(e), None) => {
            Err(anyhow::Error::new(e).context(format!("finishing the bag at {}", dir.display())))
        }
        // The first failure says what happened; finishing fails the same way.
        (Err(_), Some(first)) => Ok((report, Some(first))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs_stay_within_a_name_segment() {
        assert!(glob_match("/cf*/pose", "/cf12/pose"));
        assert!(glob_match("/arena/*", "/arena/entities"));
        assert!(glob_match("/tf", "/tf"));
        assert!(!glob_match("/tf", "/tf_static"));
        assert!(!glob_match("/cf*/pose", "/cf1/x/pose"));
        assert!(!glob_match("/arena/*", "/arena/a/b"));
        assert!(glob_match("/*/pose", "/cf3/pose"));
    }

    #[test]
    fn patterns_must_be_topic_names() {
        assert!(check_pattern("/cf*/pose").is_ok());
        for bad in [
            "cf*/pose",
            "/",
            "/cf?/pose",
            "/a//b",
            "/cf[1-3]/pose",
            "/cf**/pose",
        ] {
            let err = check_pattern(bad).unwrap_err().to_string();
            assert!(err.contains(bad), "{err}");
        }
    }

    #[test]
    fn dds_type_names_map_to_kinds() {
        assert_eq!(
            Kind::of_dds("geometry_msgs::msg::dds_::PoseStamped_"),
            Some(Kind::Pose)
        );
        assert_eq!(
            Kind::of_dds("std_msgs::msg::dds_::UInt32_"),
            Some(Kind::Episode)
        );
        assert_eq!(Kind::of_dds("std_msgs::msg::dds_::String_"), None);
    }
}
