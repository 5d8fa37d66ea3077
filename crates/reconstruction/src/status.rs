//! How a reconstruction reports as it goes, for a caller that watches it (the
//! ROS node `swarmtwin_reconstruct`): a [`Progress`] per phase and per training
//! iteration, sent on the channel of [`super::Settings::progress`]. The
//! terminal's progress bar is separate and unchanged.

use std::path::{Path, PathBuf};
use std::sync::mpsc::Sender;
use std::time::Instant;

use swarm_learn::magail::IterationStats;

use super::trained::Trained;

/// Where a reconstruction is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Reading the bags (or a checkpoint) and ingesting the demonstrations.
    Loading,
    /// Behaviour cloning the generator before adversarial training (MA-GAIL,
    /// PS-AIRL when their settings ask for it).
    WarmStart,
    /// Training: adversarial iterations, or BC's epochs.
    Training,
    /// The model folder is written.
    Done,
}

impl Phase {
    /// The phase as one word (`loading`, `warm_start`, `training`, `done`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Loading => "loading",
            Self::WarmStart => "warm_start",
            Self::Training => "training",
            Self::Done => "done",
        }
    }
}

/// A reconstruction's state, sent when a phase starts, after every training
/// iteration and when the model is written.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// The phase.
    pub phase: Phase,
    /// The scenario's name.
    pub scenario: String,
    /// The algorithm's name (`ma-gail`, `bc`, `ps-airl`).
    pub algo: &'static str,
    /// Training iterations so far (a resumed run counts those before it; 0 for BC).
    pub iteration: u64,
    /// Learner episodes so far (0 for BC, which never flies while it learns).
    pub episodes: u64,
    /// The learner-episode budget (0 for BC).
    pub budget: u64,
    /// Mean true return of the latest rollout; none for BC and where the
    /// scenario's reward gives no finite value.
    pub true_return: Option<f64>,
    /// The latest measured discriminator accuracy.
    pub disc_accuracy: Option<f64>,
    /// The latest mean discriminator reward per agent-step.
    pub disc_reward: Option<f64>,
    /// The latest behaviour distance to the demonstrations (the smaller of the
    /// greedy and sampled swarms'), once a snapshot was scored.
    pub distance: Option<f64>,
    /// Wall seconds since this run of the command started.
    pub elapsed_s: f64,
    /// The model folder, as an absolute path, when done.
    pub model: Option<PathBuf>,
}

impl Progress {
    /// A run of `algo` in `scenario` that has just started (nothing known yet).
    pub fn start(scenario: &str, algo: &'static str) -> Self {
        Self {
            phase: Phase::Loading,
            scenario: scenario.into(),
            algo,
            iteration: 0,
            episodes: 0,
            budget: 0,
            true_return: None,
            disc_accuracy: None,
            disc_reward: None,
            distance: None,
            elapsed_s: 0.0,
            model: None,
        }
    }
}

/// `v` when it is a number.
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// How a run reports: the progress bar (hidden when `quiet`) and, when the
/// caller asked for it, a [`Progress`] on its channel.
pub(super) struct Reporter {
    /// No progress bar.
    pub(super) quiet: bool,
    tx: Option<Sender<Progress>>,
    start: Instant,
    state: Progress,
}

impl Reporter {
    /// A reporter for `algo` in `scenario`, from now on.
    pub(super) fn new(
        quiet: bool,
        tx: Option<Sender<Progress>>,
        scenario: &str,
        algo: &'static str,
    ) -> Self {
        Self {
            quiet,
            tx,
            start: Instant::now(),
            state: Progress::start(scenario, algo),
        }
    }

    /// Sends the state as it is now (a caller that stopped listening is no
    /// reason to stop training).
    fn send(&mut self) {
        if let Some(tx) = &self.tx {
            self.state.elapsed_s = self.start.elapsed().as_secs_f64();
            if tx.send(self.state.clone()).is_err() {
                self.tx = None;
            }
        }
    }

    /// `phase` starts, with `episodes` of a `budget` done.
    pub(super) fn phase(&mut self, phase: Phase, episodes: u64, budget: u64) {
        self.state.phase = phase;
        self.state.episodes = episodes;
        self.state.budget = budget;
        self.send();
    }

    /// Training iteration `iteration` (counted from the run's first) ended with `s`.
    pub(super) fn iteration(&mut self, iteration: u64, s: &IterationStats) {
        let p = &mut self.state;
        p.phase = Phase::Training;
        p.iteration = iteration;
        p.episodes = s.episodes;
        p.true_return = finite(s.true_return);
        p.disc_reward = finite(s.disc_reward).or(p.disc_reward);
        p.disc_accuracy = finite(s.disc_accuracy).or(p.disc_accuracy);
        if let Some((greedy, sampled)) = s.selection {
            p.distance = finite(greedy.min(sampled)).or(p.distance);
        }
        self.send();
    }

    /// A policy was scored at behaviour distance `distance` (BC's, once).
    pub(super) fn scored(&mut self, distance: f64) {
        self.state.distance = finite(distance);
        self.send();
    }

    /// `trained` is written to the model folder `model`.
    pub(super) fn done(&mut self, trained: &Trained, model: &Path) {
        let p = &mut self.state;
        p.phase = Phase::Done;
        p.episodes = trained.episodes;
        p.true_return = finite(trained.final_true_return);
        p.distance = finite(trained.selected_distance);
        p.model = Some(std::fs::canonicalize(model).unwrap_or_else(|_| model.to_path_buf()));
        self.send();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_learn::mappo::UpdateStats;

    fn stats(episodes: u64, accuracy: f64, selection: Option<(f64, f64)>) -> IterationStats {
        IterationStats {
            episodes,
            true_return: 1.5,
            disc_reward: 0.25,
            disc_trained: accuracy.is_finite(),
            disc_accuracy: accuracy,
            update: UpdateStats::default(),
            selection,
        }
    }

    #[test]
    fn iterations_carry_the_latest_measurements_forward() {
        let (tx, rx) = std::sync::mpsc::channel();
        let mut r = Reporter::new(true, Some(tx), "aggregation", "ma-gail");
        r.phase(Phase::Training, 0, 64);
        r.iteration(1, &stats(32, 0.75, Some((0.4, 0.3))));
        r.iteration(2, &stats(64, f64::NAN, None));
        let got: Vec<Progress> = rx.try_iter().collect();
        assert_eq!(got.len(), 3);
        assert_eq!(got[0].phase, Phase::Training);
        assert_eq!(got[0].distance, None);
        let last = &got[2];
        assert_eq!((last.iteration, last.episodes, last.budget), (2, 64, 64));
        assert_eq!(last.disc_accuracy, Some(0.75));
        assert_eq!(last.distance, Some(0.3));
        assert_eq!(last.true_return, Some(1.5));
        assert!(got.windows(2).all(|w| w[0].elapsed_s <= w[1].elapsed_s));
    }

    #[test]
    fn a_reporter_without_a_channel_or_listener_sends_nothing_and_goes_on() {
        let mut silent = Reporter::new(true, None, "homing", "bc");
        silent.scored(0.5);
        let (tx, rx) = std::sync::mpsc::channel();
        drop(rx);
        let mut orphan = Reporter::new(true, Some(tx), "homing", "bc");
        orphan.phase(Phase::Training, 0, 0);
        assert!(orphan.tx.is_none());
    }
}
