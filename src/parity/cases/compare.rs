//! Comparison of Rust outputs with `expected` and the replay report.
//!
//! A real value matches when `|got − want| ≤ atol + rtol·|want|` (every component); integers,
//! booleans and list lengths must be equal. The report keeps, per function, the number of cases,
//! the largest absolute error `|got − want|`, the largest relative error `|got − want| / |want|`
//! (over components with `want ≠ 0`) and the failures, and lists each failing case with its first
//! mismatching field.

use crate::parity::cases::eval::{Output, Outputs};
use crate::parity::cases::Function;
use std::fmt::Write as _;

/// A tolerance `|got − want| ≤ atol + rtol·|want|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Relative part.
    pub rtol: f64,
    /// Absolute part.
    pub atol: f64,
}

impl Tolerance {
    /// The largest accepted `|got − want|`: `atol + rtol·|want|`.
    pub fn allowed(&self, want: f64) -> f64 {
        self.atol + self.rtol * want.abs()
    }

    /// `|got − want| ≤ atol + rtol·|want|` (false if `got` is NaN) for a finite `want`; a
    /// non-finite `want` accepts only the same non-finite value (NaN any NaN, ±∞ the same ∞).
    pub fn accepts(&self, got: f64, want: f64) -> bool {
        if !want.is_finite() {
            return got == want || (got.is_nan() && want.is_nan());
        }
        (got - want).abs() <= self.allowed(want)
    }
}

/// Why a case failed.
#[derive(Debug, Clone, PartialEq)]
pub enum FailureKind {
    /// A value differs: `field` is the first mismatching component (0-based indices).
    Mismatch {
        /// E.g. `R_W[1][2]` or `segment` or `rewards (length)`.
        field: String,
        /// The Rust value.
        got: String,
        /// The expected value.
        want: String,
        /// Error and allowed error, or what differs.
        detail: String,
    },
    /// An output absent from `expected` and not listed in `unchecked_outputs`.
    MissingOutput {
        /// The output.
        field: String,
    },
    /// `fn` names no known function.
    UnknownFunction,
    /// A known function the Rust implementation does not support yet.
    Unsupported,
    /// The case has no `expected` (an input-only case).
    NoExpected,
    /// The case could not be read or evaluated (a missing or ill-typed field, a wrong length, an
    /// unknown param); the message names the case id and the field.
    Invalid {
        /// The error.
        message: String,
    },
}

/// The result of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseOutcome {
    /// The `fn` name.
    pub fn_name: String,
    /// Largest `|got − want|` over the real components compared (0 if none).
    pub max_abs: f64,
    /// Largest `|got − want| / |want|` over the real components with `want ≠ 0` (0 if none).
    pub max_rel: f64,
    /// The first failure, if any.
    pub failure: Option<FailureKind>,
}

impl CaseOutcome {
    fn failed(fn_name: impl Into<String>, kind: FailureKind) -> Self {
        CaseOutcome {
            fn_name: fn_name.into(),
            max_abs: 0.0,
            max_rel: 0.0,
            failure: Some(kind),
        }
    }
    /// A case whose `fn` is unknown.
    pub fn unknown(fn_name: impl Into<String>) -> Self {
        Self::failed(fn_name, FailureKind::UnknownFunction)
    }
    /// A case of a function not supported yet.
    pub fn unsupported(f: Function) -> Self {
        Self::failed(f.name(), FailureKind::Unsupported)
    }
    /// A case without `expected`.
    pub fn missing_expected(f: Function) -> Self {
        Self::failed(f.name(), FailureKind::NoExpected)
    }
    /// A case that could not be read or evaluated.
    pub fn invalid(fn_name: impl Into<String>, message: impl Into<String>) -> Self {
        Self::failed(
            fn_name,
            FailureKind::Invalid {
                message: message.into(),
            },
        )
    }
}

struct Stats {
    max_abs: f64,
    max_rel: f64,
    failure: Option<FailureKind>,
}

impl Stats {
    fn fail(&mut self, kind: FailureKind) {
        if self.failure.is_none() {
            self.failure = Some(kind);
        }
    }

    fn mismatch(&mut self, field: String, got: String, want: String, detail: String) {
        self.fail(FailureKind::Mismatch {
            field,
            got,
            want,
            detail,
        });
    }

    fn real(&mut self, field: impl FnOnce() -> String, got: f64, want: f64, tol: Tolerance) {
        let accepted = tol.accepts(got, want);
        let abs = match (got - want).abs() {
            // An identical non-finite pair (∞ − ∞ and NaN − NaN are NaN) differs by nothing.
            _ if accepted && !want.is_finite() => 0.0,
            d if d.is_nan() => f64::INFINITY,
            d => d,
        };
        self.max_abs = self.max_abs.max(abs);
        if want != 0.0 && want.is_finite() {
            self.max_rel = self.max_rel.max(abs / want.abs());
        }
        if !accepted {
            self.mismatch(
                field(),
                format!("{got:?}"),
                format!("{want:?}"),
                format!("|got - want| = {abs:.3e} > allowed {:.3e}", tol.allowed(want)),
            );
        }
    }

    fn length(&mut self, field: &str, got: usize, want: usize) -> bool {
        if got != want {
            self.mismatch(
                format!("{field} (length)"),
                got.to_string(),
                want.to_string(),
                "list lengths must be equal".into(),
            );
        }
        got == want
    }

    fn reals(&mut self, field: &str, got: &[f64], want: &[f64], tol: Tolerance) {
        if self.length(field, got.len(), want.len()) {
            for (i, (g, w)) in got.iter().zip(want).enumerate() {
                self.real(|| format!("{field}[{i}]"), *g, *w, tol);
            }
        }
    }
}

/// Compare the Rust outputs `got` of a case of `f` with `want` at `tol`. Every output must be in
/// `want` unless named in `unchecked`.
pub fn compare(
    f: Function,
    got: &Outputs,
    want: &Outputs,
    tol: Tolerance,
    unchecked: &[String],
) -> CaseOutcome {
    let mut s = Stats {
        max_abs: 0.0,
        max_rel: 0.0,
        failure: None,
    };
    for (name, g) in got.iter() {
        let Some(w) = want.get(name) else {
            if !unchecked.iter().any(|u| u == name) {
                s.fail(FailureKind::MissingOutput { field: name.into() });
            }
            continue;
        };
        match (g, w) {
            (Output::Real(g), Output::Real(w)) => s.real(|| name.to_string(), *g, *w, tol),
            (Output::Int(g), Output::Int(w)) => {
                if g != w {
                    s.mismatch(
                        name.into(),
                        g.to_string(),
                        w.to_string(),
                        "integers must be equal".into(),
                    );
                }
            }
            (Output::Vector(g), Output::Vector(w)) => s.reals(name, g, w, tol),
            (Output::Matrix(g), Output::Matrix(w)) => {
                if s.length(name, g.len(), w.len()) {
                    for (i, (gr, wr)) in g.iter().zip(w).enumerate() {
                        s.reals(&format!("{name}[{i}]"), gr, wr, tol);
                    }
                }
            }
            (Output::Bools(g), Output::Bools(w)) => {
                if s.length(name, g.len(), w.len()) {
                    if let Some(i) = g.iter().zip(w).position(|(a, b)| a != b) {
                        s.mismatch(
                            format!("{name}[{i}]"),
                            g[i].to_string(),
                            w[i].to_string(),
                            "booleans must be equal".into(),
                        );
                    }
                }
            }
            (g, w) => s.mismatch(
                name.into(),
                format!("{g:?}"),
                format!("{w:?}"),
                "values of different kinds".into(),
            ),
        }
    }
    CaseOutcome {
        fn_name: f.name().into(),
        max_abs: s.max_abs,
        max_rel: s.max_rel,
        failure: s.failure,
    }
}

/// One row of the replay table.
#[derive(Debug, Clone, PartialEq)]
pub struct FunctionSummary {
    /// The `fn` name.
    pub fn_name: String,
    /// Cases replayed.
    pub cases: usize,
    /// Largest absolute error over its cases.
    pub max_abs: f64,
    /// Largest relative error over its cases.
    pub max_rel: f64,
    /// Failed cases (mismatch, missing output or expected, unknown function, invalid case).
    pub failures: usize,
    /// Cases of a function not supported yet.
    pub unsupported: usize,
}

/// One failing case.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// The file (or other origin) of the case.
    pub origin: String,
    /// The case id.
    pub case_id: String,
    /// The `fn` name.
    pub fn_name: String,
    /// What failed.
    pub kind: FailureKind,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: case '{}' ({}): ", self.origin, self.case_id, self.fn_name)?;
        match &self.kind {
            FailureKind::Mismatch {
                field,
                got,
                want,
                detail,
            } => write!(f, "{field}: got {got}, want {want} ({detail})"),
            FailureKind::MissingOutput { field } => write!(
                f,
                "expected.{field}: missing (list it in `unchecked_outputs` if it is deliberately not recorded)"
            ),
            FailureKind::UnknownFunction => write!(
                f,
                "fn: unknown function '{}' (known: {})",
                self.fn_name,
                Function::known_names()
            ),
            FailureKind::Unsupported => write!(
                f,
                "fn: {} is not supported by the Rust implementation yet (--skip-unsupported skips it)",
                self.fn_name
            ),
            FailureKind::NoExpected => write!(
                f,
                "expected: missing (an input-only case; fill it in with `flyonic replay --emit OUT FILE`)"
            ),
            FailureKind::Invalid { message } => write!(f, "{message}"),
        }
    }
}

/// The outcome of a replay: one [`FunctionSummary`] per function and every [`Failure`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    /// Rows, in order of first appearance (sorted by [`Function::ALL`] in [`Report::table`]).
    pub rows: Vec<FunctionSummary>,
    /// Failing cases (unsupported ones included), in replay order.
    pub failures: Vec<Failure>,
}

impl Report {
    /// An empty report.
    pub fn new() -> Self {
        Report::default()
    }

    /// Add the outcome of case `case_id` of `origin`.
    pub fn record(&mut self, origin: &str, case_id: &str, outcome: CaseOutcome) {
        let row = match self.rows.iter().position(|r| r.fn_name == outcome.fn_name) {
            Some(i) => &mut self.rows[i],
            None => {
                self.rows.push(FunctionSummary {
                    fn_name: outcome.fn_name.clone(),
                    cases: 0,
                    max_abs: 0.0,
                    max_rel: 0.0,
                    failures: 0,
                    unsupported: 0,
                });
                self.rows.last_mut().expect("just pushed")
            }
        };
        row.cases += 1;
        row.max_abs = row.max_abs.max(outcome.max_abs);
        row.max_rel = row.max_rel.max(outcome.max_rel);
        if let Some(kind) = outcome.failure {
            if kind == FailureKind::Unsupported {
                row.unsupported += 1;
            } else {
                row.failures += 1;
            }
            self.failures.push(Failure {
                origin: origin.into(),
                case_id: case_id.into(),
                fn_name: outcome.fn_name,
                kind,
            });
        }
    }

    /// Cases replayed.
    pub fn cases(&self) -> usize {
        self.rows.iter().map(|r| r.cases).sum()
    }

    /// Failed cases, unsupported ones not counted.
    pub fn failed(&self) -> usize {
        self.rows.iter().map(|r| r.failures).sum()
    }

    /// Cases of unsupported functions.
    pub fn unsupported(&self) -> usize {
        self.rows.iter().map(|r| r.unsupported).sum()
    }

    /// Cases compared with their `expected` (replayed, unsupported ones not counted).
    pub fn compared(&self) -> usize {
        self.cases() - self.unsupported()
    }

    /// At least one case compared, no failure, and no unsupported case unless
    /// `skip_unsupported`. A report that compared nothing fails: `flyonic parity` drops the cases
    /// the checkout cannot evaluate, and a run that dropped every one proves nothing.
    pub fn passed(&self, skip_unsupported: bool) -> bool {
        self.compared() > 0 && self.failed() == 0 && (skip_unsupported || self.unsupported() == 0)
    }

    /// The per-function table, then one line per failing case, then a verdict line.
    pub fn table(&self, skip_unsupported: bool) -> String {
        let mut rows: Vec<&FunctionSummary> = self.rows.iter().collect();
        let rank = |name: &str| {
            Function::from_name(name)
                .and_then(|f| Function::ALL.iter().position(|g| *g == f))
                .unwrap_or(Function::ALL.len())
        };
        rows.sort_by_key(|r| rank(&r.fn_name));
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<24} {:>6} {:>12} {:>12} {:>9} {:>12}",
            "function", "cases", "max abs err", "max rel err", "failures", "unsupported"
        );
        for r in rows {
            let label = if Function::from_name(&r.fn_name).is_some() {
                r.fn_name.clone()
            } else {
                format!("{} (unknown)", r.fn_name)
            };
            let _ = writeln!(
                s,
                "{:<24} {:>6} {:>12.3e} {:>12.3e} {:>9} {:>12}",
                label, r.cases, r.max_abs, r.max_rel, r.failures, r.unsupported
            );
        }
        for f in &self.failures {
            let tag = match f.kind {
                FailureKind::Unsupported if skip_unsupported => "SKIP",
                FailureKind::Unsupported => "UNSUPPORTED",
                _ => "FAIL",
            };
            let _ = writeln!(s, "{tag} {f}");
        }
        let (n, failed, unsupported) = (self.cases(), self.failed(), self.unsupported());
        if self.compared() == 0 {
            let _ = writeln!(
                s,
                "FAILED: no case was compared ({n} replayed, {unsupported} of them unsupported)"
            );
        } else if self.passed(skip_unsupported) {
            let skipped = if unsupported > 0 {
                format!(" ({unsupported} unsupported skipped)")
            } else {
                String::new()
            };
            let _ = writeln!(s, "ok: {} of {n} cases passed{skipped}", self.compared());
        } else {
            let _ = writeln!(
                s,
                "FAILED: {failed} of {n} cases failed, {unsupported} unsupported (indices are 0-based)"
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerance_is_atol_plus_rtol_times_want() {
        let t = Tolerance {
            rtol: 1e-12,
            atol: 1e-15,
        };
        // allowed = 1e-15 + 1e-12·2 = 2.001e-12
        assert!(t.accepts(2.0 + 2.0e-12, 2.0));
        assert!(!t.accepts(2.0 + 2.1e-12, 2.0));
        assert!(t.accepts(5e-16, 0.0));
        assert!(!t.accepts(2e-15, 0.0));
        assert!(!t.accepts(f64::NAN, 0.0));
    }

    #[test]
    fn first_mismatch_and_stats_are_reported() {
        let mut got = Outputs::new();
        got.push("segment", Output::Int(2));
        got.push("projected", Output::Vector(vec![1.0, 2.0, 3.0]));
        got.push("progress", Output::Real(4.0));
        let mut want = Outputs::new();
        want.push("segment", Output::Int(2));
        want.push("projected", Output::Vector(vec![1.0, 2.5, 3.0]));
        let t = Function::CalculateProgress.default_tolerance();
        let unchecked = ["progress".to_string()];
        let o = compare(Function::CalculateProgress, &got, &want, t, &unchecked);
        assert_eq!(o.max_abs, 0.5);
        assert_eq!(o.max_rel, 0.2);
        match o.failure {
            Some(FailureKind::Mismatch { field, .. }) => assert_eq!(field, "projected[1]"),
            other => panic!("{other:?}"),
        }
        let o = compare(Function::CalculateProgress, &got, &want, t, &[]);
        assert!(matches!(o.failure, Some(FailureKind::Mismatch { .. })));
        want = got.clone();
        let o = compare(Function::CalculateProgress, &got, &want, t, &[]);
        assert_eq!(o.failure, None);
    }
}
