//! Force and torque models of the Flyonic vehicles (docs/models.md). Each returns a [`Wrench`] in the
//! body frame, to be handed to an integrator in [`crate::sim::integrate`].

mod crazyflie;
mod mc;
mod tailsitter;
mod wind;
mod wing_terms;

pub use crazyflie::{crazyflie_model, crazyflie_wrench, rotor_thrust};
pub use mc::mc_model;
pub use tailsitter::{
    aerodynamic_force_model, aerodynamic_force_with, aerodynamic_torque_model, clamp_actuators,
    propeller_force_model, propeller_torque_model, vtol_model, vtol_wrench, vtol_wrench_with, Airflow,
};
pub use wind::add_wind;
pub use wing_terms::{Stall, WingTerms, MAX_SIDE_FORCE, MAX_STALL_SHARPNESS};

use crate::Vec3;

/// Julia's `max(lo, min(x, hi))` (the original's actuator limits), with Julia's NaN semantics: a
/// NaN `x` stays NaN (Rust's `f64::min`/`max` would return a bound and hide it). Written as the two
/// selects `x > hi ? hi : x` and `x < lo ? lo : x`, which compile to one `minsd` and one `maxsd`.
/// Only a zero bound with a `−0` input differs from Julia (`−0` is kept where Julia returns `+0`);
/// the models use the clamped value in products and sums where the two give the same result.
#[inline(always)]
pub(crate) fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    let m = if x > hi { hi } else { x };
    if m < lo {
        lo
    } else {
        m
    }
}

/// Torque `τ_B` \[N·m\] and force `F_B` \[N\] acting on the body, both in the body frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// Torque in B.
    pub torque_b: Vec3,
    /// Force in B.
    pub force_b: Vec3,
}
