//! Generalised advantage estimation (Schulman et al. 2016, "High-Dimensional
//! Continuous Control Using Generalized Advantage Estimation", eq. 16) and MAPPO's
//! value normalisation (Yu et al. 2022, section 5 and appendix: running mean and
//! variance of the returns, debiased, as in their `ValueNorm`).

/// Advantages and returns for one rollout of `lanes` independent sequences
/// (environments x agents), stored step-major: `x[t * lanes + lane]`.
///
/// Every sequence ends with the episode at `steps` (fixed-length episodes end
/// there), so the value after the last step is zero. `values` are the critic's
/// (denormalised) estimates of each state. Returns `(advantages, returns)` with
/// `returns = advantages + values`.
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    lanes: usize,
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let steps = rewards.len() / lanes.max(1);
    debug_assert_eq!(values.len(), rewards.len());
    let mut advantages = vec![0.0; steps * lanes];
    let mut returns = vec![0.0; steps * lanes];
    for lane in 0..lanes {
        let mut next_adv = 0.0f32;
        let mut next_value = 0.0f32;
        for t in (0..steps).rev() {
            let i = t * lanes + lane;
            let delta = rewards[i] + gamma * next_value - values[i];
            next_adv = delta + gamma * lambda * next_adv;
            next_value = values[i];
            advantages[i] = next_adv;
            returns[i] = next_adv + values[i];
        }
    }
    (advantages, returns)
}

/// Normalises `x` in place to zero mean and unit standard deviation (with a small
/// epsilon), as MAPPO does to the advantages of each update.
pub fn standardise(x: &mut [f32]) {
    if x.is_empty() {
        return;
    }
    let n = x.len() as f64;
    let mean = x.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = x
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / n;
    let scale = 1.0 / (var.sqrt() + 1e-5);
    for v in x {
        *v = ((f64::from(*v) - mean) * scale) as f32;
    }
}

/// MAPPO's value normaliser: the critic learns normalised returns; its outputs are
/// denormalised before GAE. Running statistics with exponential decay `beta` and
/// a debiasing term, as in the MAPPO code.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ValueNorm {
    beta: f64,
    mean: f64,
    mean_sq: f64,
    debias: f64,
}

impl ValueNorm {
    /// A normaliser with decay `beta` (MAPPO: 0.99999).
    pub fn new(beta: f64) -> Self {
        Self {
            beta,
            mean: 0.0,
            mean_sq: 0.0,
            debias: 0.0,
        }
    }

    /// Folds a batch of returns into the running statistics.
    pub fn update(&mut self, returns: &[f32]) {
        if returns.is_empty() {
            return;
        }
        let n = returns.len() as f64;
        let mean = returns.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let mean_sq = returns.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>() / n;
        let w = self.beta;
        self.mean = w * self.mean + (1.0 - w) * mean;
        self.mean_sq = w * self.mean_sq + (1.0 - w) * mean_sq;
        self.debias = w * self.debias + (1.0 - w);
    }

    /// The debiased running mean and standard deviation.
    pub fn stats(&self) -> (f64, f64) {
        let d = self.debias.max(1e-5);
        let mean = self.mean / d;
        let var = (self.mean_sq / d - mean * mean).max(1e-2);
        (mean, var.sqrt())
    }

    /// `(x - mean) / std`, in place.
    pub fn normalise(&self, x: &mut [f32]) {
        let (mean, std) = self.stats();
        for v in x {
            *v = ((f64::from(*v) - mean) / std) as f32;
        }
    }

    /// `x * std + mean`, in place.
    pub fn denormalise(&self, x: &mut [f32]) {
        let (mean, std) = self.stats();
        for v in x {
            *v = (f64::from(*v) * std + mean) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three steps of one lane, by hand: gamma 0.9, lambda 0.8.
    #[test]
    fn gae_matches_a_hand_computation() {
        let rewards = [1.0, 0.0, 2.0];
        let values = [0.5, 1.0, 1.5];
        let (g, l) = (0.9f32, 0.8f32);
        // deltas: t2 = 2 + 0 - 1.5 = 0.5; t1 = 0 + 0.9*1.5 - 1 = 0.35;
        // t0 = 1 + 0.9*1.0 - 0.5 = 1.4
        let a2 = 0.5;
        let a1 = 0.35 + g * l * a2;
        let a0 = 1.4 + g * l * a1;
        let (adv, ret) = gae(&rewards, &values, 1, g, l);
        for (got, want) in adv.iter().zip([a0, a1, a2]) {
            assert!((got - want).abs() < 1e-6, "{adv:?}");
        }
        for i in 0..3 {
            assert!((ret[i] - (adv[i] + values[i])).abs() < 1e-6);
        }
    }

    /// With lambda = 1 the returns are the discounted sums of rewards.
    #[test]
    fn lambda_one_gives_discounted_returns_per_lane() {
        // Two lanes interleaved step-major.
        let rewards = [1.0, 10.0, 1.0, 10.0, 1.0, 10.0];
        let values = [0.3, -2.0, 0.1, 5.0, 0.7, 1.0];
        let (_, ret) = gae(&rewards, &values, 2, 0.5, 1.0);
        let lane0 = [1.0 + 0.5 + 0.25, 1.0 + 0.5, 1.0];
        let lane1 = [10.0 + 5.0 + 2.5, 10.0 + 5.0, 10.0];
        for t in 0..3 {
            assert!((ret[2 * t] - lane0[t]).abs() < 1e-5, "{ret:?}");
            assert!((ret[2 * t + 1] - lane1[t]).abs() < 1e-5, "{ret:?}");
        }
    }

    #[test]
    fn standardise_gives_zero_mean_unit_std() {
        let mut x = vec![1.0, 2.0, 3.0, 4.0];
        standardise(&mut x);
        let mean: f32 = x.iter().sum::<f32>() / 4.0;
        let var: f32 = x.iter().map(|v| v * v).sum::<f32>() / 4.0;
        assert!(mean.abs() < 1e-6 && (var - 1.0).abs() < 1e-3, "{x:?}");
    }

    #[test]
    fn value_norm_round_trips_and_tracks_the_batch() {
        let mut norm = ValueNorm::new(0.99999);
        let returns: Vec<f32> = (0..1000).map(|i| 50.0 + (i % 10) as f32).collect();
        norm.update(&returns);
        let (mean, std) = norm.stats();
        // After one batch the debiased statistics are the batch's own.
        assert!((mean - 54.5).abs() < 1e-3, "{mean}");
        assert!((std - 8.25f64.sqrt()).abs() < 1e-3, "{std}");
        let mut x = vec![54.5, 60.0];
        norm.normalise(&mut x);
        assert!(x[0].abs() < 1e-4);
        norm.denormalise(&mut x);
        assert!((x[1] - 60.0).abs() < 1e-3);
    }
}
