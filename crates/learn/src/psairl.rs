//! PS-AIRL, the paper's second baseline: adversarial inverse RL with parameter
//! sharing, as the paper cites it from Yu et al. 2021 (`yu_swarm_2021`), with the
//! discriminator of Fu, Luo and Levine 2018, "Learning Robust Rewards with
//! Adversarial Inverse Reinforcement Learning":
//!
//! `f(s, s') = g(s) + gamma h(s') - h(s)`, `D = exp f / (exp f + pi(a|s))`, one
//! discriminator shared by all agents, on the raw observation (not the cohesion
//! features). The learner's reward is `log D - log(1 - D) = f - log pi(a|s)`.
//! The generator is PS-MAPPO; the schedule is MA-GAIL's, so the two compare on the
//! same budget.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::Tensor;
use serde::{Deserialize, Serialize};
use swarm_sim::tracks::walk_track;
use swarm_sim::{Rng, Scenario, Track, VecEnv};

use crate::LearnError;
use crate::backend::{inference_device, training_device};
use crate::distance::{Snapshot, SnapshotSelector};
use crate::magail::{
    Imitator, IterationStats, MagailConfig, classified, discriminator_loss, generator_and_selector,
    mean, update_and_select,
};
use crate::mappo::Mappo;
use crate::nets::Mlp;
use crate::tensors::{matrix, values, vector};

/// The AIRL discriminator: reward term `g` and shaping term `h`, both on the
/// observation.
#[derive(Module, Debug)]
pub struct AirlNet {
    g: Mlp,
    h: Mlp,
}

impl AirlNet {
    /// `f(s, s') = g(s) + gamma h(s') - h(s)` for `[rows, obs]` inputs.
    pub fn f(&self, s: Tensor<2>, s_next: Tensor<2>, gamma: f32) -> Tensor<1> {
        let g: Tensor<1> = self.g.forward(s.clone()).squeeze_dim::<1>(1);
        let h: Tensor<1> = self.h.forward(s).squeeze_dim::<1>(1);
        let h_next: Tensor<1> = self.h.forward(s_next).squeeze_dim::<1>(1);
        g + h_next.mul_scalar(gamma) - h
    }
}

/// PS-AIRL settings: MA-GAIL's (schedule, discriminator size, generator), whose
/// demonstration-sharing switches do not apply.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PsAirlConfig {
    /// Schedule, discriminator size and learning rate, generator.
    pub base: MagailConfig,
}

/// Expert transitions `(o, o')` of every agent from demonstrations, flattened.
pub fn expert_transitions(
    scenario: &Scenario,
    demos: &[Track],
) -> Result<(Vec<f32>, Vec<f32>), LearnError> {
    let od = scenario.obs_dim();
    let mut env = VecEnv::new(scenario, 1);
    let (mut s, mut s_next) = (Vec::new(), Vec::new());
    for (d, cells) in demos.iter().enumerate() {
        let mut prev: Option<Vec<f32>> = None;
        walk_track(&mut env, cells, |_, env| {
            let obs = env.observations().to_vec();
            if let Some(p) = &prev {
                for agent in 0..scenario.n_agents() {
                    s.extend_from_slice(&p[agent * od..(agent + 1) * od]);
                    s_next.extend_from_slice(&obs[agent * od..(agent + 1) * od]);
                }
            }
            prev = Some(obs);
        })
        .map_err(|(t, e)| LearnError::Shape(format!("demonstration {d}, step {t}: {e}")))?;
    }
    Ok((s, s_next))
}

/// The PS-AIRL trainer.
pub struct PsAirl {
    config: PsAirlConfig,
    generator: Mappo,
    net: AirlNet,
    optim: ModuleOptimizer,
    expert: (Vec<f32>, Vec<f32>),
    obs_dim: usize,
    rng: Rng,
    selector: SnapshotSelector,
}

/// The rollout's transitions `(o_t, o_{t+1}, log pi(a_t|o_t))`, step-major; the
/// last step's next observation is its own (the episode ends).
fn learner_transitions(r: &crate::mappo::Rollout, od: usize) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let lanes = r.lanes;
    let mut next = Vec::with_capacity(r.obs.len());
    for t in 0..r.steps {
        let src = if t + 1 < r.steps { t + 1 } else { t };
        next.extend_from_slice(&r.obs[src * lanes * od..(src + 1) * lanes * od]);
    }
    (r.obs.clone(), next, r.log_probs.clone())
}

impl PsAirl {
    /// A trainer for `scenario` imitating `demos`.
    pub fn new(
        scenario: &Scenario,
        demos: &[Track],
        config: PsAirlConfig,
        seed: u64,
    ) -> Result<Self, LearnError> {
        if demos.is_empty() {
            return Err(LearnError::Shape(
                "PS-AIRL needs at least one demonstration".into(),
            ));
        }
        let od = scenario.obs_dim();
        let h = config.base.disc_hidden;
        let device = training_device();
        let mut rng = Rng::stream(seed, u64::MAX - 2);
        let net = AirlNet {
            g: Mlp::new(&[od, h, h, 1], 1.0, &mut rng, &device),
            h: Mlp::new(&[od, h, h, 1], 1.0, &mut rng, &device),
        };
        let (generator, selector) = generator_and_selector(scenario, demos, &config.base, seed)?;
        Ok(Self {
            selector,
            generator,
            net,
            optim: AdamConfig::new().init(),
            expert: expert_transitions(scenario, demos)?,
            obs_dim: od,
            rng,
            config,
        })
    }

    /// The generator.
    pub fn generator(&self) -> &Mappo {
        &self.generator
    }

    /// Whether the budget is spent.
    pub fn done(&self) -> bool {
        self.generator.episodes() >= self.config.base.episodes
    }

    fn gamma(&self) -> f32 {
        self.config.base.mappo.gamma as f32
    }

    /// Rewards `f - log pi` for the last rollout.
    pub fn rewards(&self) -> Result<Vec<f32>, LearnError> {
        let r = self.generator.rollout();
        let od = self.obs_dim;
        let (s, s_next, logp) = learner_transitions(r, od);
        let rows = logp.len();
        let device = inference_device();
        let net = self.net.valid();
        let f = values(net.f(
            matrix(s, rows, od, &device),
            matrix(s_next, rows, od, &device),
            self.gamma(),
        ))?;
        Ok(f.iter().zip(&logp).map(|(f, lp)| f - lp).collect())
    }

    fn train_discriminator(
        &mut self,
        learner: &(Vec<f32>, Vec<f32>, Vec<f32>),
    ) -> Result<f64, LearnError> {
        let device = training_device();
        let od = self.obs_dim;
        let half = (self.config.base.disc_batch / 2).max(1);
        let (ne, nl) = (self.expert.0.len() / od, learner.2.len());
        if ne == 0 || nl == 0 {
            return Ok(f64::NAN);
        }
        let steps = self.config.base.disc_steps;
        let mut accuracy = f64::NAN;
        let policy = self.generator.policy();
        let inference = inference_device();
        for step in 0..steps {
            let (mut es, mut en, mut ls, mut ln, mut llp) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for _ in 0..half {
                let i = self.rng.below(ne as u32) as usize;
                es.extend_from_slice(&self.expert.0[i * od..(i + 1) * od]);
                en.extend_from_slice(&self.expert.1[i * od..(i + 1) * od]);
                let j = self.rng.below(nl as u32) as usize;
                ls.extend_from_slice(&learner.0[j * od..(j + 1) * od]);
                ln.extend_from_slice(&learner.1[j * od..(j + 1) * od]);
                llp.push(learner.2[j]);
            }
            // log pi(a|s) of the expert's transition under the current policy: the
            // action is the one that moves o to o' (own position is o[0..2]).
            let logits = values(policy.forward(matrix(es.clone(), half, od, &inference)))?;
            let elp: Vec<f32> = (0..half)
                .map(|k| {
                    let o = &es[k * od..k * od + 2];
                    let o2 = &en[k * od..k * od + 2];
                    let action = action_between(o, o2);
                    log_prob(
                        &logits[k * swarm_sim::N_ACTIONS..(k + 1) * swarm_sim::N_ACTIONS],
                        action,
                    )
                })
                .collect();
            let fe = self.net.f(
                matrix(es, half, od, &device),
                matrix(en, half, od, &device),
                self.gamma(),
            );
            let fl = self.net.f(
                matrix(ls, half, od, &device),
                matrix(ln, half, od, &device),
                self.gamma(),
            );
            // logit(D) = f - log pi: expert labelled 1, learner 0.
            let le = fe - vector(elp, &device);
            let ll = fl - vector(llp, &device);
            if step + 1 == steps {
                let (right, total) = classified(&values(le.clone())?, &values(ll.clone())?);
                accuracy = right as f64 / total as f64;
            }
            let loss = discriminator_loss(le, ll);
            let grads = GradientsParams::from_grads(loss.backward(), &self.net);
            self.net = self
                .optim
                .step(self.config.base.disc_lr, self.net.clone(), grads);
        }
        Ok(accuracy)
    }

    /// One iteration: roll out, train the discriminator on schedule, update.
    pub fn iterate(&mut self) -> Result<IterationStats, LearnError> {
        let before = self.generator.episodes();
        let r = self.generator.collect()?;
        let true_return = mean(&r.episode_returns);
        let learner = learner_transitions(r, self.obs_dim);
        let after = self.generator.episodes();
        let disc_accuracy = if self.config.base.disc_update_due(before, after) {
            Some(self.train_discriminator(&learner)?)
        } else {
            None
        };
        let rewards = self.rewards()?;
        update_and_select(
            &mut self.generator,
            &mut self.selector,
            &rewards,
            self.config.base.episodes,
            true_return,
            disc_accuracy,
        )
    }
}

impl Imitator for PsAirl {
    fn iterate(&mut self) -> Result<IterationStats, LearnError> {
        PsAirl::iterate(self)
    }
    fn done(&self) -> bool {
        PsAirl::done(self)
    }
    fn generator(&self) -> &Mappo {
        &self.generator
    }
    fn best(&self) -> Option<&Snapshot> {
        self.selector.best()
    }
}

/// The action that moves own position `o` (normalised x, y) to `o2`; stop when
/// they are equal or no single move explains the change.
fn action_between(o: &[f32], o2: &[f32]) -> u8 {
    let (dx, dy) = (o2[0] - o[0], o2[1] - o[1]);
    if dx.abs() < 1e-6 && dy.abs() < 1e-6 {
        0
    } else if dx > 1e-6 && dy.abs() < 1e-6 {
        1
    } else if dx < -1e-6 && dy.abs() < 1e-6 {
        2
    } else if dy > 1e-6 && dx.abs() < 1e-6 {
        3
    } else if dy < -1e-6 && dx.abs() < 1e-6 {
        4
    } else {
        0
    }
}

fn log_prob(logits: &[f32], action: u8) -> f32 {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let total: f32 = logits.iter().map(|l| (l - max).exp()).sum();
    logits
        .get(usize::from(action))
        .map_or(f32::NEG_INFINITY, |l| l - max - total.ln())
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_sim::Cell;

    #[test]
    fn actions_between_observations() {
        let n = 1.0 / 9.0;
        assert_eq!(action_between(&[0.0, 0.0], &[n, 0.0]), 1);
        assert_eq!(action_between(&[n, 0.0], &[0.0, 0.0]), 2);
        assert_eq!(action_between(&[0.0, 0.0], &[0.0, n]), 3);
        assert_eq!(action_between(&[0.0, n], &[0.0, 0.0]), 4);
        assert_eq!(action_between(&[0.5, 0.5], &[0.5, 0.5]), 0);
        let lp = log_prob(&[0.0, 0.0, 0.0, 0.0, 0.0], 3);
        assert!((lp - (0.2f32).ln()).abs() < 1e-6);
    }

    #[test]
    fn expert_transitions_pair_each_step_with_the_next() {
        let scenario = Scenario::resolve("homing").unwrap();
        let demo = vec![
            vec![Cell::new(0, 0), Cell::new(5, 5), Cell::new(9, 9)],
            vec![Cell::new(1, 0), Cell::new(5, 5), Cell::new(9, 8)],
        ];
        let (s, s2) = expert_transitions(&scenario, &[demo]).unwrap();
        let od = scenario.obs_dim();
        assert_eq!(s.len(), 3 * od);
        assert_eq!(&s[..2], &[0.0, 0.0]);
        assert!((s2[0] - 1.0 / 9.0).abs() < 1e-6);
    }
}
