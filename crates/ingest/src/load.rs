//! Loading a lab's recordings as demonstrations: the checks between
//! [`crate::ingest`] and a learner. A bag without robots, recorded around other
//! fixed entities, with episodes of another length than the scenario's, or
//! without one complete episode is refused with a [`LoadError`] that says what
//! to do.

use std::path::{Path, PathBuf};

use swarm_bags::{Bag, BagError};
use swarm_sim::{Scenario, Track};

use crate::{Doubt, IngestOptions, PoseSource, QualityReport, RecordingTiming, ingest};

/// Why recordings could not be loaded as demonstrations.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The robot pattern does not name the robot with exactly one `*`.
    #[error(
        "robot pattern `{0}` needs exactly one `*` standing for the robot's name, e.g. /cf*/pose"
    )]
    Pattern(String),
    /// The bag could not be opened.
    #[error(transparent)]
    Open(#[from] BagError),
    /// Ingestion failed part way.
    #[error("ingesting {}", .bag.display())]
    Ingest {
        /// The bag.
        bag: PathBuf,
        /// What went wrong.
        #[source]
        source: BagError,
    },
    /// No pose of `source` was found; `hint` names what the bag does hold.
    #[error("{}: no robot poses found (looked for {looked_for}); {hint}", .bag.display())]
    NoRobots {
        /// The bag.
        bag: PathBuf,
        /// What was looked for.
        looked_for: String,
        /// What the bag holds that could be poses, and the flag to read it with.
        hint: String,
    },
    /// The bag's `/arena/entities` are not the scenario's fixed cells.
    #[error(
        "{}: its /arena/entities are not the fixed cells of scenario `{scenario}`; was it recorded in another scenario? (see `swarmtwin bag check`, or write a scenario for this swarm with `swarmtwin scenario from-bag`)",
        .bag.display()
    )]
    OtherEntities {
        /// The bag.
        bag: PathBuf,
        /// The scenario.
        scenario: String,
    },
    /// The timing or the episode boundaries are in doubt.
    #[error("{}: {doubts}; see `swarmtwin bag check`", .bag.display())]
    InDoubt {
        /// The bag.
        bag: PathBuf,
        /// What is in doubt and what to pin, every doubt.
        doubts: String,
    },
    /// Ingestion made no complete demonstration; `why` says what went wrong.
    #[error("{}: {why}; see `swarmtwin bag check`", .bag.display())]
    NoDemonstration {
        /// The bag.
        bag: PathBuf,
        /// Why, in one clause.
        why: String,
    },
}

/// Ingestion options for robots from `source`, whose pattern must name the
/// robot with exactly one `*`.
pub fn ingest_options(source: &PoseSource) -> Result<IngestOptions, LoadError> {
    let pattern = match source {
        PoseSource::PoseTopics(p) | PoseSource::Tf(p) | PoseSource::Odometry(p) => p,
        // The robots are the names in the messages, not parts of the topic.
        PoseSource::NamedPoses(_) => "*",
    };
    if pattern.matches('*').count() != 1 {
        return Err(LoadError::Pattern(pattern.to_string()));
    }
    Ok(IngestOptions {
        source: source.clone(),
        ..IngestOptions::default()
    })
}

/// The error for a bag at `bag_path` in which `source` found no robot, with a
/// hint at what the bag holds that could be robot poses.
pub fn no_robots(bag: &Bag, bag_path: &Path, source: &PoseSource) -> LoadError {
    LoadError::NoRobots {
        bag: bag_path.to_path_buf(),
        looked_for: match source {
            PoseSource::PoseTopics(p) => format!("PoseStamped topics {p}"),
            PoseSource::Tf(p) => format!("/tf child frames {p}"),
            PoseSource::Odometry(p) => format!("Odometry topics {p}"),
            PoseSource::NamedPoses(t) => format!("NamedPoseArray on {t}"),
        },
        hint: pose_topics_hint(bag),
    }
}

/// The demonstrations of bags and the timing each bag was read with.
#[derive(Debug, Clone, Default)]
pub struct Recordings {
    /// Every demonstration's cells, `[demo][step][agent]`, the bags in order.
    pub tracks: Vec<Track>,
    /// For a swarm that does not hover (`timing = "sampled"`): every
    /// demonstration's poses, `[demo][step][agent]` (x, y) metres, that its
    /// cells were walked from; empty else.
    pub positions_m: Vec<Vec<Vec<[f64; 2]>>>,
    /// Per bag: its path and the control period, phase and episode length its
    /// poses were resampled with (what a model card records).
    pub timing: Vec<(String, RecordingTiming)>,
}

/// Whether `dir` holds a bag itself: a `metadata.yaml` or an `.mcap` file.
fn holds_a_bag(dir: &Path) -> bool {
    dir.join(swarm_bags::metadata::FILE_NAME).is_file()
        || swarm_bags::reader::mcap_files_in(dir).is_ok_and(|f| !f.is_empty())
}

/// `paths` with each folder of bags (a folder that holds no bag itself but
/// folders that do, as labs keep one bag per run) replaced by those bags, in
/// name order; every other path as given.
pub fn expand_bags(paths: &[PathBuf]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for path in paths {
        let runs = (path.is_dir() && !holds_a_bag(path))
            .then(|| std::fs::read_dir(path).ok())
            .flatten()
            .map(|entries| {
                let mut runs: Vec<PathBuf> = entries
                    .filter_map(Result::ok)
                    .map(|e| e.path())
                    .filter(|p| p.is_dir() && holds_a_bag(p))
                    .collect();
                runs.sort();
                runs
            })
            .unwrap_or_default();
        if runs.is_empty() {
            out.push(path.clone());
        } else {
            out.extend(runs);
        }
    }
    out
}

/// The demonstrations of `bags` (bags, or folders of one bag per run:
/// [`expand_bags`]) for `scenario`, refusing a bag without robots, without a
/// complete episode, recorded around other fixed entities, or whose episodes
/// are not the scenario's length.
pub fn load_recordings(
    bags: &[PathBuf],
    scenario: &Scenario,
    source: &PoseSource,
) -> Result<Recordings, LoadError> {
    let options = ingest_options(source)?;
    let mut out = Recordings::default();
    for path in &expand_bags(bags) {
        let bag = Bag::open(path)?;
        let (found, quality) =
            ingest(&bag, scenario, &options).map_err(|source| LoadError::Ingest {
                bag: path.clone(),
                source,
            })?;
        if quality.robots.is_empty() {
            return Err(no_robots(&bag, path, source));
        }
        usable(path, scenario, &quality, found.len())?;
        for d in found {
            if !d.positions_m.is_empty() {
                out.positions_m.push(d.positions_m);
            }
            out.tracks.push(d.cells);
        }
        out.timing
            .push((path.display().to_string(), quality.timing));
    }
    Ok(out)
}

/// The demonstrations' cells of `bags` for `scenario` ([`load_recordings`]).
pub fn load_demonstrations(
    bags: &[PathBuf],
    scenario: &Scenario,
    source: &PoseSource,
) -> Result<Vec<Track>, LoadError> {
    Ok(load_recordings(bags, scenario, source)?.tracks)
}

/// Refuses what ingestion found in `path` when it cannot serve as
/// demonstrations of `scenario`, saying why and what to do.
fn usable(
    path: &Path,
    scenario: &Scenario,
    quality: &QualityReport,
    found: usize,
) -> Result<(), LoadError> {
    if quality.entities_mismatch {
        return Err(LoadError::OtherEntities {
            bag: path.to_path_buf(),
            scenario: scenario.name.clone(),
        });
    }
    if !quality.doubts.is_empty() {
        return Err(LoadError::InDoubt {
            bag: path.to_path_buf(),
            doubts: doubts_text(&quality.doubts),
        });
    }
    if found == 0 {
        return Err(LoadError::NoDemonstration {
            bag: path.to_path_buf(),
            why: why_none(quality),
        });
    }
    Ok(())
}

/// Every doubt and its pin, in one paragraph.
pub fn doubts_text(doubts: &[Doubt]) -> String {
    doubts
        .iter()
        .map(|d| format!("in doubt: {}; pin: {}", d.what, d.pin))
        .collect::<Vec<_>>()
        .join("; ")
}

/// Why ingestion made no complete demonstration, in one clause.
pub fn why_none(q: &QualityReport) -> String {
    if q.episodes_found == 0 {
        return "no episode found (no pose of a robot lies on the arena)".into();
    }
    let mut why = Vec::new();
    if q.off_arena > 0 {
        why.push(format!(
            "{} poses off the arena (is the arena the swarm's, its corner [motion] arena_origin_m included? `scenario from-bag` reads the swarm's)",
            q.off_arena
        ));
    }
    if let Some(g) = q.gaps.first() {
        why.push(format!(
            "{} samples without a pose within {} s (first: robot {} in episode {} at step {}; the timing line of `bag check` says when samples were taken)",
            q.gaps.len(),
            IngestOptions::default().tolerance_s,
            g.robot,
            g.episode,
            g.step
        ));
    }
    if let Some((episode, robot)) = q.missing_robots.first() {
        let mut episodes: Vec<u32> = q.missing_robots.iter().map(|(e, _)| *e).collect();
        episodes.dedup();
        why.push(format!(
            "{} robots missing from episodes (first: {robot} in episode {episode}; {} episodes affected)",
            q.missing_robots.len(),
            episodes.len()
        ));
    }
    if let Some((episode, steps)) = q.off_the_fit.first() {
        why.push(format!(
            "{} episodes whose cells disagree with the robots' moves on the grid of goals (first: episode {episode}, at {steps} steps: the timing or the episode's start is wrong for it)",
            q.off_the_fit.len()
        ));
    }
    if q.shared_cells > 0 {
        why.push(format!(
            "{} samples where two robots stood in one cell (is the grid the swarm's?)",
            q.shared_cells
        ));
    }
    if q.undecodable > 0 {
        let topics: Vec<String> = q
            .undecodable_topics
            .iter()
            .map(|(topic, u)| format!("{topic}: {} ({})", u.count, u.first_error))
            .collect();
        why.push(format!(
            "{} messages not used as poses ({})",
            q.undecodable,
            topics.join("; ")
        ));
    }
    if let Some(w) = q.warnings.first() {
        why.push(format!("and a warning: {w}"));
    }
    format!(
        "no complete demonstration in {} episodes: {}",
        q.episodes_found,
        if why.is_empty() {
            "every episode was incomplete".into()
        } else {
            why.join("; ")
        }
    )
}

/// What a bag offers that could be robot poses, as a hint naming the flag to
/// read it with.
fn pose_topics_hint(bag: &Bag) -> String {
    let topics = bag.summary().map(|s| s.topics).unwrap_or_default();
    let of = |ty: &str| -> Vec<&str> {
        topics
            .iter()
            .filter(|t| t.type_name == ty)
            .map(|t| t.topic.as_str())
            .collect()
    };
    let mut hints = Vec::new();
    for (ty, flag) in [
        ("geometry_msgs/msg/PoseStamped", "--topics"),
        ("nav_msgs/msg/Odometry", "--odom"),
    ] {
        let names = of(ty);
        if names.is_empty() {
            continue;
        }
        let shown: Vec<&str> = names.iter().take(4).copied().collect();
        let more = names.len().saturating_sub(shown.len());
        let listed = if more > 0 {
            format!("{} and {more} more", shown.join(", "))
        } else {
            shown.join(", ")
        };
        hints.push(match common_pattern(&names) {
            Some(p) => format!("it has {ty} on {listed}: try {flag} '{p}'"),
            None => format!("it has {ty} on {listed}: name them with {flag} PATTERN"),
        });
    }
    for topic in of("motion_capture_tracking_interfaces/msg/NamedPoseArray") {
        hints.push(format!(
            "it has motion_capture_tracking_interfaces/msg/NamedPoseArray on {topic}: try --poses {topic}"
        ));
    }
    if !of("tf2_msgs/msg/TFMessage").is_empty() {
        hints.push("it has /tf: try --tf with the robots' child frames, e.g. --tf 'cf*'".into());
    }
    // Types we have no code for are read through their stored schemas.
    const OURS: [&str; 8] = [
        "geometry_msgs/msg/PoseStamped",
        "nav_msgs/msg/Odometry",
        "motion_capture_tracking_interfaces/msg/NamedPoseArray",
        "tf2_msgs/msg/TFMessage",
        "geometry_msgs/msg/PoseArray",
        "std_msgs/msg/UInt32",
        "diagnostic_msgs/msg/DiagnosticArray",
        "visualization_msgs/msg/MarkerArray",
    ];
    let other: Vec<String> = topics
        .iter()
        .filter(|t| !OURS.contains(&t.type_name.as_str()) && !t.topic.starts_with("/arena/"))
        .take(4)
        .map(|t| format!("{} ({})", t.topic, t.type_name))
        .collect();
    if !other.is_empty() {
        hints.push(format!(
            "it has {}: a type with poses is read through its stored schema, one robot per topic with --topics PATTERN, or every named body of one topic with --poses TOPIC",
            other.join(", ")
        ));
    }
    if hints.is_empty() {
        "it holds no PoseStamped, Odometry or /tf topic (see `swarmtwin bag info`)".into()
    } else {
        hints.join("; ")
    }
}

/// A pattern with one `*` that matches every name of `names` (two or more),
/// the `*` standing for what differs, if what differs holds no `/`.
fn common_pattern(names: &[&str]) -> Option<String> {
    let (first, rest) = names.split_first()?;
    if rest.is_empty() {
        return None;
    }
    let shortest = names.iter().map(|n| n.len()).min()?;
    let common = |a: &mut dyn Iterator<Item = (u8, u8)>| a.take_while(|(x, y)| x == y).count();
    let prefix = rest
        .iter()
        .map(|s| common(&mut first.bytes().zip(s.bytes())))
        .min()?;
    let suffix = rest
        .iter()
        .map(|s| common(&mut first.bytes().rev().zip(s.bytes().rev())))
        .min()?
        .min(shortest.saturating_sub(prefix + 1));
    let pattern = format!(
        "{}*{}",
        first.get(..prefix)?,
        first.get(first.len() - suffix..)?
    );
    names
        .iter()
        .all(|n| crate::match_star(&pattern, n).is_some())
        .then_some(pattern)
}

#[cfg(test)]
mod tests {
    use super::common_pattern;

    #[test]
    fn a_pattern_names_what_differs() {
        let p = |names: &[&str]| common_pattern(names);
        assert_eq!(
            p(&["/drone_a/pose", "/drone_b/pose"]).as_deref(),
            Some("/drone_*/pose")
        );
        assert_eq!(
            p(&["/cf1/pose", "/cf2/pose", "/cf10/pose"]).as_deref(),
            Some("/cf*/pose")
        );
        assert_eq!(p(&["/a/x/pose", "/b/y/pose"]), None);
        assert_eq!(p(&["/cf1/pose"]), None);
    }
}
