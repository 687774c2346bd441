//! `flyonic._native`: the PyO3 layer of the Python package. Thin by design: every behaviour is a
//! call into the `flyonic` crate; this crate converts arguments, releases the GIL around the work
//! and turns `flyonic::Error` into Python exceptions (`ValueError` for bad input, `OSError` for
//! files, `RuntimeError` otherwise). The Python side (`python/flyonic/`) adds the Gymnasium classes.

use pyo3::prelude::*;

mod config;
mod controller;
mod env;
mod errors;
mod evaluate;
mod policy;
mod train;
mod transition;
mod vec_env;

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The built-in quick recipe (`flyonic train` without a CONFIG), for `flyonic.make(..., recipe=)`.
    m.add("QUICKSTART_CONFIG", flyonic::config::DEFAULT_CONFIG_TOML)?;
    env::register(m)?;
    vec_env::register(m)?;
    policy::register(m)?;
    evaluate::register(m)?;
    train::register(m)?;
    controller::register(m)?;
    transition::register(m)?;
    Ok(())
}
