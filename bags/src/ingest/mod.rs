//! Ingestion: a bag of recorded poses becomes control-layer demonstrations.
//!
//! Each robot's pose is sampled once per control step, a quarter period before
//! each next goal (`takeoff_s + k * control_period_s - period / 4` after each
//! `/arena/episode` marker, or after the start of each fixed-length episode when a
//! bag has no markers), mapped to its grid cell, and
//! the actions are inferred from consecutive cells. Everything odd is counted in a
//! [`QualityReport`]: gaps, jumps of more than one cell per step, robots missing
//! from an episode, NaN or infinite poses, stamps out of order, ambiguous actions.
//!
//! Times are the bag's publish times by default ([`Clock::Publish`]): the header
//! stamp the observer stores there, the clock of whoever measured the pose, so a
//! swarm flown faster than real time (`swarm --time-scale`) resamples at its own
//! control period. An `/arena/episode` marker has no stamp of its own: its
//! episode starts at the next stamped message (the swarm's `/arena/entities`,
//! stamped with the episode's start). [`Clock::Log`] uses the receive times
//! instead, for robots whose clocks disagree.
//!
//! By concern: `episodes` splits the stream of poses into episodes, `messages`
//! decodes each message by topic, `resample` turns an episode's poses into cells
//! and `actions` infers the actions between them; [`QualityReport`] is in
//! `report`.

mod actions;
mod episodes;
mod messages;
mod report;
mod resample;
#[cfg(test)]
mod tests;

use serde::Serialize;
use swarm_sim::{Cell, GridMap, Scenario};

pub use report::{Gap, QualityReport};

use crate::error::BagError;
use crate::reader::{Bag, Damage, MessageRef};

/// Where robot poses come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PoseSource {
    /// `geometry_msgs/PoseStamped` topics matching a pattern with one `*` that
    /// names the robot, e.g. `/cf*/pose`.
    PoseTopics(String),
    /// `tf2_msgs/TFMessage` on `/tf`: transforms whose child frame matches the
    /// pattern (e.g. `cf*`).
    Tf(String),
    /// `nav_msgs/Odometry` topics matching the pattern (e.g. `/cf*/odom`).
    Odometry(String),
}

impl PoseSource {
    /// The source that a command line's flags name: `/tf` child frames when
    /// `tf` is given, else Odometry topics when `odom` is, else the PoseStamped
    /// `topics`.
    pub fn from_flags(topics: String, tf: Option<String>, odom: Option<String>) -> Self {
        match (tf, odom) {
            (Some(tf), _) => Self::Tf(tf),
            (None, Some(odom)) => Self::Odometry(odom),
            (None, None) => Self::PoseTopics(topics),
        }
    }
}

/// How to ingest.
#[derive(Debug, Clone, PartialEq)]
pub struct IngestOptions {
    /// Where poses come from.
    pub source: PoseSource,
    /// Seconds between a sample time and the nearest pose that may stand for it.
    pub tolerance_s: f64,
    /// Which of a message's times to resample on.
    pub clock: Clock,
}

/// Which clock ingestion reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Clock {
    /// Each message's publish time (the header stamp, as `swarmtwin observe`
    /// records it); its log time where the publish time is 0.
    #[default]
    Publish,
    /// Each message's log time (when the recorder received it).
    Log,
}

impl Default for IngestOptions {
    fn default() -> Self {
        Self {
            source: PoseSource::PoseTopics(swarm_msgs::topics::POSE_PATTERN.into()),
            tolerance_s: 0.5,
            clock: Clock::Publish,
        }
    }
}

/// One demonstration: the cells of every agent at every control step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Demonstration {
    /// The episode number (the marker's value, or the index without markers).
    pub episode: u32,
    /// `[step][agent]`, the start first (`steps + 1` rows).
    pub cells: Vec<Vec<Cell>>,
    /// `[step][agent]`: the action that moves between consecutive cells, `None`
    /// where no single action does (a jump).
    pub actions: Vec<Vec<Option<u8>>>,
}

/// The poses of one episode as they come in.
#[derive(Debug, Default)]
struct EpisodeBuffer {
    episode: u32,
    start_ns: u64,
    /// Per robot: (log time, x, y).
    poses: Vec<Vec<(u64, f64, f64)>>,
}

/// Matches `text` against `pattern` with one `*`; returns what `*` stood for.
pub fn match_star<'a>(pattern: &str, text: &'a str) -> Option<&'a str> {
    let (prefix, suffix) = pattern.split_once('*')?;
    let rest = text.strip_prefix(prefix)?;
    let middle = rest.strip_suffix(suffix)?;
    (!middle.is_empty() && !middle.contains('/')).then_some(middle)
}

/// Robots sort by the number in their name (cf2 before cf10), then by name.
fn robot_key(name: &str) -> (u64, String) {
    let digits: String = name.chars().filter(char::is_ascii_digit).collect();
    (digits.parse().unwrap_or(u64::MAX), name.to_string())
}

/// Ingestion in progress: the robots met so far, the open episode and what has
/// been found.
struct Ingest<'a> {
    scenario: &'a Scenario,
    options: &'a IngestOptions,
    map: GridMap,
    /// The scenario's fixed cells, to compare `/arena/entities` with.
    entities: Vec<Cell>,
    robots: Vec<String>,
    report: QualityReport,
    current: Option<EpisodeBuffer>,
    demos: Vec<Demonstration>,
    last_seen: Vec<u64>,
    /// A marker whose episode opens at the next stamped message (publish clock).
    pending: Option<u32>,
}

/// Reads every demonstration of `bag` for `scenario`.
pub fn ingest(
    bag: &Bag,
    scenario: &Scenario,
    options: &IngestOptions,
) -> Result<(Vec<Demonstration>, QualityReport), BagError> {
    let mut state = Ingest::new(scenario, options);
    bag.read(Damage::Refuse, |m: &MessageRef| state.message(m))?;
    Ok(state.into_results())
}
