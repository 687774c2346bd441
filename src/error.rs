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
    /// Memory for a size the caller chose could not be had (e.g. `num_envs = 1048576` vector
    /// envs in a process limited to 4 GiB): refused before anything of that size is built, where
    /// the allocation would otherwise abort the process.
    #[error("invalid {field} = {value}: needs about {bytes} bytes of memory, which cannot be allocated here (ask for less)")]
    OutOfMemory {
        /// The argument that sets the size, e.g. `num_envs`.
        field: String,
        /// Its value.
        value: String,
        /// About how many bytes it needs.
        bytes: u64,
    },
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

/// Make sure that about `bytes` bytes can be allocated now, before building something of that
/// size out of many allocations (each of which would abort the process if it failed): the bytes
/// are reserved in one piece and given back at once. Untouched, the reservation costs no memory.
/// The error is an [`Error::OutOfMemory`] naming `field = value`, the argument that set the size.
pub fn ensure_memory(bytes: u64, field: &str, value: impl std::fmt::Display) -> Result<()> {
    let refuse = || Error::OutOfMemory {
        field: field.into(),
        value: value.to_string(),
        bytes,
    };
    let len = usize::try_from(bytes).map_err(|_| refuse())?;
    let mut probe = Vec::<u8>::new();
    probe.try_reserve_exact(len).map_err(|_| refuse())?;
    // Keep the optimiser from removing the reservation as unused.
    std::hint::black_box(&mut probe);
    Ok(())
}

/// `vec![fill; len]`, or an [`Error::OutOfMemory`] naming `field = value` (the argument that set
/// `len`) where the memory cannot be had, instead of aborting the process.
pub fn try_vec<T: Clone>(len: usize, fill: T, field: &str, value: impl std::fmt::Display) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| Error::OutOfMemory {
        field: field.into(),
        value: value.to_string(),
        bytes: (len as u64).saturating_mul(std::mem::size_of::<T>() as u64),
    })?;
    v.resize(len, fill);
    Ok(v)
}

/// Check that every entry of the row-major `(rows, cols)` array `x` is finite; the error names
/// the first one that is not as `what[row, col]`.
pub fn ensure_all_finite(what: &str, x: &[f64], cols: usize) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::invalid(
            format!("{what}[{}, {}]", i / cols.max(1), i % cols.max(1)),
            x[i],
            "must be finite",
        )),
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
