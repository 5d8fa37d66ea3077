//! Our flat `Vec<f32>` buffers: moving them to and from burn tensors, and
//! gathering their rows.

use burn::tensor::{Device, Int, Tensor, TensorData};

use crate::LearnError;

/// A `[rows, cols]` float tensor from row-major data.
pub fn matrix(data: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(data, [rows, cols]), device)
}

/// A `[n]` float tensor.
pub fn vector(data: Vec<f32>, device: &Device) -> Tensor<1> {
    let n = data.len();
    Tensor::from_data(TensorData::new(data, [n]), device)
}

/// A `[n, 1]` integer tensor of indices (for `gather`).
pub fn indices(data: &[u8], device: &Device) -> Tensor<2, Int> {
    let n = data.len();
    let v: Vec<i32> = data.iter().map(|&a| i32::from(a)).collect();
    Tensor::from_data(TensorData::new(v, [n, 1]), device)
}

/// Rows `rows` of `data` (row-major, rows of `dim`), one after another.
pub(crate) fn gather_rows(data: &[f32], dim: usize, rows: &[usize]) -> Vec<f32> {
    let mut out = Vec::with_capacity(rows.len() * dim);
    for &r in rows {
        out.extend_from_slice(&data[r * dim..(r + 1) * dim]);
    }
    out
}

/// A float tensor's values, row-major.
pub fn values<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>, LearnError> {
    t.into_data()
        .try_into_vec::<f32>()
        .map_err(|e| LearnError::Backend(format!("reading a tensor: {e:?}")))
}

/// A one-element tensor's value.
pub fn scalar(t: Tensor<1>) -> Result<f32, LearnError> {
    values(t)?
        .first()
        .copied()
        .ok_or_else(|| LearnError::Backend("empty tensor where a scalar was expected".into()))
}
