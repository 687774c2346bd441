//! Rodrigues' formula for the rotation update of [`crate::sim::integrate::rigid_body_simple`]:
//! `exp([Ω]×) = I + S·a + S²·b` with `S = [Ω]×`, `n = ‖Ω‖`, `a = sin n / n`, `b = (1 − cos n)/n²`,
//! and the two ways of evaluating `a` and `b`.

use crate::sim::integrate::sincos::{rodrigues_series, sincos, SERIES_MAX_Z};
use crate::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// How [`crate::sim::integrate::rigid_body_simple`] evaluates `a = sin n / n` and `b = (1 − cos n)/n²` from
/// `z = n² = ‖Ω_W‖²`. Both are the original's formula; they differ only in rounding, by at most a
/// few units in the last place of `R1`'s entries (`tests/suite/rotation_coefficients.rs`), far inside
/// the parity tolerances. Env config key `rotation_coefficients`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RotationCoefficients {
    /// Default. For `z ≤ (π/4)²` (‖ω‖ ≤ 31 rad/s at Δt = 0.025): `a` and `b` as polynomials in `z`,
    /// the series of msun's sin/cos kernels (`1 + z·(S1 + z·r_s(z))` and `1/2 − r_c(z)`), each within
    /// 0.65 ulp of the exact value. No square root, no division, and no cancellation in `1 − cos n`.
    /// Larger angles are evaluated as [`Self::Quotient`].
    #[default]
    Series,
    /// The original's expression: `n = √z`, `sin n / n` and `(1 − cos n)/(n·n)`, with sin and cos
    /// from msun (`libm`), as builds up to commit 918ff3c computed it (bit for bit). For small
    /// `n`, `1 − cos n` cancels: the relative error of `b` grows like 2⁻⁵³/n² (2.9e-13 at
    /// `n = 0.01`); below `n = 2⁻²⁷·√2 ≈ 1.05e-8` `cos n` rounds to 1, so `b = 0` and the
    /// second-order term drops out, and just above it `b` has no correct digit (0.99 at 1.06e-8). The physics step is about 20 %
    /// slower than with `Series` (`docs/performance.md`).
    Quotient,
}

/// `(a, b) = (sin n / n, (1 − cos n)/n²)` for `z = n² > 0` (finite), evaluated as `how` says.
#[inline(always)]
pub fn rodrigues_coefficients(z: f64, how: RotationCoefficients) -> (f64, f64) {
    if how == RotationCoefficients::Series && z <= SERIES_MAX_Z {
        return rodrigues_series(z);
    }
    let n = z.sqrt();
    let (sin_n, cos_n) = sincos(n);
    (sin_n / n, (1.0 - cos_n) / (n * n))
}

/// `I + S·a + S²·b` with `S = [w]×`, written out entry by entry. Every entry sums the same
/// non-zero products in the same order as the full 3×3 products `S·S` (row · column, left to
/// right) and `I + S·a + S²·b` would, so the f64 result is identical; only the multiplications
/// by the structural zeros of `S` are skipped.
#[inline]
pub(super) fn rodrigues_matrix(w: &Vec3, a: f64, b: f64) -> Mat3 {
    let (x, y, z) = (w.x, w.y, w.z);
    // S = [0 −z y; z 0 −x; −y x 0]; S² row i · column j, skipping the zero terms.
    let s00 = -z * z - y * y;
    let s01 = y * x;
    let s02 = z * x;
    let s10 = x * y;
    let s11 = -z * z - x * x;
    let s12 = z * y;
    let s20 = x * z;
    let s21 = y * z;
    let s22 = -y * y - x * x;
    Mat3::new(
        1.0 + s00 * b,
        -z * a + s01 * b,
        y * a + s02 * b,
        z * a + s10 * b,
        1.0 + s11 * b,
        -x * a + s12 * b,
        -y * a + s20 * b,
        x * a + s21 * b,
        1.0 + s22 * b,
    )
}
