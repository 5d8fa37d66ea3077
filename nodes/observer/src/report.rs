//! What the observer reports: each recorded topic's counters ([`TopicReport`]),
//! the whole recording ([`ObserveReport`], what `observe --json` prints) and the
//! summary printed without `--json`.

use serde::Serialize;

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

impl TopicReport {
    /// A topic subscribed with `reliability` (and transient local or not) that
    /// `publishers` publish on, nothing counted yet.
    pub fn new(
        topic: &str,
        type_name: &str,
        reliability: &'static str,
        transient_local: bool,
        publishers: usize,
    ) -> Self {
        Self {
            topic: topic.to_string(),
            type_name: type_name.to_string(),
            reliability,
            transient_local,
            publishers,
            messages: 0,
            rate_hz: 0.0,
            gaps: 0,
            longest_gap_s: 0.0,
            rejected_non_finite: 0,
            undecodable: 0,
            out_of_order: 0,
            duplicates: 0,
        }
    }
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

/// The summary of a recording, as `observe` prints it.
pub fn summary_text(report: &ObserveReport) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "recorded {} messages in {:.1} s to {} (stopped by {})",
        report.messages, report.duration_s, report.bag, report.stopped_by
    );
    for t in &report.topics {
        let _ = writeln!(
            out,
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
        let _ = writeln!(out, "  pattern {p} matched no topic");
    }
    out
}
