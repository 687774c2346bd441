//! Reference cases: the JSON exchange format between the Julia reference and this port
//! (docs/cases.md), their evaluation in Rust, and the comparison behind `flyonic replay`.
//!
//! A case file holds cases; a case names one Flyonic function ([`Function`]), its `params`, its
//! `input` and, optionally, the `expected` outputs some reference produced. The pipeline is
//!
//! ```text
//! text ──CaseFile::from_json_str──▶ CaseFile ──prepare──▶ CaseInput (+ expected Outputs)
//!      ──evaluate──▶ Outputs (Rust) ──compare (Tolerance)──▶ Report (per-function table)
//! ```
//!
//! * [`format`](mod@format): the file as written (every field kept, so a file round-trips unchanged);
//! * [`input`]: typed extraction with errors that name the case id and the field
//!   (`invalid case 'cf-03': input.pwm = [1,2,3]: expected 4 numbers, got 3`);
//! * [`eval`]: evaluation of a case with this crate's physics;
//! * [`compare`]: tolerances (`|got − want| ≤ atol + rtol·|want|`) and the replay report;
//! * [`random`]: the seeded random input-only case generator shared by the tests and
//!   `flyonic parity`.
//!
//! Indices in files are 1-based as in Flyonic (`segment`); the Rust API is 0-based and the
//! conversion happens in [`eval`] only.
//!
//! # Fields added to the format
//!
//! The format may be extended by adding fields; replay understands these optional ones:
//! * case or file `tolerance: {"rtol": r, "atol": a}` (either key may be left out): overrides the
//!   default tolerance of the function; a case's override wins over the file's;
//! * case `unchecked_outputs: ["progress"]`: outputs deliberately absent from `expected` (e.g. a
//!   recorded Julia output that printed only some of them); any other missing output is a failure;
//! * case `derivation` (string or list of strings): how a hand-derived `expected` was computed;
//!   kept, never read;
//! * file `input_source`: written by [`emit`] to keep the `source` of the inputs it filled in.
//!
//! # `env_rollout`
//!
//! Rollout cases are parsed and flown by [`rollout`] on the environments of [`crate::env`]
//! (reset, then one step per action row until the first `done`); random ones are drawn when
//! `RandomOptions::include_rollouts` is set (`flyonic parity --rollouts`).

pub mod compare;
pub mod eval;
pub mod format;
pub mod input;
pub mod pid_rollout;
pub mod random;
pub mod rollout;

pub use compare::{CaseOutcome, Failure, FailureKind, FunctionSummary, Report, Tolerance};
pub use eval::{evaluate, Output, Outputs};
pub use format::{Case, CaseFile, ToleranceOverride};
pub use input::{parse_expected, parse_input, prepare, CaseInput, Fields, Prepared};
pub use random::{random_cases, random_cases_with, RandomOptions};

use crate::error::{Error, Result};

/// The functions a case can name (`fn` in the file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Function {
    /// `crazyflie_model(pwm)` (docs/models.md).
    CrazyflieModel,
    /// `vtol_model(v_B, actions, param)` (docs/models.md).
    VtolModel,
    /// `MC_model(v_B, actions_PWM, param)` (docs/models.md).
    McModel,
    /// `vtol_add_wind(v_B, R_W, wind_W)` (docs/models.md).
    AddWind,
    /// `rigid_body_simple` (docs/integrators.md).
    RigidBodySimple,
    /// `rigid_body_quaternion` (docs/integrators.md).
    RigidBodyQuaternion,
    /// `calculate_progress` plus the environments' progress value (docs/paths.md).
    CalculateProgress,
    /// One environment rollout (docs/environments.md); not evaluated by this module yet.
    EnvRollout,
    /// The Crazyflie cascaded PID controller stepped through vehicle states ([`pid_rollout`]).
    CrazyfliePidRollout,
}

/// The kind of one output value, which decides how it is parsed and compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// One f64.
    Real,
    /// An integer, compared exactly.
    Int,
    /// A fixed-length f64 vector.
    Vector(usize),
    /// A fixed-shape f64 matrix, as rows.
    Matrix(usize, usize),
    /// An f64 list of any length (lengths must agree when compared).
    List,
    /// Rows of f64 of any count and width (all rows of one value equally wide).
    Rows,
    /// A list of booleans of any length, compared exactly.
    Bools,
}

impl Function {
    /// Every function, in table order.
    pub const ALL: [Function; 9] = [
        Function::CrazyflieModel,
        Function::VtolModel,
        Function::McModel,
        Function::AddWind,
        Function::RigidBodySimple,
        Function::RigidBodyQuaternion,
        Function::CalculateProgress,
        Function::EnvRollout,
        Function::CrazyfliePidRollout,
    ];

    /// The `fn` name used in case files.
    pub fn name(self) -> &'static str {
        match self {
            Function::CrazyflieModel => "crazyflie_model",
            Function::VtolModel => "vtol_model",
            Function::McModel => "mc_model",
            Function::AddWind => "add_wind",
            Function::RigidBodySimple => "rigid_body_simple",
            Function::RigidBodyQuaternion => "rigid_body_quaternion",
            Function::CalculateProgress => "calculate_progress",
            Function::EnvRollout => "env_rollout",
            Function::CrazyfliePidRollout => "crazyflie_pid_rollout",
        }
    }

    /// The function named `name` in a case file, if any.
    pub fn from_name(name: &str) -> Option<Function> {
        Function::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The comma-separated list of every `fn` name (for error messages).
    pub fn known_names() -> String {
        Function::ALL.map(Function::name).join(", ")
    }

    /// Whether this module can evaluate the function in Rust.
    pub fn is_supported(self) -> bool {
        true
    }

    /// The outputs of the function (the keys of `expected`), in the order of docs/cases.md.
    pub fn outputs(self) -> &'static [(&'static str, Kind)] {
        use Kind::*;
        match self {
            Function::CrazyflieModel | Function::VtolModel | Function::McModel => {
                &[("torque_B", Vector(3)), ("force_B", Vector(3))]
            }
            Function::AddWind => &[("v_B", Vector(3))],
            Function::RigidBodySimple => &[
                ("x_W", Vector(3)),
                ("v_B", Vector(3)),
                ("R_W", Matrix(3, 3)),
                ("omega_B", Vector(3)),
                ("t", Real),
            ],
            Function::RigidBodyQuaternion => &[
                ("x_W", Vector(3)),
                ("v_B", Vector(3)),
                ("q_W", Vector(4)),
                ("omega_B", Vector(3)),
                ("t", Real),
            ],
            Function::CalculateProgress => &[("segment", Int), ("projected", Vector(3)), ("progress", Real)],
            Function::EnvRollout => &[
                ("observations", Rows),
                ("rewards", List),
                ("dones", Bools),
                ("t_end", Real),
                ("reached", Bools),
            ],
            Function::CrazyfliePidRollout => &[("motors", Rows)],
        }
    }

    /// Default tolerance of docs/cases.md: single calls `rtol = 1e-12, atol = 1e-15`,
    /// rollouts `rtol = 1e-9, atol = 1e-12`.
    pub fn default_tolerance(self) -> Tolerance {
        match self {
            Function::EnvRollout => Tolerance {
                rtol: 1e-9,
                atol: 1e-12,
            },
            Function::CrazyfliePidRollout => Tolerance {
                rtol: 1e-9,
                atol: 1e-9,
            },
            _ => Tolerance {
                rtol: 1e-12,
                atol: 1e-15,
            },
        }
    }
}

impl std::fmt::Display for Function {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The tolerance that applies to `case` of `file` for function `f`: the case's `tolerance`, else
/// the file's, else [`Function::default_tolerance`]; a partial override keeps the other default.
pub fn tolerance_for(file: &CaseFile, case: &Case, f: Function) -> Tolerance {
    let mut tol = f.default_tolerance();
    for over in [&file.tolerance, &case.tolerance].into_iter().flatten() {
        if let Some(r) = over.rtol {
            tol.rtol = r;
        }
        if let Some(a) = over.atol {
            tol.atol = a;
        }
    }
    tol
}

/// Replay every case of `file`: evaluate it in Rust and compare with its `expected`, recording
/// the outcome in `report` under `origin` (the file name, for the failure list).
///
/// Every problem of one case is a failure of that case in the report, and the replay goes on with
/// the next: an unknown or unsupported function, a case without `expected` (absent or `null`), and
/// a malformed case (missing or ill-typed fields, wrong lengths, non-finite inputs, unknown params;
/// [`FailureKind::Invalid`], its message naming the case id and the field). Problems of the file
/// itself (JSON syntax, `format`, `version`, duplicate ids) are errors of [`CaseFile::from_json_str`],
/// before any case is replayed; this function itself does not fail at present.
pub fn replay(file: &CaseFile, origin: &str, report: &mut Report) -> Result<()> {
    for case in &file.cases {
        let outcome = replay_case(file, case)
            .unwrap_or_else(|e| CaseOutcome::invalid(case.fn_name.clone(), e.to_string()));
        report.record(origin, &case.id, outcome);
    }
    Ok(())
}

/// The outcome of one case of `file`; an error when it cannot be read or evaluated.
fn replay_case(file: &CaseFile, case: &Case) -> Result<CaseOutcome> {
    Ok(match prepare(case)? {
        Prepared::UnknownFunction(name) => CaseOutcome::unknown(name),
        Prepared::Unsupported(f) => CaseOutcome::unsupported(f),
        Prepared::Ready {
            function,
            input,
            expected,
        } => match expected {
            None => CaseOutcome::missing_expected(function),
            Some(want) => {
                let got = evaluate(&input).map_err(|e| in_case(&case.id, e))?;
                let tol = tolerance_for(file, case, function);
                compare::compare(function, &got, &want, tol, case.unchecked())
            }
        },
    })
}

/// Options of [`emit`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EmitOptions {
    /// Leave cases of unsupported functions without `expected` instead of failing.
    pub skip_unsupported: bool,
}

/// A copy of the input-only `file` with every case's `expected` filled in by this crate.
///
/// Every other field is kept unchanged; `source` names this implementation and the former
/// `source` moves to `input_source`; non-finite outputs are written as `"NaN"`, `"inf"`, `"-inf"`.
/// Errors: a case that already has `expected` (emit never overwrites a reference), an unknown
/// function, an unsupported one (unless `skip_unsupported`), or malformed input.
pub fn emit(file: &CaseFile, opt: EmitOptions) -> Result<CaseFile> {
    let mut out = file.clone();
    for case in &mut out.cases {
        if case.expected.is_some() {
            return Err(Error::invalid(
                format!("case '{}': expected", case.id),
                "present",
                "--emit fills in input-only files and never overwrites expected values",
            ));
        }
        match prepare(case)? {
            Prepared::UnknownFunction(name) => {
                return Err(Error::invalid(
                    format!("case '{}': fn", case.id),
                    format!("'{name}'"),
                    format!("unknown function (known: {})", Function::known_names()),
                ))
            }
            Prepared::Unsupported(f) => {
                if !opt.skip_unsupported {
                    return Err(Error::invalid(
                        format!("case '{}': fn", case.id),
                        f.name(),
                        "not supported by the Rust implementation yet (use --skip-unsupported to leave \
                         these cases input-only)",
                    ));
                }
            }
            Prepared::Ready { input, .. } => {
                let got = evaluate(&input).map_err(|e| in_case(&case.id, e))?;
                case.expected = Some(got.to_json());
            }
        }
    }
    let previous = out.source.take();
    out.source = Some(rust_source());
    if let Some(prev) = previous {
        out.extra
            .insert("input_source".into(), serde_json::Value::String(prev));
    }
    Ok(out)
}

/// The `source` string for values produced by this crate.
pub fn rust_source() -> String {
    format!(
        "flyonic-rs {} (the Rust implementation, `flyonic replay --emit`)",
        env!("CARGO_PKG_VERSION")
    )
}

/// Prefix an error with the case it happened in (if it does not name it already).
fn in_case(id: &str, e: Error) -> Error {
    match e {
        Error::Invalid {
            field,
            value,
            allowed,
        } if !field.starts_with("case '") => Error::Invalid {
            field: format!("case '{id}': {field}"),
            value,
            allowed,
        },
        Error::Other(m) if !m.starts_with("case '") => Error::Other(format!("case '{id}': {m}")),
        other => other,
    }
}
