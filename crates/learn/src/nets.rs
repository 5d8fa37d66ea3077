//! The networks: small ReLU MLPs with orthogonal initialisation (as in the MAPPO
//! code: gain sqrt(2) on hidden layers, a chosen gain on the output layer, zero
//! biases). Weights are drawn from our own seeded generator, not burn's global
//! one, so a seed gives the same network on every thread and every run.

use burn::module::{Module, Param};
use burn::nn::{Linear, Relu};
use burn::tensor::{Device, Tensor, TensorData};
use swarm_sim::Rng;

/// A multi-layer perceptron: `Linear -> ReLU` for each hidden layer, then `Linear`.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
    act: Relu,
}

/// `rows x cols` (row-major) with orthonormal columns (or rows, whichever are
/// fewer), times `gain`: modified Gram-Schmidt on a Gaussian matrix.
pub fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut Rng) -> Vec<f32> {
    // Orthonormalise the longer side's vectors of length `len`, `count` of them.
    let (count, len) = if rows >= cols {
        (cols, rows)
    } else {
        (rows, cols)
    };
    let mut vecs: Vec<Vec<f64>> = (0..count)
        .map(|_| (0..len).map(|_| gaussian(rng)).collect())
        .collect();
    for i in 0..count {
        for j in 0..i {
            let dot: f64 = vecs[i].iter().zip(&vecs[j]).map(|(a, b)| a * b).sum();
            let (head, tail) = vecs.split_at_mut(i);
            for (a, b) in tail[0].iter_mut().zip(&head[j]) {
                *a -= dot * b;
            }
        }
        let norm = vecs[i].iter().map(|a| a * a).sum::<f64>().sqrt().max(1e-12);
        for a in &mut vecs[i] {
            *a /= norm;
        }
    }
    let mut out = vec![0.0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let v = if rows >= cols { vecs[c][r] } else { vecs[r][c] };
            out[r * cols + c] = (v * gain) as f32;
        }
    }
    out
}

fn gaussian(rng: &mut Rng) -> f64 {
    // Box-Muller; 1 - u keeps the logarithm finite.
    let u = 1.0 - rng.unit_f64();
    let v = rng.unit_f64();
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

impl Mlp {
    /// `sizes = [input, hidden..., output]`; hidden layers get gain sqrt(2), the
    /// output layer `out_gain`.
    pub fn new(sizes: &[usize], out_gain: f64, rng: &mut Rng, device: &Device) -> Self {
        let n = sizes.len().saturating_sub(1);
        let layers = (0..n)
            .map(|k| {
                let (d_in, d_out) = (sizes[k], sizes[k + 1]);
                let gain = if k + 1 == n { out_gain } else { 2f64.sqrt() };
                // burn stores a Linear weight as [d_in, d_out].
                let w = orthogonal(d_in, d_out, gain, rng);
                Linear {
                    weight: Param::from_data(TensorData::new(w, [d_in, d_out]), device),
                    bias: Some(Param::from_data(
                        TensorData::new(vec![0.0f32; d_out], [d_out]),
                        device,
                    )),
                }
            })
            .collect();
        Self {
            layers,
            act: Relu::new(),
        }
    }

    /// The sizes the loaded weights really have, `[input, hidden..., output]`
    /// (what a model card must agree with before anything is run).
    pub fn sizes(&self) -> Vec<usize> {
        let mut sizes = Vec::with_capacity(self.layers.len() + 1);
        for (k, layer) in self.layers.iter().enumerate() {
            let [d_in, d_out] = layer.weight.dims();
            if k == 0 {
                sizes.push(d_in);
            }
            sizes.push(d_out);
        }
        sizes
    }

    /// Forward pass on a `[batch, input]` tensor.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len().saturating_sub(1);
        let mut x = x;
        for (k, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if k < last {
                x = self.act.forward(x);
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthogonal_columns_are_orthonormal_times_gain() {
        let mut rng = Rng::new(1);
        let (rows, cols) = (12, 5);
        let w = orthogonal(rows, cols, 2.0, &mut rng);
        for a in 0..cols {
            for b in 0..cols {
                let dot: f32 = (0..rows).map(|r| w[r * cols + a] * w[r * cols + b]).sum();
                let want = if a == b { 4.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-4, "({a},{b}) {dot}");
            }
        }
        // Wide matrices: orthonormal rows.
        let w = orthogonal(3, 8, 1.0, &mut rng);
        for a in 0..3 {
            for b in 0..3 {
                let dot: f32 = (0..8).map(|c| w[a * 8 + c] * w[b * 8 + c]).sum();
                assert!((dot - if a == b { 1.0 } else { 0.0 }).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn same_seed_same_network() {
        let device = crate::backend::inference_device();
        let x = Tensor::<2>::from_data(TensorData::new(vec![0.5f32; 12], [1, 12]), &device);
        let out = |seed| {
            let net = Mlp::new(&[12, 64, 64, 5], 0.01, &mut Rng::new(seed), &device);
            net.forward(x.clone())
                .into_data()
                .try_into_vec::<f32>()
                .unwrap()
        };
        assert_eq!(out(3), out(3));
        assert_ne!(out(3), out(4));
    }
}
