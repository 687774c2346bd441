//! Configs given from Python: a dict, TOML text or a path, read once into a [`TomlSource`] for
//! the training and evaluation bindings.

use crate::env::dict_table;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;

/// A TOML document given from Python.
pub enum TomlSource {
    /// TOML text (from a string or a dict); `origin` names it in error messages.
    Text {
        /// The text.
        text: String,
        /// `<dict>` or `<TOML string>`.
        origin: PathBuf,
    },
    /// A TOML file.
    File(PathBuf),
}

/// Read `obj` as a dict (converted as env config dicts are, `crate::env::dict_table`: `None`
/// entries dropped, so the dict of `flyonic.Policy.config` goes back in as it came out), TOML
/// text (a string with `=` or a newline) or a path (any other string, or an `os.PathLike`);
/// `what` names the argument in errors.
pub fn toml_source(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<TomlSource> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let table = dict_table(d, "", 0)?;
        let text = toml::to_string(&table).map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?;
        return Ok(TomlSource::Text {
            text,
            origin: "<dict>".into(),
        });
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_str()?;
        if s.contains('=') || s.contains('\n') {
            return Ok(TomlSource::Text {
                text: s.to_string(),
                origin: "<TOML string>".into(),
            });
        }
    }
    obj.extract::<PathBuf>().map(TomlSource::File).map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: pass a dict, TOML text or a path to a TOML file, not {}",
            obj.get_type()
        ))
    })
}
