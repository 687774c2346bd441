//! FreeBSD msun's sin/cos kernel polynomials, inlined into the integrator's rotation update, used
//! two ways (see [`crate::sim::integrate::RotationCoefficients`]):
//!
//! * [`rodrigues_series`] (the default): `sin n / n` and `(1 − cos n)/n²` straight from `z = n²`. The
//!   kernels are `sin n = n + z·n·(S1 + z·r_s(z))` and `cos n = 1 − z/2 + z·r_c(z)`, so
//!   `sin n / n = 1 + z·(S1 + z·r_s(z))` and `(1 − cos n)/n² = 1/2 − r_c(z)`: no square root, no
//!   division and no cancellation in `1 − cos n`.
//! * [`sincos`] (`RotationCoefficients::Quotient`, the original's expression): `sin n` and `cos n`
//!   themselves. For `|n| ≲ π/4` (high word ≤ `0x3fe921fb`, as in libm) this evaluates msun's
//!   `__kernel_sin(n, 0, 0)` and `__kernel_cos(n, 0)` in their exact operation order, which is what
//!   `libm::sincos` (the `libm` crate, a Rust port of musl/msun) returns in that range, bit for bit;
//!   every other argument goes to `libm::sincos` itself. Written here only because `libm::sincos` is
//!   not inlined: the call makes the integrator spill every live xmm register around it (measured:
//!   about 15 % of the physics step; see `docs/performance.md`).
//!
//! The rotation angle of a step is `n = ‖Ω‖ = ‖ω̄‖·Δt`, almost always well below π/4 (‖ω‖ < 31 rad/s
//! at Δt = 0.025), the kernels' range.
//!
//! The coefficients and the evaluation order are FreeBSD msun's `k_sin.c` / `k_cos.c`, whose notice
//! reads:
//!
//! ```text
//! Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
//!
//! Developed at SunPro, a Sun Microsystems, Inc. business.
//! Permission to use, copy, modify, and distribute this
//! software is freely granted, provided that this notice
//! is preserved.
//! ```

const S1: f64 = f64::from_bits(0xBFC55555_55555549); // -1.66666666666666324348e-1
const S2: f64 = f64::from_bits(0x3F811111_1110F8A6); // 8.33333333332248946124e-3
const S3: f64 = f64::from_bits(0xBF2A01A0_19C161D5); // -1.98412698298579493134e-4
const S4: f64 = f64::from_bits(0x3EC71DE3_57B1FE7D); // 2.75573137070700676789e-6
const S5: f64 = f64::from_bits(0xBE5AE5E6_8A2B9CEB); // -2.50507602534068634195e-8
const S6: f64 = f64::from_bits(0x3DE5D93A_5ACFD57C); // 1.58969099521155010221e-10
const C1: f64 = f64::from_bits(0x3FA55555_5555554C); // 4.16666666666666019037e-2
const C2: f64 = f64::from_bits(0xBF56C16C_16C15177); // -1.38888888888741095749e-3
const C3: f64 = f64::from_bits(0x3EFA01A0_19CB1590); // 2.48015872894767294178e-5
const C4: f64 = f64::from_bits(0xBE927E4F_809C52AD); // -2.75573143513906633035e-7
const C5: f64 = f64::from_bits(0x3E21EE9E_BDB4B1C4); // 2.08757232129817482790e-9
const C6: f64 = f64::from_bits(0xBDA8FAE9_BE8838D4); // -1.13596475577881948265e-11

/// Largest `z = n²` of [`rodrigues_series`]: `(π/4)²`, the kernels' range.
pub(super) const SERIES_MAX_Z: f64 = std::f64::consts::FRAC_PI_4 * std::f64::consts::FRAC_PI_4;

/// `(sin n / n, (1 − cos n)/n²)` from `z = n²`, for `0 ≤ z ≤ (π/4)²`, with `w = z²`:
///
/// ```text
/// sin n / n      = 1 + z·(S1 + z·(S2 + z(S3 + z·S4) + z·w(S5 + z·S6)))
/// (1 − cos n)/n² = 1/2 − (z(C1 + z(C2 + z·C3)) + w²(C4 + z(C5 + z·C6)))
/// ```
///
/// Within 0.65 ulp of the exact values on `[1e-20, (π/4)²]` (measured against 50-digit mpmath:
/// at most 0.646 ulp for `sin n / n` and 0.607 ulp for `(1 − cos n)/n²` over 60 000 points; checked
/// at 23 of them in `tests/suite/rotation_coefficients.rs`). `1 − cos n` divided by `n²` in f64 is off
/// by up to ~1e12 ulp at small `n`, where it cancels.
#[inline(always)]
pub(super) fn rodrigues_series(z: f64) -> (f64, f64) {
    let w = z * z;
    let r_s = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let r_c = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    (1.0 + z * (S1 + z * r_s), 0.5 - r_c)
}

/// `(sin n, cos n)`, bit-identical to `libm::sincos(n)` for every f64 `n`.
///
/// For `2⁻²⁷·√2 ≤ |n| ≲ π/4`, with `z = n²`, `w = z²`, `h = z/2`:
/// `sin n = n + z·n·(S1 + z·(S2 + z(S3 + z·S4) + z·w(S5 + z·S6)))`,
/// `cos n = (1 − h) + (((1 − (1 − h)) − h) + z·(z(C1 + z(C2 + z·C3)) + w²(C4 + z(C5 + z·C6))))`;
/// below that `(n, 1)`.
#[inline(always)]
pub(crate) fn sincos(n: f64) -> (f64, f64) {
    let ix = ((n.to_bits() >> 32) as u32) & 0x7fff_ffff;
    if ix > 0x3fe9_21fb {
        return libm::sincos(n);
    }
    if ix < 0x3e46_a09e {
        return (n, 1.0);
    }
    let z = n * n;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * n;
    let sin = n + v * (S1 + z * r);
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus_hz = 1.0 - hz;
    // msun's last term is `z·r − x·y` with the tail y = 0: `x·y` is ±0 and `z·r` is non-zero here
    // (z ≥ 2⁻⁵⁴, r ≈ z/24), so the subtraction returns `z·r` exactly and is left out.
    let cos = one_minus_hz + (((1.0 - one_minus_hz) - hz) + z * r);
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use crate::sim::integrate::sincos::sincos;
    use rand::{Rng, SeedableRng};

    fn same(n: f64) {
        let (s, c) = sincos(n);
        let (ls, lc) = libm::sincos(n);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (ls.to_bits(), lc.to_bits()),
            "n = {n:e}"
        );
    }

    #[test]
    fn bit_identical_to_libm_sincos() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        // The kernel range, log-uniform down to the tiny branch, both signs.
        for _ in 0..200_000 {
            let n = 10f64.powf(rng.random_range(-12.0..0.0)) * std::f64::consts::FRAC_PI_4;
            same(n);
            same(-n);
        }
        // The edges of both branches, and beyond π/4 (the libm path).
        for bits in [
            0x3e46_a09e_0000_0000u64,
            0x3e46_a09d_ffff_ffff,
            0x3fe9_21fb_ffff_ffff,
            0x3fe9_21fc_0000_0000,
        ] {
            same(f64::from_bits(bits));
        }
        for n in [
            0.0, -0.0, 1e-300, 5e-324, -5e-324, 0.8, 1.0, 2.5, 100.0, 1e300, -3.0,
        ] {
            same(n);
        }
        same(-f64::from_bits(0x3fe9_21fb_ffff_ffff));
        for n in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let (s, c) = sincos(n);
            assert!(s.is_nan() && c.is_nan());
        }
    }
}
