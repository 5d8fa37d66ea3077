//! The one place that picks burn's backend and device.
//!
//! `flex` (burn's portable CPU backend, with SIMD) is the fastest we measured at our
//! sizes (see `docs/benchmarks.md`); CubeCL's `cpu` backend cannot build offline.
//! Training runs on the same device wrapped in autodiff. flex is single-threaded
//! here (no `rayon`), so we use the second core by updating actor and critic on two
//! threads at once.

use burn::tensor::Device;

/// The device for rollouts and evaluation (no gradients).
#[cfg(not(feature = "ndarray"))]
pub fn inference_device() -> Device {
    Device::flex()
}

/// The device for rollouts and evaluation (no gradients): `ndarray`, for
/// comparison only.
#[cfg(feature = "ndarray")]
#[allow(deprecated)] // burn 0.22 deprecates ndarray in favour of flex: we measured why.
pub fn inference_device() -> Device {
    Device::ndarray()
}

/// The device for training (autodiff over [`inference_device`]).
pub fn training_device() -> Device {
    inference_device().autodiff()
}

/// A name for the backend, recorded in model cards and benchmark output.
#[cfg(not(feature = "ndarray"))]
pub const BACKEND_NAME: &str = "burn-flex (cpu, simd)";
/// A name for the backend, recorded in model cards and benchmark output.
#[cfg(feature = "ndarray")]
pub const BACKEND_NAME: &str = "burn-ndarray (cpu)";
