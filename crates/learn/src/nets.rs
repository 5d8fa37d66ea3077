//! The networks: small ReLU MLPs with orthogonal initialisation (as in the MAPPO
//! code: gain sqrt(2) on hidden layers, a chosen gain on the output layer, zero
//! biases). Weights are drawn from our own seeded generator, not burn's global
//! one, so a seed gives the same network on every thread and every run.

use burn::module::{Module, Param};
use burn::nn::{Linear, Relu};
use burn::tensor::{Device, Tensor, TensorData};
use swarm_sim::Rng;

use crate::tensors::values;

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

    /// The forward pass on inputs that begin with a part shared by `group`
    /// consecutive rows: row `r` is `shared[r / group]` followed by `own[r]` (the
    /// critic's global state, the same for every agent of a step, then the
    /// agent's observation). The first layer multiplies each shared row once,
    /// not once per row of its group: what [`Mlp::forward`] gives on the joined
    /// rows, with `group` times fewer multiplications for the shared part.
    pub fn forward_shared(&self, shared: Tensor<2>, own: Tensor<2>, group: usize) -> Tensor<2> {
        let Some((first, rest)) = self.layers.split_first() else {
            return own;
        };
        let w = first.weight.val();
        let [d_in, d_out] = w.dims();
        let [count, d_shared] = shared.dims();
        let [rows, _] = own.dims();
        let from_shared = shared
            .matmul(w.clone().slice([0..d_shared, 0..d_out]))
            .reshape([count, 1, d_out]);
        let from_own = own
            .matmul(w.slice([d_shared..d_in, 0..d_out]))
            .reshape([count, group, d_out]);
        let mut x = (from_shared + from_own).reshape([rows, d_out]);
        if let Some(b) = &first.bias {
            x = x + b.val().unsqueeze_dim(0);
        }
        for layer in rest {
            x = layer.forward(self.act.forward(x));
        }
        x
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

/// `groups` MLPs of one shape, evaluated and trained as one network: layer `l`'s
/// weights are a `[groups, d_in, d_out]` tensor, so a single batched matmul runs
/// every head at once (MA-GAIL's `n` discriminators). Heads share no parameter:
/// head `g` computes exactly what an [`Mlp`] with its weights would, and under an
/// elementwise optimizer such as Adam it trains as that `Mlp` would alone.
#[derive(Module, Debug)]
pub struct GroupedMlp {
    weights: Vec<Param<Tensor<3>>>,
    biases: Vec<Param<Tensor<3>>>,
    act: Relu,
}

impl GroupedMlp {
    /// `groups` heads of `sizes = [input, hidden..., output]`, initialised as
    /// `groups` calls of [`Mlp::new`] in a row would be (the same draws, in the
    /// same order), so a seed gives the same heads as it gives separate networks.
    pub fn new(
        groups: usize,
        sizes: &[usize],
        out_gain: f64,
        rng: &mut Rng,
        device: &Device,
    ) -> Self {
        let n = sizes.len().saturating_sub(1);
        let mut w: Vec<Vec<f32>> = vec![Vec::new(); n];
        for _ in 0..groups {
            for (k, layer) in w.iter_mut().enumerate() {
                let gain = if k + 1 == n { out_gain } else { 2f64.sqrt() };
                layer.extend(orthogonal(sizes[k], sizes[k + 1], gain, rng));
            }
        }
        let weights = w
            .into_iter()
            .enumerate()
            .map(|(k, data)| {
                Param::from_data(
                    TensorData::new(data, [groups, sizes[k], sizes[k + 1]]),
                    device,
                )
            })
            .collect();
        let biases = (0..n)
            .map(|k| {
                Param::from_data(
                    TensorData::new(
                        vec![0.0f32; groups * sizes[k + 1]],
                        [groups, 1, sizes[k + 1]],
                    ),
                    device,
                )
            })
            .collect();
        Self {
            weights,
            biases,
            act: Relu::new(),
        }
    }

    /// How many heads.
    pub fn groups(&self) -> usize {
        self.weights.first().map_or(0, |w| w.dims()[0])
    }

    /// Forward pass on `[groups, batch, input]`: head `g` sees row block `g`.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let last = self.weights.len().saturating_sub(1);
        let mut x = x;
        for (k, (w, b)) in self.weights.iter().zip(&self.biases).enumerate() {
            x = x.matmul(w.val()) + b.val();
            if k < last {
                x = self.act.forward(x);
            }
        }
        x
    }

    /// Head `g` as a network of its own (a copy of its weights).
    pub fn head(&self, g: usize) -> Result<Mlp, crate::LearnError> {
        let mut layers = Vec::with_capacity(self.weights.len());
        for (w, b) in self.weights.iter().zip(&self.biases) {
            let [_, d_in, d_out] = w.dims();
            let device = w.val().device();
            // Through the values: the copy is a fresh parameter, not a view that
            // gradients would trace back into the group.
            let weight = values(w.val().slice([g..g + 1, 0..d_in, 0..d_out]))?;
            let bias = values(b.val().slice([g..g + 1, 0..1, 0..d_out]))?;
            layers.push(Linear {
                weight: Param::from_data(TensorData::new(weight, [d_in, d_out]), &device),
                bias: Some(Param::from_data(TensorData::new(bias, [d_out]), &device)),
            });
        }
        Ok(Mlp {
            layers,
            act: Relu::new(),
        })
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

    #[test]
    fn a_shared_input_part_gives_the_joined_rows_forward_and_gradients() {
        let device = crate::backend::training_device();
        let net = Mlp::new(&[7, 16, 16, 1], 1.0, &mut Rng::new(2), &device);
        // Two shared rows of 4, each serving three own rows of 3.
        let shared: Vec<f32> = (0..8).map(|i| (i as f32 * 0.37).sin()).collect();
        let own: Vec<f32> = (0..18).map(|i| (i as f32 * 0.71).cos()).collect();
        let mut joined = Vec::new();
        for r in 0..6 {
            joined.extend_from_slice(&shared[(r / 3) * 4..(r / 3 + 1) * 4]);
            joined.extend_from_slice(&own[r * 3..(r + 1) * 3]);
        }
        let t = |v: &[f32], rows: usize, cols: usize| {
            Tensor::<2>::from_data(TensorData::new(v.to_vec(), [rows, cols]), &device)
        };
        let a = net.forward(t(&joined, 6, 7));
        let b = net.forward_shared(t(&shared, 2, 4), t(&own, 6, 3), 3);
        let (va, vb): (Vec<f32>, Vec<f32>) = (
            a.clone().into_data().try_into_vec().unwrap(),
            b.clone().into_data().try_into_vec().unwrap(),
        );
        for (x, y) in va.iter().zip(&vb) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
        // The same gradients for the first layer's weights.
        let ga = a.sum().backward();
        let gb = b.sum().backward();
        let w = &net.layers[0].weight;
        let (wa, wb): (Vec<f32>, Vec<f32>) = (
            w.grad(&ga).unwrap().into_data().try_into_vec().unwrap(),
            w.grad(&gb).unwrap().into_data().try_into_vec().unwrap(),
        );
        assert!(wa.iter().any(|&g| g.abs() > 1e-4));
        for (x, y) in wa.iter().zip(&wb) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
    }

    #[test]
    fn grouped_heads_are_the_separate_networks() {
        let device = crate::backend::inference_device();
        let sizes = [6, 16, 16, 1];
        let grouped = GroupedMlp::new(3, &sizes, 1.0, &mut Rng::new(9), &device);
        assert_eq!(grouped.groups(), 3);
        let mut rng = Rng::new(9);
        let separate: Vec<Mlp> = (0..3)
            .map(|_| Mlp::new(&sizes, 1.0, &mut rng, &device))
            .collect();
        // Different rows for each head.
        let rows: Vec<f32> = (0..3 * 4 * 6)
            .map(|i| ((i * 7) % 11) as f32 / 5.0 - 1.0)
            .collect();
        let x = Tensor::<3>::from_data(TensorData::new(rows.clone(), [3, 4, 6]), &device);
        let out: Vec<f32> = grouped.forward(x).into_data().try_into_vec().unwrap();
        for (g, net) in separate.iter().enumerate() {
            let xg = Tensor::<2>::from_data(
                TensorData::new(rows[g * 24..(g + 1) * 24].to_vec(), [4, 6]),
                &device,
            );
            let want: Vec<f32> = net.forward(xg.clone()).into_data().try_into_vec().unwrap();
            let head: Vec<f32> = grouped
                .head(g)
                .unwrap()
                .forward(xg)
                .into_data()
                .try_into_vec()
                .unwrap();
            for (a, b) in out[g * 4..(g + 1) * 4].iter().zip(&want) {
                assert!((a - b).abs() < 1e-5, "head {g}: {a} vs {b}");
            }
            assert_eq!(head, want);
        }
    }
}
