//! `flyonic::Error` → Python exceptions.

use pyo3::exceptions::{PyFileNotFoundError, PyMemoryError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// The Python exception for a library error: bad input (an invalid value or an unparsable config)
/// is a `ValueError`, a size the memory cannot hold a `MemoryError`, a missing file a
/// `FileNotFoundError` and another file problem an `OSError`, anything else a `RuntimeError`; the
/// message is the library's.
pub fn to_py(e: flyonic::Error) -> PyErr {
    let msg = e.to_string();
    match e {
        flyonic::Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(msg)
        }
        flyonic::Error::Io { .. } => PyOSError::new_err(msg),
        flyonic::Error::OutOfMemory { .. } => PyMemoryError::new_err(msg),
        flyonic::Error::Invalid { .. } | flyonic::Error::Parse { .. } | flyonic::Error::Checkpoint { .. } => {
            PyValueError::new_err(msg)
        }
        _ => PyRuntimeError::new_err(msg),
    }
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
