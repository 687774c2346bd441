//! The diagonal Gaussian policy distribution (docs/training.md) and its derivatives.
//!
//! Per action dimension `d`: `a_d ~ N(μ_d, σ_d²)`, `σ_d = exp(logσ_d)`, with no clamp on `logσ`
//! (the original's `GaussianNetwork(…, min_σ = 0, max_σ = Inf)`) and no clipping of the sample.
//!
//! * log-density: `log π(a) = Σ_d [ −½ z_d² − logσ_d − ½ ln 2π ]`, `z_d = (a_d − μ_d)/σ_d`
//!   (Julia's `normlogpdf(μ, σ, a)` summed over dimensions);
//! * `∂ log π/∂μ_d = z_d/σ_d`, `∂ log π/∂logσ_d = z_d² − 1`;
//! * exact entropy `H = Σ_d (logσ_d + ½(1 + ln 2π))`;
//! * RLZoo 0.5.12's entropy term `H_rlzoo = (n_a (ln 2π + 1) + Σ_d logσ_d)/2` — (quirk) the logσ sum
//!   is halved as well, so its gradient is ½ per dimension instead of 1.
//!
//! Standard normals come from the Box–Muller transform written out here (not `rand_distr`): it is
//! four lines, consumes exactly two `f64` uniforms per pair of normals, and its output does not
//! depend on a third crate's algorithm choice, so seeded runs stay reproducible across upgrades.

use crate::policy::scalar::Real;
use rand::Rng;

/// `½ ln 2π`.
pub const HALF_LN_2PI: f64 = 0.918_938_533_204_672_7;

/// Fill `out` with independent standard normals by Box–Muller:
/// `z₀ = √(−2 ln u₁)·cos(2π u₂)`, `z₁ = √(−2 ln u₁)·sin(2π u₂)` with `u₁ = 1 − U[0,1) ∈ (0, 1]`
/// (so the logarithm is finite) and `u₂ ∈ [0, 1)`. Both members of a pair are used; an odd
/// length discards the last `z₁`.
pub fn standard_normals<R: Rng + ?Sized>(rng: &mut R, out: &mut [f64]) {
    let mut chunks = out.chunks_mut(2);
    for pair in &mut chunks {
        let u1 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        pair[0] = r * c;
        if pair.len() > 1 {
            pair[1] = r * s;
        }
    }
}

/// `log π(a | μ, logσ)` for one sample.
pub fn log_prob<T: Real>(mu: &[T], log_std: &[T], a: &[T]) -> T {
    let half_ln_2pi = T::of(HALF_LN_2PI);
    let half = T::of(0.5);
    mu.iter()
        .zip(log_std)
        .zip(a)
        .map(|((&m, &ls), &a)| {
            let z = (a - m) / ls.exp();
            -half * z * z - ls - half_ln_2pi
        })
        .sum()
}

/// Exact entropy `Σ_d (logσ_d + ½(1 + ln 2π))` of one sample's distribution.
pub fn entropy<T: Real>(log_std: &[T]) -> f64 {
    log_std.iter().map(|ls| ls.f64() + 0.5 + HALF_LN_2PI).sum()
}

/// RLZoo 0.5.12's per-sample entropy term `(n_a (ln 2π + 1) + Σ_d logσ_d)/2` (see module docs).
pub fn entropy_rlzoo<T: Real>(log_std: &[T]) -> f64 {
    let n = log_std.len() as f64;
    (n * (2.0 * HALF_LN_2PI + 1.0) + log_std.iter().map(|ls| ls.f64()).sum::<f64>()) / 2.0
}

/// Add `g · ∂ log π/∂(μ, logσ)` into `d_mu`, `d_log_std`.
pub fn log_prob_grad_acc<T: Real>(
    mu: &[T],
    log_std: &[T],
    a: &[T],
    g: T,
    d_mu: &mut [T],
    d_log_std: &mut [T],
) {
    for d in 0..mu.len() {
        let inv_sigma = (-log_std[d]).exp();
        let z = (a[d] - mu[d]) * inv_sigma;
        d_mu[d] = d_mu[d] + g * z * inv_sigma;
        d_log_std[d] = d_log_std[d] + g * (z * z - T::one());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn log_prob_of_a_standard_normal_at_its_mean() {
        // N(0,1) at 0: −½ ln 2π = −0.918938533…; two dims with σ = e (logσ = 1) at μ + σ:
        // each −½ − 1 − ½ ln 2π.
        assert!((log_prob(&[0.0f64], &[0.0], &[0.0]) + HALF_LN_2PI).abs() < 1e-15);
        let e = 1f64.exp();
        let lp = log_prob(&[1.0f64, -2.0], &[1.0, 1.0], &[1.0 + e, -2.0 - e]);
        assert!((lp - 2.0 * (-1.5 - HALF_LN_2PI)).abs() < 1e-14);
        assert!((HALF_LN_2PI - 0.5 * (2.0 * std::f64::consts::PI).ln()).abs() < 1e-16);
    }

    #[test]
    fn entropies() {
        // Exact: N(0,1) has H = ½ ln(2πe) = 1.4189385…; RLZoo's term at logσ = 0 equals it too,
        // and differs by ½ Σ logσ otherwise.
        assert!((entropy(&[0.0f64]) - 1.418_938_533_204_672_7).abs() < 1e-15);
        assert!((entropy_rlzoo(&[0.0f64, 0.0]) - entropy(&[0.0f64, 0.0])).abs() < 1e-15);
        let ls = [0.3f64, -0.7];
        assert!((entropy(&ls) - entropy_rlzoo(&ls) - 0.5 * (0.3 - 0.7)).abs() < 1e-15);
    }

    #[test]
    fn log_prob_gradient_matches_central_differences() {
        let (mu, ls, a) = ([0.2f64, -0.5, 1.0], [0.1f64, -0.3, 0.4], [0.7f64, -0.2, -0.6]);
        let (mut dm, mut dl) = ([0.0; 3], [0.0; 3]);
        log_prob_grad_acc(&mu, &ls, &a, 2.0, &mut dm, &mut dl);
        let h = 1e-6;
        for d in 0..3 {
            let (mut p, mut m) = (mu, mu);
            p[d] += h;
            m[d] -= h;
            let fd = 2.0 * (log_prob(&p, &ls, &a) - log_prob(&m, &ls, &a)) / (2.0 * h);
            assert!((fd - dm[d]).abs() < 1e-8);
            let (mut p, mut m) = (ls, ls);
            p[d] += h;
            m[d] -= h;
            let fd = 2.0 * (log_prob(&mu, &p, &a) - log_prob(&mu, &m, &a)) / (2.0 * h);
            assert!((fd - dl[d]).abs() < 1e-8);
        }
    }

    #[test]
    fn box_muller_moments() {
        // 200 000 draws: mean ≈ 0 (std error 0.0022), var ≈ 1 (std error √2/√n ≈ 0.0032),
        // P(|z| < 1) = 0.682689 (std error 0.001).
        let mut z = vec![0.0; 200_000];
        standard_normals(&mut ChaCha8Rng::seed_from_u64(3), &mut z);
        let n = z.len() as f64;
        let mean = z.iter().sum::<f64>() / n;
        let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let within = z.iter().filter(|v| v.abs() < 1.0).count() as f64 / n;
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.015 && (within - 0.682689).abs() < 0.005);
        assert!(z.iter().all(|v| v.is_finite()));
    }
}
