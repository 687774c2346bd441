//! The jlrs bridge to the original Julia Flyonic, for step-by-step parity checks (feature `julia`).
//!
//! The bridge starts Julia inside this process (the jlrs *local* runtime), loads the harness
//! module `FlyonicHarness` from `<harness_dir>/src/FlyonicHarness.jl`, lets it `include` a
//! Flyonic checkout, and then passes only strings across: one case as a JSON object goes in
//! (format: docs/cases.md), the JSON of its `expected` object comes back. All numerics stay on
//! the Julia side, so nothing is converted between Julia and Rust values but `String`s.
//!
//! # Building with Julia
//!
//! jlrs 0.23 supports Julia **1.10, 1.11 and 1.12**. It has no Julia version features: the
//! build scripts of `jl-sys`/`jlrs-sys` find the installed Julia, read its version and link
//! `libjulia`. Julia is found through `which julia` (`$(which julia)/../include/julia/julia.h`
//! and `$(which julia)/../lib/libjulia.so` must exist), or, overriding that, through
//! `JLRS_JULIA_DIR` set to the `julia-x.y.z` folder of an official binary release (juliaup's
//! `julia` launcher is not a Julia folder; point `JLRS_JULIA_DIR` at the real installation or use
//! `jlrs-launcher`). On Linux:
//!
//! ```text
//! export JLRS_JULIA_DIR=$HOME/julia-1.11.5
//! export LD_LIBRARY_PATH=$JLRS_JULIA_DIR/lib:$LD_LIBRARY_PATH   # libjulia.so at run time
//! RUSTFLAGS="-Clink-arg=-rdynamic" cargo build --release --features julia
//! ```
//!
//! (`DYLD_LIBRARY_PATH` on macOS; `-rdynamic` is what jlrs recommends for embedders, Julia's
//! generated code runs slowly without it.) Without a Julia install the bridge can still be
//! type-checked: `DOCS_RS=1 cargo check --features julia` makes the build scripts skip detection
//! and linking (the result cannot be run).
//!
//! # Running
//!
//! At start jlrs loads its helper package `JlrsCore`; if it is not installed in the default
//! environment it is installed with `Pkg` (network needed once; `JLRS_CORE_NO_INSTALL=1` forbids
//! this, `JLRS_CORE_VERSION=x.y.z` pins it). If JlrsCore can be neither loaded nor installed,
//! jlrs prints Julia's error and panics: Julia is unusable then anyway. The harness project
//! (`<harness_dir>/Project.toml`) is activated with `Pkg.activate`; its dependencies must be
//! installed beforehand, once: `julia --project=<harness_dir> -e 'using Pkg; Pkg.instantiate()'`.
//!
//! Julia can be started once per process: after [`with_julia`] returns (or a [`JuliaSession`] is
//! dropped), Julia has shut down and a second start fails with an error. Julia runs on the calling
//! thread, so a session cannot be sent to another thread.

use std::path::{Path, PathBuf};

use jlrs::error::JlrsError;
use jlrs::prelude::*;
use jlrs::runtime::handle::local_handle::LocalHandle;

use crate::{Error, Result};

/// Julia code evaluated once in `Main`: a function that activates the harness project silently.
/// The path travels as a Julia `String` argument, never spliced into code.
const ACTIVATE_FN: &str = "import Pkg\n(dir::AbstractString) -> (Pkg.activate(dir; io = devnull); nothing)";

/// Name of the harness module, defined in `Main` by including [`HARNESS_FILE`].
const HARNESS_MODULE: &str = "FlyonicHarness";

/// The harness file, relative to the harness directory.
const HARNESS_FILE: &str = "src/FlyonicHarness.jl";

/// A running Julia with `FlyonicHarness` and a Flyonic checkout loaded.
///
/// Created by [`JuliaSession::start`] (or inside [`with_julia`]); Julia shuts down when it is
/// dropped. Every call runs in Julia's newest world, so functions defined by the included files are
/// visible without `invokelatest`.
pub struct JuliaSession {
    handle: LocalHandle,
}

impl std::fmt::Debug for JuliaSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JuliaSession").finish_non_exhaustive()
    }
}

/// Start Julia, load the harness and Flyonic (see [`JuliaSession::start`]), run `f` with the
/// session, then shut Julia down. Returns what `f` returns, or the first error.
///
/// Julia can be started once per process, so call this once and do all Julia work inside `f`.
pub fn with_julia<T>(
    harness_dir: &Path,
    flyonic_dir: &Path,
    f: impl FnOnce(&mut JuliaSession) -> Result<T>,
) -> Result<T> {
    let mut session = JuliaSession::start(harness_dir, flyonic_dir)?;
    f(&mut session)
}

impl JuliaSession {
    /// Start Julia on this thread and load the parity harness:
    /// 1. `Pkg.activate(harness_dir; io = devnull)` (the harness project's environment);
    /// 2. `include("<harness_dir>/src/FlyonicHarness.jl")` in `Main`, which defines module
    ///    `FlyonicHarness`;
    /// 3. `FlyonicHarness.load_flyonic!(flyonic_dir)`, which includes the Flyonic checkout.
    ///
    /// Both directories are made absolute first (so `Pkg.activate` never mistakes a relative path
    /// for a package name). Errors: a directory or the harness file missing ([`Error::Io`]), a
    /// path that is not UTF-8 ([`Error::Invalid`]), Julia already started in this process, or any
    /// Julia exception (`Error::Other("Julia: <showerror text>")`).
    pub fn start(harness_dir: &Path, flyonic_dir: &Path) -> Result<Self> {
        let harness_dir = absolute_dir(harness_dir)?;
        let flyonic_dir = absolute_dir(flyonic_dir)?;
        let harness_file = harness_dir.join(HARNESS_FILE);
        if !harness_file.is_file() {
            return Err(Error::io(
                &harness_file,
                std::io::Error::new(std::io::ErrorKind::NotFound, "harness file not found"),
            ));
        }
        let harness_dir = utf8("julia harness directory", &harness_dir)?;
        let flyonic_dir = utf8("Flyonic directory", &flyonic_dir)?;

        // One thread: parity checks need no parallelism, and results then match a plain `julia`.
        let handle = Builder::new()
            .n_threads(1)
            .start_local()
            .map_err(|e| from_jlrs(&e))?;
        let session = JuliaSession { handle };
        session.activate(harness_dir)?;
        // Safety: the harness file is project code written to be included; `include` catches
        // any exception it throws and jlrs turns it into an error.
        unsafe { session.handle.include(&harness_file) }
            .map_err(|e| context(&format!("including {}", harness_file.display()), from_jlrs(&e)))?;
        session
            .call_harness("load_flyonic!", Some(flyonic_dir))
            .map_err(|e| {
                context(
                    &format!("loading Flyonic from {flyonic_dir} (FlyonicHarness.load_flyonic!)"),
                    e,
                )
            })?;
        Ok(session)
    }

    /// Who produces the expected values: `FlyonicHarness.source_string()`, e.g.
    /// `"Julia 1.11.5, Flyonic rl-min-time-flight@<commit>"`, for the case file's `source`.
    pub fn source(&mut self) -> Result<String> {
        self.call_harness("source_string", None)?.ok_or_else(|| {
            Error::Other("Julia: FlyonicHarness.source_string() did not return a String".into())
        })
    }

    /// Evaluate one case in Julia: `FlyonicHarness.evaluate_case_json(case_json)`.
    ///
    /// `case_json` is one case object of docs/cases.md (`id`, `fn`, `params`, `input`; an
    /// `expected` present is ignored by the harness); returns the JSON text of the `expected`
    /// object Flyonic produces. A case the harness rejects or that throws in Flyonic becomes
    /// `Error::Other("Julia: <case id>: ...")`.
    pub fn evaluate_case_json(&mut self, case_json: &str) -> Result<String> {
        self.call_harness("evaluate_case_json", Some(case_json))?
            .ok_or_else(|| {
                Error::Other("Julia: FlyonicHarness.evaluate_case_json did not return a String".into())
            })
    }

    /// Activate the harness project: evaluate [`ACTIVATE_FN`] and call it with `dir`.
    fn activate(&self, dir: &str) -> Result<()> {
        self.handle
            .local_scope::<_, 3>(|mut frame| {
                // Safety: ACTIVATE_FN only imports Pkg and defines an anonymous function; calling it
                // activates an environment, which touches no memory that Rust holds.
                unsafe {
                    let activate = Value::eval_string(&mut frame, ACTIVATE_FN).map_err(exception)?;
                    let dir_jl = JuliaString::new(&mut frame, dir).as_value();
                    activate.call(&mut frame, [dir_jl]).map_err(exception)?;
                }
                Ok(())
            })
            .map_err(|e| context(&format!("activating the Julia project {dir}"), e))
    }

    /// Call `Main.FlyonicHarness.<name>(arg?)`. Returns the result if it is a Julia `String`,
    /// `None` for any other result; a thrown exception becomes `Error::Other("Julia: ...")`.
    fn call_harness(&self, name: &str, arg: Option<&str>) -> Result<Option<String>> {
        // Roots: the module, the function, the argument, the result.
        self.handle.local_scope::<_, 4>(|mut frame| {
            let harness = Module::main(&frame)
                .submodule(&mut frame, HARNESS_MODULE)
                .map_err(|e| from_jlrs(&e))?;
            let func = harness.global(&mut frame, name).map_err(|e| from_jlrs(&e))?;
            // Safety: the harness functions take and return plain strings; they neither use
            // threads nor touch memory that Rust holds. Exceptions are caught by `call`.
            let result = unsafe {
                match arg {
                    Some(text) => {
                        let text_jl = JuliaString::new(&mut frame, text).as_value();
                        func.call(&mut frame, [text_jl])
                    }
                    None => func.call(&mut frame, [] as [Value; 0]),
                }
            }
            .map_err(exception)?;
            if !result.is::<JuliaString>() {
                return Ok(None);
            }
            match result.unbox::<String>().map_err(|e| from_jlrs(&e))? {
                Ok(text) => Ok(Some(text)),
                Err(_bytes) => Err(Error::Other(format!(
                    "Julia: FlyonicHarness.{name} returned a String that is not valid UTF-8"
                ))),
            }
        })
    }
}

/// A thrown Julia exception → `Error::Other("Julia: <sprint(showerror, e)>")`.
fn exception(e: Value<'_, '_>) -> Error {
    Error::Other(format!(
        "Julia: {}",
        e.error_string_or("<the exception could not be shown>")
    ))
}

/// A jlrs error → `Error::Other("Julia: ...")`; for a caught exception the message is the text of
/// `showerror`, without jlrs's `Exception:` prefix.
fn from_jlrs(e: &JlrsError) -> Error {
    match e {
        JlrsError::Exception(exc) => Error::Other(format!("Julia: {}", exc.get_message())),
        other => Error::Other(format!("Julia: {other}")),
    }
}

/// Say what the bridge was doing when `e` happened: `Julia: <doing>: <message>`.
fn context(doing: &str, e: Error) -> Error {
    match e {
        Error::Other(message) => {
            let message = message.strip_prefix("Julia: ").unwrap_or(&message);
            Error::Other(format!("Julia: {doing}: {message}"))
        }
        other => other,
    }
}

/// `dir` made absolute and checked to be a directory.
fn absolute_dir(dir: &Path) -> Result<PathBuf> {
    let abs = std::fs::canonicalize(dir).map_err(|e| Error::io(dir, e))?;
    if abs.is_dir() {
        Ok(abs)
    } else {
        Err(Error::io(
            dir,
            std::io::Error::new(std::io::ErrorKind::NotADirectory, "not a directory"),
        ))
    }
}

/// `path` as UTF-8 (Julia strings given to Julia functions are UTF-8 here).
fn utf8<'p>(field: &str, path: &'p Path) -> Result<&'p str> {
    path.to_str()
        .ok_or_else(|| Error::invalid(field, path.display(), "must be valid UTF-8"))
}
