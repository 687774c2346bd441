//! `flyonic._native.NativePid`: Flyonic's cascaded Crazyflie PID (`flyonic::control`, one of
//! its named gain sets) as a policy: `act` for one observation of a quadrotor env, and
//! `flyonic.evaluate` flies it through `flyonic::control::fly_episodes`, exactly as
//! `flyonic eval --controller NAME` does. `flyonic.PidController` (controller.py) wraps it.

use crate::errors::to_py;
use crate::policy::check_finite;
use flyonic::control::{PidController, PidPreset};
use flyonic::env::observation::OBS_DIM_3D;
use flyonic::env::Controller;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A PID preset with its controller state, stepping every `dt` seconds.
#[pyclass(module = "flyonic._native")]
pub struct NativePid {
    /// Which gain set.
    pub preset: PidPreset,
    /// The controller of `act` (its own state; `evaluate` uses fresh copies per env).
    pub controller: PidController,
}

#[pymethods]
impl NativePid {
    /// The preset `name` (`pid`, `pid-tuned`, `pid-notebook`) stepping every `dt` \[s\].
    #[new]
    fn new(name: &str, dt: f64) -> PyResult<Self> {
        let preset = PidPreset::parse("preset", name).map_err(to_py)?;
        Ok(NativePid {
            preset,
            controller: preset.controller(dt).map_err(to_py)?,
        })
    }

    /// The preset's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.preset.name()
    }

    /// Zero controller state (call at the start of each episode).
    fn reset(&mut self) {
        self.controller.reset();
    }

    /// The env action (PWM / 22000 per rotor) for one quadrotor observation of 21 values.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let obs = obs.as_slice()?;
        if obs.len() != OBS_DIM_3D {
            return Err(PyValueError::new_err(format!(
                "observation: {} values where the PID needs the {OBS_DIM_3D} of quadrotor3d or office",
                obs.len()
            )));
        }
        check_finite("observation", obs, OBS_DIM_3D)?;
        let mut action = [0.0; 4];
        self.controller.act(obs, &mut action);
        Ok(PyArray1::from_slice(py, &action))
    }
}

/// Add `NativePid` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativePid>()
}
