//! ADAM with Flux 0.12's exact update (`Flux.Optimise.ADAM`, docs/training.md).
//!
//! Per parameter `x` with gradient `g` and bias-correction powers `βp = (β₁ᵗ, β₂ᵗ)` (Flux keeps
//! `βp`, starting at `(β₁, β₂)` and multiplied by `β` after every step):
//! ```text
//! m ← β₁ m + (1 − β₁) g
//! v ← β₂ v + (1 − β₂) g²
//! Δ = m / (1 − βp₁) / ( √(v / (1 − βp₂)) + ε ) · η        (ε outside the root, after bias correction)
//! x ← x − Δ
//! ```
//! This is the same formula as PyTorch's `Adam` (no `amsgrad`, no weight decay). As in Flux, the
//! moments are stored in the parameter type (f32) while each expression is evaluated in f64
//! (`β`, `ε`, `η` are Float64 in Flux, so the broadcasts promote and round on store).

use crate::policy::scalar::Real;

/// ADAM state for one flat parameter vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam<T> {
    /// Learning rate η (may be changed between steps, e.g. by annealing).
    pub lr: f64,
    /// `β₁`.
    pub beta1: f64,
    /// `β₂`.
    pub beta2: f64,
    /// `ε`.
    pub eps: f64,
    /// First moments `m`.
    pub m: Vec<T>,
    /// Second moments `v`.
    pub v: Vec<T>,
    /// `βp = (β₁ᵗ, β₂ᵗ)` for the next step.
    pub beta_pow: [f64; 2],
    /// Steps taken.
    pub steps: u64,
}

impl<T: Real> Adam<T> {
    /// Fresh state (zero moments) for `n` parameters.
    pub fn new(n: usize, lr: f64, beta1: f64, beta2: f64, eps: f64) -> Self {
        Adam {
            lr,
            beta1,
            beta2,
            eps,
            m: vec![T::zero(); n],
            v: vec![T::zero(); n],
            beta_pow: [beta1, beta2],
            steps: 0,
        }
    }

    /// One step `x ← x − Δ(g)` (module docs).
    pub fn step(&mut self, params: &mut [T], grads: &[T]) {
        assert!(
            params.len() == self.m.len() && grads.len() == self.m.len(),
            "ADAM: length mismatch"
        );
        let (b1, b2, eps, lr) = (self.beta1, self.beta2, self.eps, self.lr);
        let (c1, c2) = (1.0 - self.beta_pow[0], 1.0 - self.beta_pow[1]);
        for (((x, m), v), &g) in params.iter_mut().zip(&mut self.m).zip(&mut self.v).zip(grads) {
            let g = g.f64();
            *m = T::of(b1 * m.f64() + (1.0 - b1) * g);
            *v = T::of(b2 * v.f64() + (1.0 - b2) * g * g);
            let delta = m.f64() / c1 / ((v.f64() / c2).sqrt() + eps) * lr;
            *x = T::of(x.f64() - delta);
        }
        self.beta_pow = [self.beta_pow[0] * b1, self.beta_pow[1] * b2];
        self.steps += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_steps_match_the_formula_by_hand() {
        // Step 1 with g = 0.5, η = 0.1, β = (0.9, 0.999), ε = 1e-8:
        // m = 0.05, v = 0.00025, m̂ = 0.05/0.1 = 0.5, v̂ = 0.00025/0.001 = 0.25,
        // Δ = 0.5/(0.5 + 1e-8)·0.1 = 0.1/(1 + 2e-8) ⇒ x = 1 − 0.0999999980.
        let mut adam = Adam::<f64>::new(1, 0.1, 0.9, 0.999, 1e-8);
        let mut x = [1.0];
        adam.step(&mut x, &[0.5]);
        assert!((x[0] - (1.0 - 0.1 / (1.0 + 2e-8))).abs() < 1e-15);
        // Step 2 with g = −1: m = 0.045 − 0.1 = −0.055, v = 0.00024975 + 0.001 = 0.00124975,
        // m̂ = −0.055/0.19, v̂ = 0.00124975/0.001999, Δ = m̂/(√v̂ + ε)·0.1.
        adam.step(&mut x, &[-1.0]);
        let mh = -0.055 / (1.0 - 0.81);
        let vh: f64 = 0.001_249_75 / (1.0 - 0.998_001);
        let x2 = 1.0 - 0.1 / (1.0 + 2e-8) - mh / (vh.sqrt() + 1e-8) * 0.1;
        assert!((x[0] - x2).abs() < 1e-12, "{} vs {x2}", x[0]);
        assert_eq!(adam.steps, 2);
        assert!((adam.beta_pow[0] - 0.729).abs() < 1e-15);
    }

    #[test]
    fn zero_gradient_leaves_parameters() {
        let mut adam = Adam::<f32>::new(3, 1e-3, 0.9, 0.999, 1e-8);
        let mut x = [1.0f32, -2.0, 3.0];
        adam.step(&mut x, &[0.0; 3]);
        assert_eq!(x, [1.0, -2.0, 3.0]);
    }
}
