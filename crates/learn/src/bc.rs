//! Behaviour cloning, the paper's first baseline: one MLP per agent (three layers
//! of 128 ReLU units) trained by cross-entropy on (observation, action) pairs,
//! the actions inferred from consecutive cells of the demonstrations (a
//! demonstration carries no actions; steps without a single-cell move are left
//! out).

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::log_softmax;
use serde::{Deserialize, Serialize};
use swarm_sim::tracks::walk_track;
use swarm_sim::{N_ACTIONS, Rng, Scenario, Track, VecEnv};

use crate::backend::training_device;
use crate::nets::Mlp;
use crate::tensors::{gather_rows, indices, matrix, scalar};
use crate::{LearnError, require_at_least_one, require_positive};

/// BC settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BcConfig {
    /// Hidden units per layer.
    pub hidden: usize,
    /// Hidden layers.
    pub layers: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Passes over the data.
    pub epochs: usize,
    /// Rows per mini-batch.
    pub batch: usize,
}

impl Default for BcConfig {
    fn default() -> Self {
        Self {
            hidden: 128,
            layers: 3,
            lr: 1e-3,
            epochs: 30,
            batch: 256,
        }
    }
}

impl BcConfig {
    /// Checks the settings; the error names the field.
    pub fn validate(&self) -> Result<(), LearnError> {
        require_positive("lr", self.lr)?;
        require_at_least_one(&[
            ("hidden", self.hidden),
            ("layers", self.layers),
            ("epochs", self.epochs),
            ("batch", self.batch),
        ])
    }
}

/// Observation rows and their inferred actions for agent `agent`.
pub fn pairs(
    scenario: &Scenario,
    demos: &[Track],
    agent: usize,
) -> Result<(Vec<f32>, Vec<u8>), LearnError> {
    let od = scenario.obs_dim();
    let mut env = VecEnv::new(scenario, 1);
    let (mut obs, mut actions) = (Vec::new(), Vec::new());
    for (d, cells) in demos.iter().enumerate() {
        walk_track(&mut env, cells, |t, env| {
            let next = cells.get(t + 1).and_then(|row| row.get(agent));
            if let Some(action) = cells[t]
                .get(agent)
                .zip(next)
                .and_then(|(a, b)| a.action_to(*b))
            {
                obs.extend_from_slice(&env.observations()[agent * od..(agent + 1) * od]);
                actions.push(action);
            }
        })
        .map_err(|(t, e)| LearnError::Shape(format!("demonstration {d}, step {t}: {e}")))?;
    }
    Ok((obs, actions))
}

/// Trains one network per agent; returns them with each one's mean loss per
/// epoch. `on_epoch(agent, epoch, mean_loss)` is called after every epoch.
pub fn train(
    scenario: &Scenario,
    demos: &[Track],
    config: &BcConfig,
    seed: u64,
    on_epoch: &mut dyn FnMut(usize, usize, f32),
) -> Result<Vec<(Mlp, Vec<f32>)>, LearnError> {
    let device = training_device();
    let od = scenario.obs_dim();
    let mut rng = Rng::stream(seed, 0xBC);
    let mut sizes = vec![od];
    sizes.extend(std::iter::repeat_n(config.hidden, config.layers.max(1)));
    sizes.push(N_ACTIONS);
    let mut out = Vec::new();
    for agent in 0..scenario.n_agents() {
        let (obs, actions) = pairs(scenario, demos, agent)?;
        if actions.is_empty() {
            return Err(LearnError::Shape(format!(
                "no usable (observation, action) pair for agent {agent}"
            )));
        }
        let net = Mlp::new(&sizes, 0.01, &mut rng, &device);
        let (net, curve) = fit(net, &obs, &actions, config, &mut rng, &mut |epoch, loss| {
            on_epoch(agent, epoch, loss)
        })?;
        out.push((net.valid(), curve));
    }
    Ok(out)
}

/// Fits `net` (on the training device) to `(obs, actions)` by cross-entropy with
/// `config`'s learning rate, epochs and batch; returns it with the mean loss per
/// epoch. The layer sizes of `config` are not used: `net` has its own.
pub fn fit(
    mut net: Mlp,
    obs: &[f32],
    actions: &[u8],
    config: &BcConfig,
    rng: &mut Rng,
    on_epoch: &mut dyn FnMut(usize, f32),
) -> Result<(Mlp, Vec<f32>), LearnError> {
    let device = training_device();
    let n = actions.len();
    if n == 0 || !obs.len().is_multiple_of(n) {
        return Err(LearnError::Shape(format!(
            "{} observation values for {n} actions",
            obs.len()
        )));
    }
    let od = obs.len() / n;
    let mut optim = AdamConfig::new().init();
    let mut order: Vec<usize> = (0..n).collect();
    let mut curve = Vec::with_capacity(config.epochs);
    for epoch in 0..config.epochs {
        for i in (1..n).rev() {
            order.swap(i, rng.below(i as u32 + 1) as usize);
        }
        let (mut sum, mut batches) = (0.0f32, 0usize);
        for rows in order.chunks(config.batch.max(1)) {
            let x = gather_rows(obs, od, rows);
            let a: Vec<u8> = rows.iter().map(|&r| actions[r]).collect();
            let logp = log_softmax(net.forward(matrix(x, rows.len(), od, &device)), 1);
            let loss = logp.gather(1, indices(&a, &device)).mean().neg();
            sum += scalar(loss.clone().reshape([1]))?;
            batches += 1;
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            net = optim.step(config.lr, net, grads);
        }
        let mean = sum / batches.max(1) as f32;
        on_epoch(epoch, mean);
        curve.push(mean);
    }
    Ok((net, curve))
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_sim::Cell;

    /// Actions are inferred from consecutive cells; jumps are left out.
    #[test]
    fn action_inference_from_cells() {
        let scenario = Scenario::resolve("homing").unwrap();
        let demo = vec![
            vec![Cell::new(0, 0), Cell::new(5, 5), Cell::new(9, 9)],
            vec![Cell::new(1, 0), Cell::new(5, 5), Cell::new(9, 8)],
            vec![Cell::new(1, 1), Cell::new(7, 5), Cell::new(9, 8)],
        ];
        let (obs, actions) = pairs(&scenario, std::slice::from_ref(&demo), 0).unwrap();
        assert_eq!(actions, [1, 3]); // right, then forward
        assert_eq!(obs.len(), 2 * scenario.obs_dim());
        let (_, actions) = pairs(&scenario, std::slice::from_ref(&demo), 1).unwrap();
        assert_eq!(actions, [0]); // stop; the jump of two cells is left out
        let (_, actions) = pairs(&scenario, &[demo], 2).unwrap();
        assert_eq!(actions, [4, 0]);
    }

    /// Cloning the scripted homing swarm from 100 demonstrations beats random.
    #[test]
    fn cloned_homing_beats_random() {
        use swarm_sim::{Init, RandomPolicy, run_episodes, scripted_for};
        let scenario = Scenario::resolve("homing").unwrap();
        let demos: Vec<_> = run_episodes(
            &scenario,
            &mut scripted_for(&scenario),
            100,
            1,
            &Init::Random,
            true,
        )
        .unwrap()
        .into_iter()
        .map(|e| e.cells.unwrap())
        .collect();
        let bc = cloned_mean_return(&scenario, &demos, 5, 100);
        let random = mean_return(
            run_episodes(&scenario, &mut RandomPolicy, 100, 4, &Init::Random, false).unwrap(),
        );
        assert!(bc > random + 50.0, "bc {bc} vs random {random}");
    }
    /// The mean true return of `episodes` episodes.
    fn mean_return(episodes: Vec<swarm_sim::Episode>) -> f64 {
        episodes
            .iter()
            .map(|e| f64::from(e.episode_return))
            .sum::<f64>()
            / episodes.len() as f64
    }

    /// BC trained `epochs` epochs on `demos` (seed 0), flown greedy for
    /// `episodes` episodes from random starts (seed 4): its mean true return.
    fn cloned_mean_return(
        scenario: &Scenario,
        demos: &[Track],
        epochs: usize,
        episodes: usize,
    ) -> f64 {
        use swarm_sim::{Init, run_episodes};
        let config = BcConfig {
            epochs,
            ..BcConfig::default()
        };
        let nets: Vec<Mlp> = train(scenario, demos, &config, 0, &mut |_, _, _| {})
            .unwrap()
            .into_iter()
            .map(|(n, _)| n)
            .collect();
        let mut policy = crate::eval::NeuralPolicy::of_actors(&nets, scenario.obs_dim(), false);
        let flown = run_episodes(scenario, &mut policy, episodes, 4, &Init::Random, false).unwrap();
        assert!(policy.error.is_none());
        mean_return(flown)
    }

    /// A swarm whose members remember where they have been (the zoo's
    /// `wanderer`) is cloned better by networks that see the `visited` cue
    /// than by networks that see the current state alone: with the same
    /// demonstrations and training, fewer revisits and collisions.
    #[test]
    fn the_visited_cue_clones_an_explorer_with_memory() {
        use swarm_sim::{Init, MemoryCue, run_episodes, zoo};
        let plain = Scenario::resolve("obstacle_avoidance").unwrap();
        let mut remembering = plain.clone();
        remembering.agents.memory = vec![MemoryCue::Visited];
        let mut wanderer = zoo::by_name("wanderer", &plain).unwrap();
        let demos: Vec<_> = run_episodes(&plain, wanderer.as_mut(), 200, 1, &Init::Random, true)
            .unwrap()
            .into_iter()
            .map(|e| e.cells.unwrap())
            .collect();
        let (without, with) = (
            cloned_mean_return(&plain, &demos, 10, 200),
            cloned_mean_return(&remembering, &demos, 10, 200),
        );
        assert!(
            with > without + MEMORY_MARGIN,
            "with the visited cue {with:.2}, without {without:.2}"
        );
    }

    /// What the `visited` cue must add to the cloned wanderer's mean return
    /// (measured: -18.1 without it, -5.5 with it; random -17.4, the wanderer
    /// itself -0.7).
    const MEMORY_MARGIN: f64 = 5.0;
}
