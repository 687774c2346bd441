//! The crate's error type: every message names the field, the value and what was allowed.

use std::path::PathBuf;

/// Errors raised by parameter loading, models, paths, case replay, environments and training.
///
/// Each kind is one variant, so that a caller (a sweep, Python's exception classes, the C ABI's
/// error codes) can tell them apart without reading the message: bad input ([`Error::Invalid`],
/// [`Error::Parse`]), files ([`Error::Io`]), checkpoints ([`Error::Checkpoint`]), training that
/// diverged ([`Error::Diverged`]), a run directory that cannot be used as asked
/// ([`Error::RunDirectory`]), a call in the wrong state ([`Error::State`]), and the rest
/// ([`Error::Other`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A value outside its allowed range, e.g. `mass = -1 (must be > 0)`.
    #[error("invalid {field} = {value}: {allowed}")]
    Invalid {
        /// Dotted path of the offending field, e.g. `body.mass` or `case 'x' input.pwm[2]`.
        field: String,
        /// The value as given.
        value: String,
        /// What would have been accepted.
        allowed: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A file could not be parsed.
    #[error("{path}: {message}")]
    Parse {
        /// The file (or a description of the input).
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// A checkpoint that cannot be used: not a flyonic checkpoint, another layout version, a
    /// checksum that does not match, damaged or inconsistent content.
    #[error("{path}: {message}")]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Training diverged: the loss or the gradient became non-finite.
    #[error("{0}")]
    Diverged(String),
    /// The run directory cannot be used as asked: another run holds it, it already holds a run,
    /// it has nothing to resume, or its checkpoint belongs to another config.
    #[error("{0}")]
    RunDirectory(String),
    /// A call in the wrong state, e.g. stepping an environment before its first reset or after
    /// its episode ended.
    #[error("{0}")]
    State(String),
    /// Anything else, with a message written for the user.
    #[error("{0}")]
    Other(String),
}

/// Shorthand result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Build an [`Error::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Build an [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// Check that `value` is finite; the error names `field`.
pub fn ensure_finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(field, value, "must be a finite number"))
    }
}
