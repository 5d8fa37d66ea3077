//! The command line's flags as the typed settings of the libraries that run the
//! commands. Nothing here decides anything: each field maps one to one.

use swarm_ingest::PoseSource;
use swarm_lab::{bag_check, bag_export, bags_cmd, eval, experiment, scenario_cmd, sim, train};
use swarm_models::Controller;
use swarm_reconstruction as reconstruct;
use swarm_reconstruction::{Algo as LabAlgo, Preset as LabPreset};

use crate::args::{
    Algo, BagCheckArgs, BagExportArgs, BagInfoArgs, BagRecoverArgs, DemosArgs, EvalArgs,
    ExperimentArgs, GoalsOut, InitArg, ObserveArgs, PoseSourceArgs, Preset, ReconstructArgs,
    ReplayArgs, ScenarioFromBagArgs, SimArgs, SwarmArgs, TrainExpertArgs, TwinArgs, ZooArgs,
};

impl From<PoseSourceArgs> for PoseSource {
    fn from(a: PoseSourceArgs) -> Self {
        PoseSource::from_flags(a.topics, a.tf, a.odom)
    }
}

impl From<InitArg> for eval::InitFrom {
    fn from(i: InitArg) -> Self {
        match i {
            InitArg::Random => eval::InitFrom::Random,
            InitArg::Dataset => eval::InitFrom::Dataset,
        }
    }
}

impl From<Algo> for LabAlgo {
    fn from(a: Algo) -> Self {
        match a {
            Algo::MaGail => LabAlgo::MaGail,
            Algo::Bc => LabAlgo::Bc,
            Algo::PsAirl => LabAlgo::PsAirl,
        }
    }
}

impl From<Preset> for LabPreset {
    fn from(p: Preset) -> Self {
        match p {
            Preset::Swarmtwin => LabPreset::Swarmtwin,
            Preset::Paper => LabPreset::Paper,
        }
    }
}

impl From<GoalsOut> for swarm_replay::GoalMode {
    fn from(g: GoalsOut) -> Self {
        match g {
            GoalsOut::PerDrone => swarm_replay::GoalMode::PerDrone,
            GoalsOut::Swarm => swarm_replay::GoalMode::Swarm,
        }
    }
}

impl From<SimArgs> for sim::Settings {
    fn from(a: SimArgs) -> Self {
        Self {
            scenario: a.scenario,
            policy: Controller::parse(&a.policy),
            episodes: a.episodes,
            seed: a.seed,
            epsilon: a.epsilon,
            json: a.json,
        }
    }
}

impl From<SwarmArgs> for swarm_blackbox::Settings {
    fn from(a: SwarmArgs) -> Self {
        Self {
            scenario: a.scenario,
            controller: Controller::parse(&a.controller),
            episodes: a.episodes,
            time_scale: a.time_scale,
            epsilon: a.epsilon,
            seed: a.seed,
            duration_s: a.duration_s,
            delay_s: a.delay_s,
            quiet: a.quiet,
        }
    }
}

impl From<ObserveArgs> for swarm_observer::Settings {
    fn from(a: ObserveArgs) -> Self {
        Self {
            out: a.out,
            topics: a.topics,
            duration_s: a.duration_s,
            until_idle_s: a.until_idle_s,
            max_bag_size_mb: a.max_bag_size_mb,
            max_bag_duration_s: a.max_bag_duration_s,
            status_every_s: a.status_every_s,
            quiet: a.quiet,
            json: a.json,
        }
    }
}

impl From<TwinArgs> for swarm_twin::Settings {
    fn from(a: TwinArgs) -> Self {
        Self {
            scenario: a.scenario,
            namespace: a.namespace,
            time_scale: a.time_scale,
            watchdog_s: a.watchdog_s,
            commander: a.commander,
            seed: a.seed,
            duration_s: a.duration_s,
            quiet: a.quiet,
        }
    }
}

impl From<ReplayArgs> for swarm_replay::Settings {
    fn from(a: ReplayArgs) -> Self {
        Self {
            model: a.model.unwrap_or_default(),
            model_topic: a.model_topic,
            bag: a.bag,
            live: a.live,
            source: a.source.into(),
            scenario: a.scenario,
            namespace: a.namespace,
            episodes: a.episodes,
            time_scale: a.time_scale,
            out: a.out,
            seed: a.seed,
            goals: a.goals.into(),
            quiet: a.quiet,
            json: a.json,
        }
    }
}

impl From<BagInfoArgs> for bags_cmd::InfoSettings {
    fn from(a: BagInfoArgs) -> Self {
        Self {
            bag: a.bag,
            json: a.json,
        }
    }
}

impl From<BagCheckArgs> for bag_check::CheckSettings {
    fn from(a: BagCheckArgs) -> Self {
        Self {
            bag: a.bag,
            scenario: a.scenario,
            source: a.source.into(),
            json: a.json,
        }
    }
}

impl From<BagExportArgs> for bag_export::ExportSettings {
    fn from(a: BagExportArgs) -> Self {
        Self {
            bag: a.bag,
            scenario: a.scenario,
            source: a.source.into(),
            out: a.out,
        }
    }
}

impl From<ScenarioFromBagArgs> for scenario_cmd::FromBagSettings {
    fn from(a: ScenarioFromBagArgs) -> Self {
        Self {
            bag: a.bag,
            source: a.source.into(),
            out: a.out,
            name: a.name,
            grid: a.grid,
        }
    }
}

impl From<BagRecoverArgs> for bags_cmd::RecoverSettings {
    fn from(a: BagRecoverArgs) -> Self {
        Self {
            bag: a.bag,
            out: a.out,
            json: a.json,
        }
    }
}

impl From<DemosArgs> for bags_cmd::DemosSettings {
    fn from(a: DemosArgs) -> Self {
        Self {
            scenario: a.scenario,
            policy: Controller::parse(&a.policy),
            count: a.count,
            epsilon: a.epsilon,
            seed: a.seed,
            out: a.out,
            max_bag_size: a.max_bag_size,
            json: a.json,
        }
    }
}

impl From<ReconstructArgs> for reconstruct::Settings {
    fn from(a: ReconstructArgs) -> Self {
        Self {
            bags: a.bags,
            scenario: a.scenario,
            algo: a.algo.into(),
            demos: a.demos,
            episodes: a.episodes,
            seed: a.seed,
            out: a.out,
            resume: a.resume,
            checkpoint_every_s: a.checkpoint_every_s,
            preset: a.preset.into(),
            config: a.config,
            source: a.source.into(),
            memory: dedup(a.memory),
            interrupt: Some(crate::interrupt::checkpoint_on_interrupt),
            progress: None,
            json: a.json,
        }
    }
}

/// `cues` with each listed once, in the order first given.
fn dedup(cues: Vec<swarm_sim::MemoryCue>) -> Vec<swarm_sim::MemoryCue> {
    let mut out = Vec::with_capacity(cues.len());
    for c in cues {
        if !out.contains(&c) {
            out.push(c);
        }
    }
    out
}

impl From<ReconstructArgs> for swarm_reconstruct::Settings {
    fn from(a: ReconstructArgs) -> Self {
        Self {
            linger_s: a.linger,
            lab: a.into(),
        }
    }
}

impl From<TrainExpertArgs> for train::Settings {
    fn from(a: TrainExpertArgs) -> Self {
        Self {
            scenario: a.scenario,
            episodes: a.episodes,
            seed: a.seed,
            out: a.out,
            resume: a.resume,
            config: a.config,
            patience: a.patience,
            min_episodes: a.min_episodes,
            checkpoint_every_s: a.checkpoint_every_s,
            json: a.json,
        }
    }
}

impl From<EvalArgs> for eval::Settings {
    fn from(a: EvalArgs) -> Self {
        Self {
            model: a.model,
            scenario: a.scenario,
            episodes: a.episodes,
            init: a.init.into(),
            bag: a.bag,
            source: a.source.into(),
            seed: a.seed,
            expert: a.expert,
            json: a.json,
        }
    }
}

impl From<ExperimentArgs> for experiment::Settings {
    fn from(a: ExperimentArgs) -> Self {
        Self {
            out: a.out,
            scenarios: a.scenarios,
            quick: a.quick,
            seeds: a.seeds,
            controllers: None,
        }
    }
}

impl From<ZooArgs> for experiment::Settings {
    fn from(a: ZooArgs) -> Self {
        Self {
            controllers: a.controllers,
            ..a.experiment.into()
        }
    }
}
