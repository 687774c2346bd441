//! The convex inner problem: for a fixed step count `n` and fixed passage steps
//! `j_1 < … < j_M = n`, how close can the point mass come to every target?
//!
//! With the env's update `v_{k+1} = v_k + h·(u_k + g)`, `x_{k+1} = x_k + h·v_{k+1}` (semi-implicit
//! Euler, as `rigid_body_simple` moves the centre of mass) the position after `j` steps is affine
//! in the controls:
//!
//! ```text
//! x_j = x_0 + j·h·v_0 + h²·j(j+1)/2·g + a_max·h²·Σ_{k<j} (j − k)·ũ_k,     ‖ũ_k‖ ≤ 1
//! ```
//!
//! Writing `e_m = (K ũ)_m − c_m = x_{j_m} − w_m`, the solver computes
//!
//! ```text
//! r* = min_{‖ũ_k‖ ≤ 1} max_m ‖(K ũ)_m − c_m‖
//! ```
//!
//! by the primal–dual hybrid gradient method (Chambolle–Pock). Both of its iterates are
//! certificates: any admissible `ũ` gives the upper bound `P(ũ) = max_m ‖e_m‖`, and any dual
//! `λ` with `Σ_m ‖λ_m‖ ≤ 1` the lower bound (weak duality, `max_m ‖e_m‖ ≥ Σ_m λ_m·e_m`)
//!
//! ```text
//! D(λ) = −Σ_m λ_m·c_m − Σ_k ‖(Kᵀλ)_k‖  ≤  r*.
//! ```
//!
//! The passages are feasible for `r_tol` when `P < r_tol` and certainly infeasible when
//! `D > r_tol`. `K ũ` and `Kᵀλ` are two running sums, O(n) each; nothing allocates per iteration.

use crate::plan::model::{CourseProblem, PointMass};
use crate::Vec3;

/// What one solve established about `r*`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Best `P(ũ)` found: the passages can be flown with every target within this distance \[m\].
    pub upper: f64,
    /// Best `D(λ)` found: no control sequence gets every target closer than this \[m\].
    pub lower: f64,
    /// Iterations taken.
    pub iterations: usize,
}

/// The inner solver with its buffers (reused from one set of passages to the next, warm-started).
#[derive(Debug, Clone)]
pub struct Feasibility {
    pm: PointMass,
    x0: Vec3,
    v0: Vec3,
    h: f64,
    targets: Vec<Vec3>,
    steps: Vec<usize>,
    c: Vec<Vec3>,
    u: Vec<Vec3>,
    u_best: Vec<Vec3>,
    lambda: Vec<Vec3>,
    ku: Vec<Vec3>,
    ku_prev: Vec<Vec3>,
    kt: Vec<Vec3>,
    norms: Vec<f64>,
    k_norm: f64,
}

/// Iterations between two evaluations of the stopping test.
const CHECK_EVERY: usize = 10;

impl Feasibility {
    /// A solver for `problem` flown by `pm` (call [`Feasibility::set_passages`] next).
    pub fn new(problem: &CourseProblem, pm: &PointMass) -> Self {
        let m = problem.targets.len();
        Feasibility {
            pm: *pm,
            x0: problem.start,
            v0: problem.velocity,
            h: problem.h,
            targets: problem.targets.clone(),
            steps: Vec::with_capacity(m),
            c: vec![Vec3::zeros(); m],
            u: Vec::new(),
            u_best: Vec::new(),
            lambda: vec![Vec3::zeros(); m],
            ku: vec![Vec3::zeros(); m],
            ku_prev: vec![Vec3::zeros(); m],
            kt: Vec::new(),
            norms: vec![0.0; m],
            k_norm: 0.0,
        }
    }

    /// The passage steps `j_1 < … < j_M` (one per target; `n = j_M`). The controls of the previous
    /// passages are resampled onto the new step count as the warm start.
    pub fn set_passages(&mut self, steps: &[usize]) {
        debug_assert!(steps.len() == self.targets.len());
        debug_assert!(steps.windows(2).all(|w| w[0] < w[1]) && steps[0] >= 1);
        let n = steps[steps.len() - 1];
        let old = self.u_best.len();
        if old != n {
            let resampled: Vec<Vec3> = if old == 0 {
                vec![Vec3::zeros(); n]
            } else {
                (0..n).map(|k| self.u_best[k * old / n]).collect()
            };
            self.u = resampled.clone();
            self.u_best = resampled;
            self.kt = vec![Vec3::zeros(); n];
        } else {
            self.u.copy_from_slice(&self.u_best);
        }
        self.steps.clear();
        self.steps.extend_from_slice(steps);
        let h = self.h;
        for (m, &j) in steps.iter().enumerate() {
            let jf = j as f64;
            self.c[m] = self.targets[m]
                - self.x0
                - self.v0 * (jf * h)
                - self.pm.gravity * (h * h * jf * (jf + 1.0) / 2.0);
        }
        self.k_norm = self.operator_norm();
    }

    /// `a_max·h²`, the factor of every entry of K.
    fn scale(&self) -> f64 {
        self.pm.accel_max * self.h * self.h
    }

    /// `out_m = (K u)_m = a_max·h²·Σ_{k<j_m} (j_m − k)·u_k`, by the running sums
    /// `V_k = Σ_{l≤k} u_l`, `S_k = Σ_{i≤k} V_i = Σ_{l≤k} (k − l + 1)·u_l`.
    fn apply_k(steps: &[usize], scale: f64, u: &[Vec3], out: &mut [Vec3]) {
        let (mut v, mut s) = (Vec3::zeros(), Vec3::zeros());
        let mut m = 0;
        for (k, uk) in u.iter().enumerate() {
            v += uk;
            s += v;
            while m < steps.len() && steps[m] == k + 1 {
                out[m] = s * scale;
                m += 1;
            }
        }
    }

    /// `out_k = (Kᵀ λ)_k = a_max·h²·Σ_{m: j_m > k} (j_m − k)·λ_m`, by the backward sums
    /// `Λ_k = Σ_{j_m > k} λ_m` and `Γ_k = Σ_{j_m > k} j_m·λ_m`: `out_k = a_max·h²·(Γ_k − k·Λ_k)`.
    fn apply_kt(steps: &[usize], scale: f64, lambda: &[Vec3], out: &mut [Vec3]) {
        let (mut big_l, mut big_g) = (Vec3::zeros(), Vec3::zeros());
        let mut m = steps.len();
        for k in (0..out.len()).rev() {
            while m > 0 && steps[m - 1] > k {
                m -= 1;
                big_l += lambda[m];
                big_g += lambda[m] * steps[m] as f64;
            }
            out[k] = (big_g - big_l * k as f64) * scale;
        }
    }

    /// `‖K‖` (largest singular value) by 60 power iterations on KᵀK from a constant start,
    /// enlarged by 1 % so that the step sizes stay safely inside `τσ‖K‖² < 1`.
    fn operator_norm(&mut self) -> f64 {
        let scale = self.scale();
        let mut x = vec![Vec3::repeat(1.0); self.u.len()];
        let mut y = vec![Vec3::zeros(); self.steps.len()];
        let mut est = 0.0;
        for _ in 0..60 {
            let nx = x.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
            x.iter_mut().for_each(|v| *v /= nx);
            Self::apply_k(&self.steps, scale, &x, &mut y);
            Self::apply_kt(&self.steps, scale, &y, &mut x);
            est = x.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt().sqrt();
        }
        est * 1.01
    }

    /// `‖v‖` over the admissible directions (x–z only when planar).
    fn norm(&self, v: &Vec3) -> f64 {
        if self.pm.planar {
            v.x.hypot(v.z)
        } else {
            v.norm()
        }
    }

    /// Run the primal–dual iteration from the warm start until the upper bound drops below `goal`
    /// (feasible), the two bounds are within `tol` of each other, or `max_iter` iterations.
    ///
    /// ```text
    /// λ ← Π_{Σ‖λ_m‖≤1}(λ + σ(K ū − c)),   ũ⁺ ← Π_{‖ũ_k‖≤1}(ũ − τ Kᵀλ),   ū ← 2ũ⁺ − ũ
    /// ```
    ///
    /// with `σ = ρ/‖K‖`, `τ = 0.99/(ρ‖K‖)` and `ρ = 1.5/√n` (measured on the office track with 104
    /// to 416 steps: the iteration count is within 2× of the best ρ over that range, docs/planning.md).
    /// Far from feasible the bounds need less agreement: the solve also stops when
    /// `upper − lower ≤ (lower − goal)/10`, enough to rank passages that all miss.
    pub fn solve(&mut self, goal: f64, tol: f64, max_iter: usize) -> Bounds {
        let scale = self.scale();
        let rho = 1.5 / (self.u.len() as f64).sqrt();
        let sigma = rho / self.k_norm;
        let tau = 0.99 / (rho * self.k_norm);
        Self::apply_k(&self.steps, scale, &self.u, &mut self.ku);
        self.ku_prev.copy_from_slice(&self.ku);
        let mut best = Bounds {
            upper: self.upper(),
            lower: f64::NEG_INFINITY,
            iterations: 0,
        };
        for it in 1..=max_iter {
            // Dual step at ū = 2ũ − ũ_prev, i.e. K ū = 2 K ũ − K ũ_prev.
            for m in 0..self.lambda.len() {
                let kbar = self.ku[m] * 2.0 - self.ku_prev[m];
                self.lambda[m] += (kbar - self.c[m]) * sigma;
            }
            self.project_dual();
            Self::apply_kt(&self.steps, scale, &self.lambda, &mut self.kt);
            // Primal step.
            let planar = self.pm.planar;
            for (u, g) in self.u.iter_mut().zip(&self.kt) {
                *u -= g * tau;
                if planar {
                    u.y = 0.0;
                }
                let n = u.norm();
                if n > 1.0 {
                    *u /= n;
                }
            }
            self.ku_prev.copy_from_slice(&self.ku);
            Self::apply_k(&self.steps, scale, &self.u, &mut self.ku);
            if it % CHECK_EVERY == 0 || it == max_iter {
                let upper = self.upper();
                if upper < best.upper {
                    best.upper = upper;
                    self.u_best.copy_from_slice(&self.u);
                }
                best.lower = best.lower.max(self.lower());
                best.iterations = it;
                if best.upper < goal || best.upper - best.lower <= tol.max((best.lower - goal) / 10.0) {
                    break;
                }
            }
        }
        best
    }

    /// `P(ũ) = max_m ‖(K ũ)_m − c_m‖` for the current `K ũ`.
    fn upper(&self) -> f64 {
        self.ku
            .iter()
            .zip(&self.c)
            .map(|(k, c)| (k - c).norm())
            .fold(0.0, f64::max)
    }

    /// `D(λ) = −Σ λ_m·c_m − Σ_k ‖(Kᵀλ)_k‖` for the current `λ` and `Kᵀλ`.
    fn lower(&self) -> f64 {
        let lin: f64 = self.lambda.iter().zip(&self.c).map(|(l, c)| l.dot(c)).sum();
        let reach: f64 = self.kt.iter().map(|g| self.norm(g)).sum();
        -lin - reach
    }

    /// Project `λ` onto `{Σ_m ‖λ_m‖ ≤ 1}`: shrink every norm by the θ ≥ 0 with
    /// `Σ_m max(‖λ_m‖ − θ, 0) = 1` (the simplex projection of the norms).
    fn project_dual(&mut self) {
        let mut total = 0.0;
        for (n, l) in self.norms.iter_mut().zip(&self.lambda) {
            *n = l.norm();
            total += *n;
        }
        if total <= 1.0 {
            return;
        }
        let theta = simplex_threshold(&mut self.norms);
        for l in self.lambda.iter_mut() {
            let n = l.norm();
            *l *= if n > theta { (n - theta) / n } else { 0.0 };
        }
    }

    /// The thrust accelerations `u_k = a_max·ũ_k` of the best upper bound \[m/s²\].
    pub fn accelerations(&self) -> Vec<Vec3> {
        self.u_best.iter().map(|u| u * self.pm.accel_max).collect()
    }
}

/// The θ ≥ 0 with `Σ max(n_i − θ, 0) = 1` for non-negative `n` summing to more than 1 (sorts `n`
/// in place, descending): `θ = (Σ_{i≤k} n_(i) − 1)/k` for the largest k with `n_(k) > θ_k`.
fn simplex_threshold(n: &mut [f64]) -> f64 {
    n.sort_unstable_by(|a, b| b.total_cmp(a));
    let (mut cum, mut theta) = (0.0, 0.0);
    for (k, &v) in n.iter().enumerate() {
        cum += v;
        let t = (cum - 1.0) / (k + 1) as f64;
        if v > t {
            theta = t;
        } else {
            break;
        }
    }
    theta.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_sums_are_the_matrix_and_its_transpose() {
        // Against the dense definitions K_{m,k} = s·(j_m − k) for k < j_m.
        let steps = [2, 3, 6];
        let s = 0.5;
        let u: Vec<Vec3> = (0..6)
            .map(|k| Vec3::new(k as f64, 1.0 - k as f64, 0.25))
            .collect();
        let mut ku = vec![Vec3::zeros(); 3];
        Feasibility::apply_k(&steps, s, &u, &mut ku);
        for (m, &j) in steps.iter().enumerate() {
            let dense: Vec3 = (0..j).map(|k| u[k] * (s * (j - k) as f64)).sum();
            assert!((ku[m] - dense).norm() < 1e-12);
        }
        let lambda = [
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(-1.0, 0.5, 0.0),
            Vec3::new(0.0, 0.0, 2.0),
        ];
        let mut kt = vec![Vec3::zeros(); 6];
        Feasibility::apply_kt(&steps, s, &lambda, &mut kt);
        for (k, g) in kt.iter().enumerate() {
            let dense: Vec3 = steps
                .iter()
                .zip(&lambda)
                .filter(|(&j, _)| j > k)
                .map(|(&j, l)| l * (s * (j - k) as f64))
                .sum();
            assert!((g - dense).norm() < 1e-12);
        }
    }

    #[test]
    fn simplex_threshold_by_hand() {
        // Norms 0.9, 0.5, 0.1 (sum 1.5): θ = (0.9 + 0.5 − 1)/2 = 0.2 (0.1 < 0.2 drops out).
        let mut n = [0.5, 0.1, 0.9];
        assert!((simplex_threshold(&mut n) - 0.2).abs() < 1e-15);
    }
}
