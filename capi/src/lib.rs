//! The C ABI of flyonic (`libflyonic.so`, header `include/flyonic.h`, docs/interop.md).
//!
//! Thin: every behaviour comes from the `flyonic` crate. Objects are opaque handles made by a
//! `*_create`/`*_load` function and released by the matching `*_free`. Every function returns an
//! `int` status, [`FLYONIC_OK`] or a negative code, and leaves the message of a failure in a
//! thread-local buffer read with [`flyonic_last_error_message`]. No panic crosses the boundary:
//! every body runs inside [`std::panic::catch_unwind`], a panic becomes [`FLYONIC_ERR_PANIC`].
//! Buffers are owned by the caller and passed with their lengths, which are checked.
//!
//! A handle is not thread-safe: use one from one thread at a time (different handles may be used
//! from different threads at once).

mod env;
mod policy;

use std::cell::RefCell;
use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Success.
pub const FLYONIC_OK: c_int = 0;
/// A pointer argument was NULL.
pub const FLYONIC_ERR_NULL: c_int = -1;
/// An argument or config value was invalid (wrong buffer length, value out of range, a non-finite
/// action, …): `flyonic::Error::Invalid`.
pub const FLYONIC_ERR_INVALID: c_int = -2;
/// A file could not be read: `flyonic::Error::Io`.
pub const FLYONIC_ERR_IO: c_int = -3;
/// A config string or file, or a checkpoint, could not be parsed or used: `flyonic::Error::Parse`,
/// `flyonic::Error::Checkpoint`.
pub const FLYONIC_ERR_PARSE: c_int = -4;
/// Any other error of the library (e.g. stepping an env before its first reset or after its
/// episode ended, `flyonic::Error::State`).
pub const FLYONIC_ERR_OTHER: c_int = -5;
/// A bug: the library panicked (the panic was caught; the handle should be freed).
pub const FLYONIC_ERR_PANIC: c_int = -6;
/// The memory a size argument asks for (`num_envs`, `n`) cannot be allocated in this process:
/// `flyonic::Error::OutOfMemory`, refused instead of aborting.
pub const FLYONIC_ERR_MEMORY: c_int = -7;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// A failed call: its status code and message.
pub(crate) struct Failure {
    code: c_int,
    message: String,
}

impl Failure {
    fn null(arg: &str) -> Self {
        Failure {
            code: FLYONIC_ERR_NULL,
            message: format!("invalid {arg} = NULL: must point to valid memory"),
        }
    }
}

impl From<flyonic::Error> for Failure {
    fn from(e: flyonic::Error) -> Self {
        let code = match e {
            flyonic::Error::Invalid { .. } => FLYONIC_ERR_INVALID,
            flyonic::Error::Io { .. } => FLYONIC_ERR_IO,
            flyonic::Error::Parse { .. } | flyonic::Error::Checkpoint { .. } => FLYONIC_ERR_PARSE,
            flyonic::Error::OutOfMemory { .. } => FLYONIC_ERR_MEMORY,
            _ => FLYONIC_ERR_OTHER,
        };
        Failure {
            code,
            message: e.to_string(),
        }
    }
}

pub(crate) type Outcome = Result<(), Failure>;

fn set_last_error(message: &str) {
    // An interior NUL cannot come from the library's messages; replace it rather than lose the text.
    let c = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

/// Run `body`, catching panics; the status code of its outcome (a failure's message is kept).
pub(crate) fn guard(body: impl FnOnce() -> Outcome) -> c_int {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => FLYONIC_OK,
        Ok(Err(f)) => {
            set_last_error(&f.message);
            f.code
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_last_error(&format!(
                "internal error (a bug in flyonic, please report it): {what}"
            ));
            FLYONIC_ERR_PANIC
        }
    }
}

/// `*p`, or a NULL error naming `arg`.
///
/// # Safety
/// `p` is NULL or points to a valid `T` that outlives the returned reference.
pub(crate) unsafe fn deref<'a, T>(p: *const T, arg: &str) -> Result<&'a T, Failure> {
    p.as_ref().ok_or_else(|| Failure::null(arg))
}

/// `*p` for writing, or a NULL error naming `arg`.
///
/// # Safety
/// `p` is NULL or points to a valid, exclusively borrowed `T`.
pub(crate) unsafe fn deref_mut<'a, T>(p: *mut T, arg: &str) -> Result<&'a mut T, Failure> {
    p.as_mut().ok_or_else(|| Failure::null(arg))
}

/// The `len` values at `p` (`arg` and `want` name them in errors: `len` must equal `want`, and
/// be a length a buffer can have, at most `isize::MAX` bytes).
///
/// # Safety
/// `p` is NULL or points to `len` readable values.
pub(crate) unsafe fn slice<'a, T>(
    p: *const T,
    len: usize,
    arg: &str,
    want: Want,
) -> Result<&'a [T], Failure> {
    want.check::<T>(arg, len)?;
    if p.is_null() {
        return Err(Failure::null(arg));
    }
    Ok(std::slice::from_raw_parts(p, len))
}

/// The `len` values at `p` for writing (see [`slice`]).
///
/// # Safety
/// `p` is NULL or points to `len` writable values not aliased by another argument.
pub(crate) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    len: usize,
    arg: &str,
    want: Want,
) -> Result<&'a mut [T], Failure> {
    want.check::<T>(arg, len)?;
    if p.is_null() {
        return Err(Failure::null(arg));
    }
    Ok(std::slice::from_raw_parts_mut(p, len))
}

/// The length a buffer must have and what it is made of (for the error message).
#[derive(Clone, Copy)]
pub(crate) struct Want(pub usize, pub &'static str);

impl Want {
    fn check<T>(self, arg: &str, len: usize) -> Outcome {
        let max = isize::MAX as usize / std::mem::size_of::<T>().max(1);
        if len > max {
            Err(flyonic::Error::invalid(
                format!("{arg} length"),
                len,
                format!(
                    "must be {} ({}), and no buffer holds more than {max} values",
                    self.0, self.1
                ),
            )
            .into())
        } else if len == self.0 {
            Ok(())
        } else {
            Err(flyonic::Error::invalid(
                format!("{arg} length"),
                len,
                format!("must be {} ({})", self.0, self.1),
            )
            .into())
        }
    }
}

/// The UTF-8 text of a NUL-terminated string.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string.
pub(crate) unsafe fn text<'a>(p: *const c_char, arg: &str) -> Result<&'a str, Failure> {
    if p.is_null() {
        return Err(Failure::null(arg));
    }
    CStr::from_ptr(p).to_str().map_err(|e| {
        flyonic::Error::invalid(
            arg,
            format!("bytes that are not UTF-8 ({e})"),
            "must be UTF-8 text",
        )
        .into()
    })
}

/// Store a new handle in `*out` (NULL on failure, so that freeing it is always safe).
///
/// # Safety
/// `out` is NULL or points to a writable pointer.
pub(crate) unsafe fn create<T>(out: *mut *mut T, make: impl FnOnce() -> Result<T, Failure>) -> c_int {
    guard(|| {
        let out = deref_mut(out, "out")?;
        *out = std::ptr::null_mut();
        *out = Box::into_raw(Box::new(make()?));
        Ok(())
    })
}

/// Drop a handle made by [`create`]; NULL is accepted and does nothing.
///
/// # Safety
/// `p` is NULL or a handle from [`create`] of the same type, not used afterwards.
pub(crate) unsafe fn free<T>(p: *mut T) -> c_int {
    guard(|| {
        if !p.is_null() {
            drop(Box::from_raw(p));
        }
        Ok(())
    })
}

/// The message of the last failed call on this thread (`""` if none failed yet). The pointer stays
/// valid until the next failing call on the same thread; copy the text to keep it.
#[no_mangle]
pub extern "C" fn flyonic_last_error_message() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}
