//! PS-MAPPO's unit tests: the losses on known inputs, action sampling, gradient
//! clipping and the mini-batch split.

use burn::optim::GradientsParams;
use swarm_sim::Rng;

use super::update::minibatch_indices;
use super::*;
use crate::backend::{inference_device, training_device};
use crate::nets::Mlp;
use crate::tensors::{matrix, scalar, values, vector};
#[test]
fn huber_is_quadratic_then_linear() {
    let device = inference_device();
    let e = vector(vec![0.5, -2.0, 30.0], &device);
    let l = values(huber(e, 10.0)).unwrap();
    assert_eq!(l, vec![0.125, 2.0, 50.0 + 10.0 * 20.0]);
}

#[test]
fn clipped_surrogate_on_known_inputs() {
    // Ratios 1.5 (A = 2: clipped to 1.2 -> 2.4), 0.5 (A = -1: the pessimistic
    // bound is the clipped 0.8 -> -0.8) and 1.1 (A = 1: inside -> 1.1).
    let device = inference_device();
    let old = vector(vec![0.0; 3], &device);
    let logp = vector(vec![1.5f32.ln(), 0.5f32.ln(), 1.1f32.ln()], &device);
    let adv = vector(vec![2.0, -1.0, 1.0], &device);
    let loss = scalar(clipped_surrogate_loss(logp, old, adv, 0.2)).unwrap();
    assert!((loss - -(2.4 - 0.8 + 1.1) / 3.0).abs() < 1e-5, "{loss}");
}

#[test]
fn value_loss_on_known_inputs() {
    let device = inference_device();
    // value 3 from old 1 with clip 0.2: clipped value 1.2; target 0.
    let v = vector(vec![3.0], &device);
    let old = vector(vec![1.0], &device);
    let target = vector(vec![0.0], &device);
    let unclipped = scalar(value_loss(
        v.clone(),
        old.clone(),
        target.clone(),
        None,
        10.0,
    ))
    .unwrap();
    assert!((unclipped - 4.5).abs() < 1e-6);
    // max(huber(0 - 1.2), huber(0 - 3)) = 4.5
    let clipped = scalar(value_loss(v, old.clone(), target.clone(), Some(0.2), 10.0)).unwrap();
    assert!((clipped - 4.5).abs() < 1e-6);
    // value 0.1 from old 1: clipped to 0.8, error 0.8 beats 0.1.
    let v = vector(vec![0.1], &device);
    let clipped = scalar(value_loss(v, old, target, Some(0.2), 10.0)).unwrap();
    assert!((clipped - 0.32).abs() < 1e-6, "{clipped}");
}

#[test]
fn sampling_follows_the_softmax() {
    let mut rng = Rng::new(9);
    let logits = [0.0, (2.0f32).ln(), f32::NEG_INFINITY, 0.0, 0.0];
    let mut counts = [0usize; 5];
    for _ in 0..50_000 {
        let (a, lp) = sample(&logits, &mut rng);
        counts[a as usize] += 1;
        let want = [0.2f32, 0.4, 0.0, 0.2, 0.2][a as usize];
        assert!((lp.exp() - want).abs() < 1e-5);
    }
    assert_eq!(counts[2], 0);
    assert!(
        (counts[1] as f32 / 50_000.0 - 0.4).abs() < 0.01,
        "{counts:?}"
    );
    assert_eq!(greedy(&logits), 1);
}

#[test]
fn global_norm_clipping_scales_every_gradient() {
    let device = training_device();
    let mut rng = Rng::new(2);
    let net = Mlp::new(&[4, 8, 3], 1.0, &mut rng, &device);
    let x = matrix(vec![100.0; 8], 2, 4, &device);
    let loss = net.forward(x).sum();
    let mut grads = GradientsParams::from_grads(loss.backward(), &net);
    let before = clip_global_norm(&net, &mut grads, 1.0);
    assert!(before > 1.0, "{before}");
    let after = clip_global_norm(&net, &mut grads, f32::INFINITY);
    assert!((after - 1.0).abs() < 1e-3, "{after}");
}

#[test]
fn minibatches_cover_the_batch_each_epoch() {
    let mut rng = Rng::new(4);
    let mb = minibatch_indices(10, 3, 2, &mut rng);
    assert_eq!(mb.len(), 2);
    for epoch in &mb {
        let mut all: Vec<usize> = epoch.iter().flatten().copied().collect();
        all.sort_unstable();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        assert_eq!(epoch.len(), 3);
    }
}
