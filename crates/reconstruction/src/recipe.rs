//! What a reconstruction trains: the algorithm, the preset its settings start
//! from, and the [`Recipe`] the command-line flags describe.

use std::path::Path;

use anyhow::bail;
use swarm_learn::bc::BcConfig;
use swarm_learn::magail::MagailConfig;

/// Reconstruction algorithms. With the `clap` feature, a command line's
/// `--algo` value: each variant's doc comment is its help.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Algo {
    /// MA-GAIL with demonstration sharing on cohesion features (the paper's method).
    #[cfg_attr(feature = "clap", value(name = "ma-gail"))]
    MaGail,
    /// Behaviour cloning: one MLP per agent on inferred actions (a baseline).
    Bc,
    /// PS-AIRL: one shared AIRL discriminator on raw observations (a baseline).
    #[cfg_attr(feature = "clap", value(name = "ps-airl"))]
    PsAirl,
    /// Holds out a fifth of the demonstrations, trains BC and MA-GAIL on the
    /// rest, each memoryless and with memory cues, and keeps the one whose
    /// swarm's behaviour score on the held-out fifth is best.
    Auto,
}

impl Algo {
    /// The name on the command line and in model cards.
    pub fn name(self) -> &'static str {
        match self {
            Self::MaGail => "ma-gail",
            Self::Bc => "bc",
            Self::PsAirl => "ps-airl",
            Self::Auto => "auto",
        }
    }
}

/// Settings the adversarial learners start from (with the `clap` feature, a
/// command line's `--preset` value).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Preset {
    /// Pairs of feature vectors, a remembering discriminator at lr 1e-3, the
    /// snapshot that flies closest to the demonstrations (docs/decisions.md).
    Swarmtwin,
    /// The paper's: single feature vectors, lr 1e-5, the final policy.
    Paper,
}

impl Preset {
    /// The MA-GAIL (and PS-AIRL) settings of the preset.
    pub fn config(self) -> MagailConfig {
        match self {
            Self::Swarmtwin => MagailConfig::default(),
            Self::Paper => MagailConfig::paper(),
        }
    }
}

/// `reconstruct --episodes` when not given (the paper's budget).
pub const DEFAULT_EPISODES: u64 = 10_000;

/// Everything that says how to train, apart from the data.
#[derive(Debug, Clone)]
pub struct Recipe {
    /// Algorithm.
    pub algo: Algo,
    /// MA-GAIL / PS-AIRL settings (the episode budget included).
    pub imitation: MagailConfig,
    /// BC settings.
    pub bc: BcConfig,
    /// Seed.
    pub seed: u64,
}

impl Recipe {
    /// The recipe `--algo`, `--preset`, `--config` and `--episodes` describe.
    pub fn from_args(
        algo: Algo,
        preset: Preset,
        config: Option<&Path>,
        episodes: u64,
        seed: u64,
    ) -> anyhow::Result<Self> {
        let base = preset.config();
        let (mut imitation, bc) = match algo {
            Algo::Bc => (
                base,
                swarm_models::model_io::load_toml_over(BcConfig::default(), config)?,
            ),
            _ => (
                swarm_models::model_io::load_toml_over(base, config)?,
                BcConfig::default(),
            ),
        };
        imitation.episodes = episodes;
        if algo == Algo::Bc && (episodes != DEFAULT_EPISODES || preset != Preset::Swarmtwin) {
            // BC never flies while it learns: say so rather than ignore the flags.
            log::info!(
                "--algo bc learns from the demonstrations alone; --episodes and --preset apply to ma-gail and ps-airl and are ignored (BC's own settings come from --config)"
            );
        }
        let checked = match algo {
            Algo::Bc => bc.validate(),
            _ => imitation.validate(),
        };
        if let Err(e) = checked {
            match config {
                Some(path) => bail!("{}: {e}", path.display()),
                None => bail!("{e}"),
            }
        }
        Ok(Self {
            algo,
            imitation,
            bc,
            seed,
        })
    }
}
