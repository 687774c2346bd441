//! `flyonic._native.Transition`: the vehicle's transition `x' = F(x, a, Δt)` as a batched pure
//! function (`flyonic::env::transition`, docs/environments.md "The transition alone").

use crate::env::{env_config, f64_array};
use crate::errors::to_py;
use flyonic::env::transition::{Transition, STATE_DIM};
use flyonic::Error;
use numpy::{PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// `F` of one env kind and config.
#[pyclass(name = "Transition", module = "flyonic._native", frozen)]
pub struct NativeTransition {
    f: Transition,
}

/// `x` as `(rows, width)` numbers: a `(rows, width)` array, or `(width,)` for one row.
fn rows_of(x: &Bound<'_, PyAny>, field: &str, width: usize) -> PyResult<(Vec<f64>, usize)> {
    let a = f64_array(x, field)?;
    let shape = a.shape().to_vec();
    let rows = match shape.as_slice() {
        [w] if *w == width => 1,
        [n, w] if *w == width => *n,
        _ => {
            return Err(to_py(Error::invalid(
                field,
                format!("an array of shape {shape:?}"),
                format!("must have shape (n, {width}) or ({width},)"),
            )))
        }
    };
    // Any strides: the logical (row-major) order.
    let values = a.readonly().as_array().iter().copied().collect();
    Ok((values, rows))
}

#[pymethods]
impl NativeTransition {
    #[new]
    #[pyo3(signature = (kind, config=None))]
    fn new(kind: &str, config: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let cfg = env_config(kind, config, "config")?;
        Ok(NativeTransition {
            f: Transition::new(&cfg).map_err(to_py)?,
        })
    }

    /// Numbers per state row (18: x_W, v_B, R_W row by row, ω_B).
    #[getter]
    fn state_dim(&self) -> usize {
        STATE_DIM
    }

    /// Numbers per action row.
    #[getter]
    fn action_dim(&self) -> usize {
        self.f.action_dim()
    }

    /// `F(states, actions, dt)`: states (n, 18), actions (n, action_dim), dt a number or n of
    /// them; returns the (n, 18) next states.
    fn step<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
        actions: &Bound<'py, PyAny>,
        dt: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (x, n) = rows_of(states, "states", STATE_DIM)?;
        let (a, na) = rows_of(actions, "actions", self.f.action_dim())?;
        if na != n {
            return Err(to_py(Error::invalid(
                "actions",
                format!("{na} rows"),
                format!("must have one row per state ({n})"),
            )));
        }
        let h: Vec<f64> = f64_array(dt, "dt")?
            .readonly()
            .as_array()
            .iter()
            .copied()
            .collect();
        let mut out = vec![0.0; n * STATE_DIM];
        py.detach(|| self.f.step(&x, &a, &h, &mut out)).map_err(to_py)?;
        let flat = numpy::PyArray1::from_vec(py, out);
        flat.reshape([n, STATE_DIM])
    }
}

/// Add the class to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeTransition>()
}
