//! Rigid-body integrators (spec §4): one time step from a state and a body wrench.

mod quaternion;
mod simple;

pub use quaternion::{rigid_body_quaternion, QuaternionOptions, QuaternionState};
pub use simple::{rigid_body_simple, RigidBodyState, SimpleOptions};

use crate::Vec3;

/// Standard gravity of the original code, `g_W = (0, 0, −9.81)` m/s² (z up).
pub const GRAVITY_W: Vec3 = Vec3::new(0.0, 0.0, -9.81);

/// Julia's `sign`: −1, 0 or +1 (and ±0 for ±0), unlike `f64::signum` which maps 0 to 1.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

/// Quadratic rotation damping `τ_damp = sign(ω) ∘ ω² ∘ D` (elementwise).
pub fn rotation_damping_torque(omega_b: &Vec3, d: &Vec3) -> Vec3 {
    Vec3::new(
        sign(omega_b.x) * (omega_b.x * omega_b.x) * d.x,
        sign(omega_b.y) * (omega_b.y * omega_b.y) * d.y,
        sign(omega_b.z) * (omega_b.z * omega_b.z) * d.z,
    )
}
