//! `rigid_body_simple`: semi-implicit Euler for translation, Lie-group (Rodrigues) update for the
//! rotation matrix (docs/integrators.md). Used by every RL environment.

use crate::sim::integrate::rodrigues::{rodrigues_coefficients, rodrigues_matrix, RotationCoefficients};
use crate::sim::integrate::{rotation_damping_torque, GRAVITY_W};
use crate::sim::model::Wrench;
use crate::sim::params::Body;
use crate::sim::rotation::orthonormalize;
use crate::{Mat3, Vec3};

/// State of a rigid body with a rotation-matrix attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyState {
    /// Position in W \[m\].
    pub x_w: Vec3,
    /// Linear velocity expressed in B [m/s].
    pub v_b: Vec3,
    /// Attitude: columns are the body axes in W, `v_w = r_w · v_b`.
    pub r_w: Mat3,
    /// Angular velocity of B relative to W, in B [rad/s].
    pub omega_b: Vec3,
    /// Time \[s\].
    pub t: f64,
}

impl RigidBodyState {
    /// At rest at `x_w` with attitude `r_w`, t = 0.
    pub fn at_rest(x_w: Vec3, r_w: Mat3) -> Self {
        RigidBodyState {
            x_w,
            v_b: Vec3::zeros(),
            r_w,
            omega_b: Vec3::zeros(),
            t: 0.0,
        }
    }

    /// Every component finite.
    pub fn is_finite(&self) -> bool {
        self.x_w
            .iter()
            .chain(self.v_b.iter())
            .chain(self.r_w.iter())
            .chain(self.omega_b.iter())
            .all(|v| v.is_finite())
            && self.t.is_finite()
    }
}

/// Options of [`rigid_body_simple`]. The default reproduces the original except for gravity,
/// whose original value is an open question (docs/quirks.md, Q1): see `gravity_w`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimpleOptions {
    /// Gravity acceleration in W. Default `(0, 0, −9.81)` (documented equations, upstream file);
    /// `(0, 0, 0)` reproduces the stored `RigidBodies.jl` 88744735, which hard-codes it off.
    pub gravity_w: Vec3,
    /// Improvement (off by default): project `R_1` back onto SO(3) after each step. The original
    /// never re-orthonormalises, so round-off slowly drifts `R` away from a rotation.
    pub orthonormalize: bool,
    /// How `sin n / n` and `(1 − cos n)/n²` are evaluated: default [`RotationCoefficients::Series`];
    /// [`RotationCoefficients::Quotient`] is the original's expression. Equal to a few ulp.
    pub rotation_coefficients: RotationCoefficients,
}

impl Default for SimpleOptions {
    fn default() -> Self {
        SimpleOptions {
            gravity_w: GRAVITY_W,
            orthonormalize: false,
            rotation_coefficients: RotationCoefficients::Series,
        }
    }
}

/// One step of `rigid_body_simple(τ_B, F_B, x0, v_B0, R0, ω0, t0, Δt, p)`, in the original order:
///
/// ```text
/// dv_W = (R0·F_B + m·g) · (Δt/m);   v_W1 = R0·v_B0 + dv_W;   x1 = x0 + v_W1·Δt   (new velocity)
/// τ_d  = sign(ω0) ∘ ω0² ∘ D;        ω1 = ω0 + Δt·J⁻¹(τ_B − τ_d − ω0 × (J·ω0))
/// Ω    = R0 · (½(ω0 + ω1)·Δt);      n = ‖Ω‖;   S = [Ω]×
/// R1   = R0 if n == 0, else (I + S·(sin n / n) + S²·((1 − cos n)/n²)) · R0   (a, b: `rotation_coefficients`)
/// t1   = t0 + Δt;                   v_B1 = R1ᵀ·v_W1
/// ```
/// Only the first Magnus term is used and `R1` is not re-orthonormalised (quirks of the original).
#[inline(always)]
pub fn rigid_body_simple(
    w: &Wrench,
    s: &RigidBodyState,
    dt: f64,
    body: &Body,
    opt: &SimpleOptions,
) -> RigidBodyState {
    let m = body.mass();
    let dv_w = (s.r_w * w.force_b + opt.gravity_w * m) * (dt / m);
    let v_w0 = s.r_w * s.v_b;
    let v_w1 = v_w0 + dv_w;
    let x_w1 = s.x_w + v_w1 * dt;

    let j = body.inertia();
    let tau_damp = rotation_damping_torque(&s.omega_b, body.rotation_damping());
    let gyro = s.omega_b.cross(&(j * s.omega_b));
    let d_omega = (body.inertia_inv() * (w.torque_b - tau_damp - gyro)) * dt;
    let omega1 = s.omega_b + d_omega;

    let big_omega_b = ((s.omega_b + omega1) * 0.5) * dt;
    let big_omega_w = s.r_w * big_omega_b;
    // n = ‖Ω_W‖ = √z; `n == 0` exactly when `z == 0` (nalgebra's norm is `√(norm_squared)`).
    let z = big_omega_w.norm_squared();
    let mut r_w1 = if z == 0.0 {
        s.r_w
    } else {
        let (a, b) = rodrigues_coefficients(z, opt.rotation_coefficients);
        rodrigues_matrix(&big_omega_w, a, b) * s.r_w
    };
    if opt.orthonormalize {
        r_w1 = orthonormalize(&r_w1);
    }
    RigidBodyState {
        x_w: x_w1,
        v_b: r_w1.tr_mul(&v_w1),
        r_w: r_w1,
        omega_b: omega1,
        t: s.t + dt,
    }
}
