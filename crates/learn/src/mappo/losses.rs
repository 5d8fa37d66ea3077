//! PS-MAPPO's losses (PPO's clipped surrogate, MAPPO's clipped Huber value
//! loss) and the global gradient-norm clipping of its updates.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;

/// PPO's clipped surrogate objective, negated for minimisation (Schulman et al.
/// 2017, eq. 7): `-mean(min(r A, clip(r, 1 - c, 1 + c) A))` with
/// `r = exp(logp - old_logp)`.
pub fn clipped_surrogate_loss(
    logp: Tensor<1>,
    old_logp: Tensor<1>,
    advantages: Tensor<1>,
    clip: f32,
) -> Tensor<1> {
    let ratio = (logp - old_logp).exp();
    let surr1 = ratio.clone() * advantages.clone();
    let surr2 = ratio.clamp(1.0 - clip, 1.0 + clip) * advantages;
    surr1.min_pair(surr2).mean().neg()
}

/// MAPPO's value loss: the mean Huber error of `values` against `targets`; with
/// `clip`, the larger of that and the error of `old + clamp(values - old, +-clip)`
/// (value clipping, as in their `use_clipped_value_loss`).
pub fn value_loss(
    values: Tensor<1>,
    old: Tensor<1>,
    targets: Tensor<1>,
    clip: Option<f32>,
    delta: f32,
) -> Tensor<1> {
    match clip {
        Some(c) => {
            let clipped = old.clone() + (values.clone() - old).clamp(-c, c);
            huber(targets.clone() - clipped, delta)
                .max_pair(huber(targets - values, delta))
                .mean()
        }
        None => huber(targets - values, delta).mean(),
    }
}

/// Elementwise Huber loss of errors `e`: `e^2 / 2` within `delta`, linear beyond.
pub fn huber(e: Tensor<1>, delta: f32) -> Tensor<1> {
    let a = e.abs();
    let quad = a.clone().clamp_max(delta);
    let lin = a - quad.clone();
    quad.clone() * quad * 0.5 + lin * delta
}

/// Scales all gradients of `module` so that their global L2 norm is at most
/// `max_norm` (PyTorch's `clip_grad_norm_`; burn's own clipping is per tensor).
/// Returns the norm before clipping.
pub fn clip_global_norm<M: Module>(module: &M, grads: &mut GradientsParams, max_norm: f32) -> f32 {
    struct Norm<'a> {
        grads: &'a GradientsParams,
        sq: f32,
    }
    impl ModuleVisitor for Norm<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.get::<D>(param.id) {
                let s: f32 = g.powi_scalar(2).sum().into_scalar();
                self.sq += s;
            }
        }
    }
    struct Scale<'a> {
        grads: &'a mut GradientsParams,
        factor: f32,
    }
    impl ModuleVisitor for Scale<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.remove::<D>(param.id) {
                self.grads.register(param.id, g.mul_scalar(self.factor));
            }
        }
    }
    let mut norm = Norm { grads, sq: 0.0 };
    module.visit(&mut norm);
    let total = norm.sq.sqrt();
    if total.is_finite() && total > max_norm {
        let mut scale = Scale {
            grads,
            factor: max_norm / (total + 1e-6),
        };
        module.visit(&mut scale);
    }
    total
}
