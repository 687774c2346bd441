//! `rigid_body_quaternion`: explicit Euler in the body frame with a quaternion attitude
//! (docs/integrators.md). Used by no RL environment.

use crate::sim::integrate::{rotation_damping_torque, GRAVITY_W};
use crate::sim::model::Wrench;
use crate::sim::params::Body;
use crate::sim::rotation::Quaternion;
use crate::Vec3;

/// State of a rigid body with a quaternion attitude (ReferenceFrameRotations conventions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuaternionState {
    /// Position in W \[m\].
    pub x_w: Vec3,
    /// Linear velocity in B [m/s].
    pub v_b: Vec3,
    /// Attitude `Q_W` with `v_W = vect(Q ⊗ (0, v_B) ⊗ Q⁻¹)`.
    pub q_w: Quaternion,
    /// Angular velocity in B [rad/s].
    pub omega_b: Vec3,
    /// Time \[s\].
    pub t: f64,
}

/// Parameters and options of [`rigid_body_quaternion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuaternionOptions {
    /// Gravity acceleration in W; the original hard-codes `(0, 0, −9.81)` here (always on).
    pub gravity_w: Vec3,
    /// Flat-plate drag coefficient `Cw` (param key `Cw`).
    pub cw: f64,
    /// Air density ρ (param key `air_density`).
    pub air_density: f64,
    /// Damping surface integrals (param key `Rotation_damping_surface`, absent from every stored set;
    /// default 0).
    pub rotation_damping_surface: Vec3,
    /// Improvement (off by default): renormalise `Q1` to unit length. The original does not.
    pub renormalize: bool,
}

impl Default for QuaternionOptions {
    fn default() -> Self {
        QuaternionOptions {
            gravity_w: GRAVITY_W,
            cw: 1.15,
            air_density: 1.2,
            rotation_damping_surface: Vec3::zeros(),
            renormalize: false,
        }
    }
}

/// One step of `rigid_body_quaternion`, in the original order:
///
/// ```text
/// g_B  = vect((Q0⁻¹ ⊗ (0, m·g_W)) ⊗ Q0);     v_B1 = v_B0 + (F_B + g_B)·(Δt/m)   (no ω × v term)
/// v_W1 = vect((Q0 ⊗ (0, v_B1)) ⊗ Q0⁻¹);      x1 = x0 + v_W1·Δt                 (old Q0)
/// τ_d  = (Cw·ρ)·(sign(ω0) ∘ ω0² ∘ D_s);      ω1 = ω0 + Δt·J⁻¹(τ_B − τ_d − ω0 × J ω0)
/// Q1   = Q0 + dquat(Q0, ω0)·Δt               (old ω0, not renormalised);  t1 = t0 + Δt
/// ```
pub fn rigid_body_quaternion(
    w: &Wrench,
    s: &QuaternionState,
    dt: f64,
    body: &Body,
    opt: &QuaternionOptions,
) -> QuaternionState {
    let m = body.mass();
    let gravity_force_b = s.q_w.inverse_rotate(&(opt.gravity_w * m));
    let v_b1 = s.v_b + (w.force_b + gravity_force_b) * (dt / m);
    let v_w1 = s.q_w.rotate(&v_b1);
    let x_w1 = s.x_w + v_w1 * dt;

    let tau_damp =
        rotation_damping_torque(&s.omega_b, &opt.rotation_damping_surface) * (opt.cw * opt.air_density);
    let j = body.inertia();
    let gyro = s.omega_b.cross(&(j * s.omega_b));
    let omega1 = s.omega_b + (body.inertia_inv() * (w.torque_b - tau_damp - gyro)) * dt;

    let mut q1 = s.q_w + s.q_w.dquat(&s.omega_b).scale(dt);
    if opt.renormalize {
        q1 = q1.normalized();
    }
    QuaternionState {
        x_w: x_w1,
        v_b: v_b1,
        q_w: q1,
        omega_b: omega1,
        t: s.t + dt,
    }
}
