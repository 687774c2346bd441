//! Rigid-body integrators (docs/integrators.md): one time step from a state and a body wrench.

mod quaternion;
mod rodrigues;
mod simple;
mod sincos;

pub use quaternion::{rigid_body_quaternion, QuaternionOptions, QuaternionState};
pub use rodrigues::{rodrigues_coefficients, RotationCoefficients};
pub use simple::{rigid_body_simple, RigidBodyState, SimpleOptions};

use crate::Vec3;

/// Standard gravity of the original code, `g_W = (0, 0, −9.81)` m/s² (z up).
pub const GRAVITY_W: Vec3 = Vec3::new(0.0, 0.0, -9.81);

/// Quadratic rotation damping `τ_damp = sign(ω) ∘ ω² ∘ D` (elementwise).
///
/// Computed as `(ω ∘ |ω|) ∘ D`, which is the same f64 for every input (including ±0 and NaN):
/// `sign(ω)·(ω·ω)` and `ω·|ω|` round the same exact product.
#[inline]
pub fn rotation_damping_torque(omega_b: &Vec3, d: &Vec3) -> Vec3 {
    Vec3::new(
        omega_b.x * omega_b.x.abs() * d.x,
        omega_b.y * omega_b.y.abs() * d.y,
        omega_b.z * omega_b.z.abs() * d.z,
    )
}
