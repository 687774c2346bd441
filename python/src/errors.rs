//! `flyonic::Error` → Python exceptions: the classes of `flyonic/errors.py`, one per kind of
//! library error, each also the built-in exception that older code catches.

use pyo3::exceptions::{PyFileNotFoundError, PyMemoryError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::PyAnyMethods;
use pyo3::types::PyType;
use pyo3::{PyErr, Python};

/// The class of `flyonic.errors` for `e`, and the built-in exception it also is (used as it is
/// should the module be missing).
fn class_of(e: &flyonic::Error) -> (&'static str, fn(String) -> PyErr) {
    match e {
        flyonic::Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            ("FlyonicFileNotFoundError", PyFileNotFoundError::new_err)
        }
        flyonic::Error::Io { .. } => ("FlyonicIOError", PyOSError::new_err),
        flyonic::Error::OutOfMemory { .. } => ("OutOfMemoryError", PyMemoryError::new_err),
        flyonic::Error::Invalid { .. } | flyonic::Error::Parse { .. } => {
            ("InvalidConfigError", PyValueError::new_err)
        }
        flyonic::Error::Checkpoint { .. } => ("CheckpointError", PyValueError::new_err),
        flyonic::Error::Diverged(_) => ("DivergenceError", PyRuntimeError::new_err),
        flyonic::Error::RunDirectory(_) => ("RunDirectoryError", PyRuntimeError::new_err),
        flyonic::Error::State(_) => ("EnvStateError", PyRuntimeError::new_err),
        _ => ("FlyonicRuntimeError", PyRuntimeError::new_err),
    }
}

/// An exception of class `name` of `flyonic.errors` with `args`, or `fallback` should the
/// module be missing.
fn raise<A>(name: &str, args: A, fallback: impl FnOnce(A) -> PyErr) -> PyErr
where
    A: pyo3::PyErrArguments + Send + Sync + 'static,
{
    Python::attach(|py| {
        let class = py
            .import("flyonic.errors")
            .and_then(|m| m.getattr(name))
            .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from));
        match class {
            Ok(c) => PyErr::from_type(c, args),
            Err(_) => fallback(args),
        }
    })
}

/// The Python exception for a library error (module docs); the message is the library's.
pub fn to_py(e: flyonic::Error) -> PyErr {
    let (name, builtin) = class_of(&e);
    raise(name, e.to_string(), builtin)
}

/// A `flyonic.errors.FlyonicFileNotFoundError` (a `FileNotFoundError`) with errno 2, `what`
/// and the file name, as Python's own file functions raise it.
pub fn file_not_found(what: &str, path: &std::path::Path) -> PyErr {
    let args = (2, what.to_string(), path.display().to_string());
    raise("FlyonicFileNotFoundError", args, PyFileNotFoundError::new_err)
}

/// Run `f`, turning a Rust panic (a bug: no input should cause one) into a `RuntimeError`
/// instead of letting it cross into Python.
pub fn no_panic<T>(f: impl FnOnce() -> pyo3::PyResult<T>) -> pyo3::PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(PyRuntimeError::new_err(format!(
            "internal error in flyonic (a bug; please report it): {msg}"
        )))
    })
}
