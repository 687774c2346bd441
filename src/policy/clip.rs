//! Global gradient-norm clipping (RLCore 0.8.12 `clip_by_global_norm!`, docs/training.md).
//!
//! `‖g‖ = √(Σ_p Σ_i g_{p,i}²)` over every parameter array of actor and critic jointly; if
//! `c ≤ ‖g‖` every gradient is multiplied by `c / max(c, ‖g‖) = c/‖g‖`. The norm before clipping is
//! returned (logged as `grad_norm`).

use crate::policy::scalar::Real;

/// Clip `grads` in place to global norm `max_norm`; returns the norm before clipping.
/// A non-finite norm leaves the gradients untouched (the caller decides what to do).
pub fn clip_global_norm<T: Real>(grads: &mut [T], max_norm: f64) -> f64 {
    let norm = grads.iter().map(|g| g.f64() * g.f64()).sum::<f64>().sqrt();
    if norm.is_finite() && max_norm <= norm {
        let s = T::of(max_norm / norm.max(max_norm));
        grads.iter_mut().for_each(|g| *g = *g * s);
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clips_to_the_norm_and_reports_it() {
        // (3, 4) has norm 5; clipped to 0.5 it becomes (0.3, 0.4).
        let mut g = [3.0f64, 4.0];
        assert_eq!(clip_global_norm(&mut g, 0.5), 5.0);
        assert!((g[0] - 0.3).abs() < 1e-15 && (g[1] - 0.4).abs() < 1e-15);
        // Below the limit: untouched.
        let mut g = [0.3f64, 0.1];
        clip_global_norm(&mut g, 0.5);
        assert_eq!(g, [0.3, 0.1]);
    }
}
