//! The admission of one received message, without DDS: the message types the
//! observer records ([`Kind`], [`Sample`]), what a listener passes on
//! ([`Received`]), and a recorded topic's counters ([`TopicState`]): non-finite
//! poses and undecodable samples are rejected and counted; gaps, repeated samples
//! and stamps out of order are counted and the sample kept.

use std::collections::HashMap;
use std::time::Duration;

use swarm_msgs::RosMessage;
use swarm_msgs::diagnostic_msgs::DiagnosticArray;
use swarm_msgs::geometry_msgs::{Pose, PoseArray, PoseStamped};
use swarm_msgs::motion_capture_tracking_interfaces::NamedPoseArray;
use swarm_msgs::nav_msgs::Odometry;
use swarm_msgs::std_msgs::UInt32;
use swarm_msgs::tf2_msgs::TFMessage;
use swarm_msgs::visualization_msgs::MarkerArray;

use crate::report::TopicReport;

/// The message types the observer records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Pose,
    Array,
    Episode,
    Tf,
    Odom,
    Diagnostics,
    Markers,
    Named,
}

impl Kind {
    const ALL: [Kind; 8] = [
        Kind::Pose,
        Kind::Array,
        Kind::Episode,
        Kind::Tf,
        Kind::Odom,
        Kind::Diagnostics,
        Kind::Markers,
        Kind::Named,
    ];

    pub(crate) fn ros_type(self) -> &'static str {
        match self {
            Kind::Pose => PoseStamped::TYPE_NAME,
            Kind::Array => PoseArray::TYPE_NAME,
            Kind::Episode => UInt32::TYPE_NAME,
            Kind::Tf => TFMessage::TYPE_NAME,
            Kind::Odom => Odometry::TYPE_NAME,
            Kind::Diagnostics => DiagnosticArray::TYPE_NAME,
            Kind::Markers => MarkerArray::TYPE_NAME,
            Kind::Named => NamedPoseArray::TYPE_NAME,
        }
    }

    /// The kind whose DDS type name (`pkg::msg::dds_::Type_`) is `dds`.
    pub(crate) fn of_dds(dds: &str) -> Option<Kind> {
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
pub(crate) enum Sample {
    Pose(PoseStamped),
    Array(PoseArray),
    Episode(UInt32),
    Tf(TFMessage),
    Odom(Box<Odometry>),
    Diagnostics(Box<DiagnosticArray>),
    Markers(Box<MarkerArray>),
    Named(Box<NamedPoseArray>),
    /// A sample that did not decode as its topic's type.
    Undecodable(String),
}

/// A message as a listener passes it on.
pub(crate) struct Received {
    /// Index of the topic among the recorded ones.
    pub(crate) topic: usize,
    /// Receive time, ns since the epoch.
    pub(crate) log_ns: u64,
    pub(crate) sample: Sample,
    /// The writer's GID and the sample's sequence number, when the sample decoded.
    pub(crate) writer: Option<([u8; 16], i64)>,
}

/// Whether every value of `p` is finite.
pub(crate) fn finite(p: &Pose) -> bool {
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

/// One recorded topic: its counters and what admission remembers between samples.
pub(crate) struct TopicState {
    pub(crate) report: TopicReport,
    first_log_ns: u64,
    last_log_ns: u64,
    last_stamp_ns: u64,
    mean_interval_ns: f64,
    window: u64,
    last_seq: HashMap<[u8; 16], (i64, u64)>,
}

impl TopicState {
    /// A topic with nothing received yet.
    pub(crate) fn new(report: TopicReport) -> Self {
        Self {
            report,
            first_log_ns: 0,
            last_log_ns: 0,
            last_stamp_ns: 0,
            mean_interval_ns: 0.0,
            window: 0,
            last_seq: HashMap::new(),
        }
    }

    /// Counts a sample and returns its publish time, or `None` to drop it.
    pub(crate) fn admit(&mut self, r: &Received) -> Option<u64> {
        let stamp_ns = self.stamp_of(&r.sample)?;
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
        self.time(r.log_ns);
        Some(if stamp_ns == 0 { r.log_ns } else { stamp_ns })
    }

    /// The header stamp of a sample worth recording (0 for a type without one),
    /// or `None` after counting a sample that is not.
    fn stamp_of(&mut self, sample: &Sample) -> Option<u64> {
        Some(match sample {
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
            Sample::Named(n) => {
                if !n.poses.iter().all(|p| finite(&p.pose)) {
                    return self.reject("a named pose with a NaN or infinite value");
                }
                n.header.stamp.as_nanos()
            }
            Sample::Episode(_) => 0,
            Sample::Diagnostics(d) => d.header.stamp.as_nanos(),
            Sample::Markers(m) => m.markers.first().map_or(0, |m| m.header.stamp.as_nanos()),
            Sample::Undecodable(e) => {
                self.report.undecodable += 1;
                if self.report.undecodable <= 3 {
                    log::warn!(
                        "{}: a sample did not decode as {} ({e}); not recorded",
                        self.report.topic,
                        self.report.type_name
                    );
                }
                return None;
            }
        })
    }

    /// Counts an admitted sample received at `log_ns`: gaps, the longest
    /// silence, the running mean interval.
    fn time(&mut self, log_ns: u64) {
        if self.report.messages == 0 {
            self.first_log_ns = log_ns;
        } else {
            let dt = log_ns.saturating_sub(self.last_log_ns) as f64;
            let long = (5.0 * self.mean_interval_ns).max(0.25e9);
            if self.report.messages >= 10 && dt > long {
                self.report.gaps += 1;
            }
            self.report.longest_gap_s = self.report.longest_gap_s.max(dt / 1e9);
            let k = self.report.messages.min(100) as f64;
            self.mean_interval_ns += (dt - self.mean_interval_ns) / k;
        }
        self.last_log_ns = self.last_log_ns.max(log_ns);
        self.report.messages += 1;
        self.window += 1;
    }

    /// Counts a pose with a NaN or infinite value, warning now and then.
    fn reject(&mut self, what: &str) -> Option<u64> {
        self.report.rejected_non_finite += 1;
        let n = self.report.rejected_non_finite;
        if n <= 3 || n.is_power_of_two() {
            log::warn!(
                "{}: rejected {what} ({n} so far); it is not recorded",
                self.report.topic
            );
        }
        None
    }

    /// The live status line at `elapsed` since the start (`now` in ns since the
    /// epoch), with the rate over the last `every`; starts the next window.
    pub(crate) fn status_line(&mut self, elapsed: Duration, every: Duration, now: u64) -> String {
        let rate = self.window as f64 / every.as_secs_f64();
        self.window = 0;
        let silent_s = if self.report.messages > 0 {
            now.saturating_sub(self.last_log_ns) as f64 / 1e9
        } else {
            elapsed.as_secs_f64()
        };
        let silence = if silent_s > 2.0 {
            format!(", silent for {silent_s:.0} s")
        } else {
            String::new()
        };
        format!(
            "{:>6.1} s: {} {} msgs, {rate:.1}/s, {} gaps, {} rejected{silence}",
            elapsed.as_secs_f64(),
            self.report.topic,
            self.report.messages,
            self.report.gaps,
            self.report.rejected_non_finite + self.report.undecodable,
        )
    }

    /// The topic's counters with its rate over the recording.
    pub(crate) fn final_report(&self) -> TopicReport {
        let mut r = self.report.clone();
        let span = self.last_log_ns.saturating_sub(self.first_log_ns) as f64 / 1e9;
        r.rate_hz = if span > 0.0 && r.messages > 1 {
            (r.messages - 1) as f64 / span
        } else {
            0.0
        };
        r
    }
}

#[cfg(test)]
mod tests;
