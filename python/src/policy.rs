//! `flyonic._native.NativePolicy`: a trained policy loaded from a checkpoint
//! (`flyonic::checkpoint::load_policy`), acting through the Rust forward pass (observation
//! normalisation, actor MLP, Gaussian sample or mean, squash). `flyonic.Policy` (policy.py) wraps it.

use crate::errors::{file_not_found, no_panic, to_py};
use flyonic::checkpoint::{load_policy, LoadedPolicy};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

/// A trained policy: what `flyonic train` wrote to `checkpoint.safetensors`.
#[pyclass(module = "flyonic._native")]
pub struct NativePolicy {
    /// Networks, observation statistics, squash and the training config.
    pub loaded: LoadedPolicy,
    /// The checkpoint file.
    pub path: PathBuf,
    rng: ChaCha8Rng,
}

/// The error for a checkpoint that cannot be loaded: a missing file is a `FileNotFoundError`
/// naming it, a corrupt one a `ValueError`.
fn load_error(e: flyonic::Error) -> PyErr {
    match &e {
        flyonic::Error::Io { path, source } if source.kind() == std::io::ErrorKind::NotFound => {
            file_not_found("no checkpoint file", path)
        }
        _ => to_py(e),
    }
}

/// Check that `obs` is an `(n, obs_dim)` batch and return it as one row-major slice.
fn check_obs<'a>(obs: &'a PyReadonlyArray2<'_, f64>, obs_dim: usize) -> PyResult<&'a [f64]> {
    let shape = obs.shape();
    if shape[1] != obs_dim {
        return Err(PyValueError::new_err(format!(
            "observations: shape ({}, {}) where the policy needs (n, {obs_dim}) or ({obs_dim},)",
            shape[0], shape[1]
        )));
    }
    obs.as_slice()
        .map_err(|_| PyValueError::new_err("observations: pass a C-contiguous array"))
}

/// A `ValueError` naming the first non-finite entry of the row-major `(n, cols)` array `x`
/// (`flyonic::error::ensure_all_finite`, the rule the C ABI applies too).
pub fn check_finite(what: &str, x: &[f64], cols: usize) -> PyResult<()> {
    flyonic::error::ensure_all_finite(what, x, cols).map_err(to_py)
}

#[pymethods]
impl NativePolicy {
    /// Load a checkpoint; `seed` seeds the action-noise stream of `act`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf, seed: u64) -> PyResult<Self> {
        let loaded = py.detach(|| no_panic(|| load_policy(&path).map_err(load_error)))?;
        Ok(NativePolicy {
            loaded,
            path,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    /// Restart the action-noise stream from `seed`.
    fn reseed(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
    }

    /// Actions for an `(n, obs_dim)` float64 batch of finite numbers: the mean if
    /// `deterministic`, else a sample. An output the memory cannot hold is a `MemoryError`.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f64>,
        deterministic: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let policy = &mut self.loaded.policy;
        let (od, na) = (policy.obs_dim(), policy.action_dim());
        let x = check_obs(&obs, od)?;
        policy.check_observations(x).map_err(to_py)?;
        let n = x.len() / od;
        let mut actions =
            flyonic::error::try_vec(n * na, 0.0, "observations", format!("{n} rows")).map_err(to_py)?;
        let rng = &mut self.rng;
        py.detach(|| {
            no_panic(|| {
                policy.act(x, n, deterministic, rng, &mut actions);
                Ok(())
            })
        })?;
        PyArray1::from_vec(py, actions).reshape([n, na])
    }

    /// Observation length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.loaded.policy.obs_dim()
    }

    /// Action length.
    #[getter]
    fn action_dim(&self) -> usize {
        self.loaded.policy.action_dim()
    }

    /// The environment kind it was trained on.
    #[getter]
    fn env_kind(&self) -> &str {
        &self.loaded.env_kind
    }

    /// Vector steps it was trained for.
    #[getter]
    fn step(&self) -> u64 {
        self.loaded.step
    }

    /// The checkpoint file.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// The training config as TOML.
    fn config_toml(&self) -> PyResult<String> {
        self.loaded.config.to_toml_string().map_err(to_py)
    }

    /// The training config as JSON (for a dict).
    fn config_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.loaded.config).map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

/// Add this file's classes and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativePolicy>()
}
