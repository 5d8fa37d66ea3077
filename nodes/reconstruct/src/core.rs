//! The node's core (no DDS): a reconstruction's [`Progress`] as the
//! `diagnostic_msgs/msg/DiagnosticArray` it publishes on `/reconstruct/status`,
//! a failure as an ERROR status, and the model folder as the
//! `std_msgs/msg/String` it announces on `/reconstruct/model`.

use std::path::Path;

use swarm_msgs::builtin_interfaces::Time;
use swarm_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use swarm_msgs::std_msgs::{Header, StringMsg};
use swarm_msgs::topics::RECONSTRUCT_NODE;
use swarm_reconstruction::{Phase, Progress};

/// The status's name: `swarmtwin_reconstruct: <scenario> (<algo>)`.
pub fn status_name(scenario: &str, algo: &str) -> String {
    format!("{RECONSTRUCT_NODE}: {scenario} ({algo})")
}

/// What a status line says about `p`: the phase and, while training, how far.
pub fn summary(p: &Progress) -> String {
    match p.phase {
        Phase::Loading => "loading the demonstrations".into(),
        Phase::WarmStart => "warm start: behaviour cloning the generator".into(),
        Phase::Training if p.budget == 0 => "training: behaviour cloning".into(),
        Phase::Training => format!("training: {}/{} learner episodes", p.episodes, p.budget),
        Phase::Done => match &p.model {
            Some(model) => format!("done: model in {}", model.display()),
            None => "done".into(),
        },
    }
}

/// `v` with `decimals`, or `nan` while unknown (as `/compare/metrics` writes it).
fn number(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "nan".into(), |v| format!("{v:.decimals$}"))
}

/// The key-values of `p`, its phase written as `phase`.
fn values(p: &Progress, phase: &str) -> Vec<KeyValue> {
    let kv = |key: &str, value: String| KeyValue {
        key: key.into(),
        value,
    };
    let mut values = vec![
        kv("phase", phase.into()),
        kv("iteration", p.iteration.to_string()),
        kv("learner_episodes", p.episodes.to_string()),
        kv("budget_episodes", p.budget.to_string()),
        kv("discriminator_accuracy", number(p.disc_accuracy, 4)),
        kv("discriminator_reward", number(p.disc_reward, 5)),
        kv("behaviour_distance", number(p.distance, 5)),
    ];
    if let Some(r) = p.true_return {
        values.push(kv("true_return", format!("{r:.4}")));
    }
    values.push(kv("elapsed_s", format!("{:.1}", p.elapsed_s)));
    if let Some(model) = &p.model {
        values.push(kv("model", model.display().to_string()));
    }
    values
}

/// One status at `level` saying `message`, stamped `stamp_ns`.
fn array(p: &Progress, level: u8, message: String, phase: &str, stamp_ns: u64) -> DiagnosticArray {
    DiagnosticArray {
        header: Header {
            stamp: Time::from_nanos(stamp_ns),
            frame_id: String::new(),
        },
        status: vec![DiagnosticStatus {
            level,
            name: status_name(&p.scenario, p.algo),
            message,
            hardware_id: RECONSTRUCT_NODE.into(),
            values: values(p, phase),
        }],
    }
}

/// `/reconstruct/status` for `p` (level OK), stamped `stamp_ns`.
pub fn status(p: &Progress, stamp_ns: u64) -> DiagnosticArray {
    array(
        p,
        DiagnosticStatus::OK,
        summary(p),
        p.phase.name(),
        stamp_ns,
    )
}

/// `/reconstruct/status` for a run that failed with `error` after `last`
/// (level ERROR, phase `failed`, the error as the message).
pub fn failure(last: &Progress, error: &str, stamp_ns: u64) -> DiagnosticArray {
    array(
        last,
        DiagnosticStatus::ERROR,
        error.into(),
        "failed",
        stamp_ns,
    )
}

/// `/reconstruct/model`: the model folder's path.
pub fn model_message(model: &Path) -> StringMsg {
    StringMsg {
        data: model.display().to_string(),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use std::path::PathBuf;

    fn value<'a>(a: &'a DiagnosticArray, key: &str) -> Option<&'a str> {
        a.status[0]
            .values
            .iter()
            .find(|kv| kv.key == key)
            .map(|kv| kv.value.as_str())
    }

    fn training() -> Progress {
        Progress {
            phase: Phase::Training,
            iteration: 3,
            episodes: 1200,
            budget: 3000,
            true_return: Some(-2.5),
            disc_accuracy: Some(0.8125),
            disc_reward: Some(0.4),
            distance: None,
            elapsed_s: 12.34,
            ..Progress::start("aggregation", "ma-gail")
        }
    }

    #[test]
    fn training_reads_as_episodes_of_the_budget() {
        let a = status(&training(), 42);
        assert_eq!(a.status.len(), 1);
        let s = &a.status[0];
        assert_eq!(s.level, DiagnosticStatus::OK);
        assert_eq!(s.name, "swarmtwin_reconstruct: aggregation (ma-gail)");
        assert_eq!(s.message, "training: 1200/3000 learner episodes");
        assert_eq!(a.header.stamp.as_nanos(), 42);
        assert_eq!(value(&a, "phase"), Some("training"));
        assert_eq!(value(&a, "iteration"), Some("3"));
        assert_eq!(value(&a, "learner_episodes"), Some("1200"));
        assert_eq!(value(&a, "budget_episodes"), Some("3000"));
        assert_eq!(value(&a, "discriminator_accuracy"), Some("0.8125"));
        assert_eq!(value(&a, "behaviour_distance"), Some("nan"));
        assert_eq!(value(&a, "true_return"), Some("-2.5000"));
        assert_eq!(value(&a, "elapsed_s"), Some("12.3"));
        assert_eq!(value(&a, "model"), None);
    }

    #[test]
    fn an_unknown_reward_leaves_the_true_return_out() {
        let p = Progress {
            true_return: None,
            budget: 0,
            ..training()
        };
        let a = status(&p, 0);
        assert_eq!(value(&a, "true_return"), None);
        assert_eq!(a.status[0].message, "training: behaviour cloning");
    }

    #[test]
    fn done_names_the_model_folder() {
        let model = PathBuf::from("/tmp/models/aggregation");
        let p = Progress {
            phase: Phase::Done,
            distance: Some(0.0123),
            model: Some(model.clone()),
            ..training()
        };
        let a = status(&p, 0);
        assert_eq!(value(&a, "phase"), Some("done"));
        assert_eq!(value(&a, "model"), Some("/tmp/models/aggregation"));
        assert_eq!(value(&a, "behaviour_distance"), Some("0.01230"));
        assert!(a.status[0].message.ends_with("/tmp/models/aggregation"));
        assert_eq!(model_message(&model).data, "/tmp/models/aggregation");
    }

    #[test]
    fn a_failure_is_an_error_with_its_message() {
        let a = failure(&training(), "interrupted after 1200 of 3000", 7);
        let s = &a.status[0];
        assert_eq!(s.level, DiagnosticStatus::ERROR);
        assert_eq!(s.message, "interrupted after 1200 of 3000");
        assert_eq!(value(&a, "phase"), Some("failed"));
        assert_eq!(value(&a, "learner_episodes"), Some("1200"));
    }

    #[test]
    fn every_phase_has_a_message() {
        for phase in [
            Phase::Loading,
            Phase::WarmStart,
            Phase::Training,
            Phase::Done,
        ] {
            let p = Progress {
                phase,
                ..training()
            };
            assert!(!summary(&p).is_empty());
            assert_eq!(value(&status(&p, 0), "phase"), Some(phase.name()));
        }
    }
}
