//! Force and torque models of the Flyonic vehicles (spec §2). Each returns a [`Wrench`] in the
//! body frame, to be handed to an integrator in [`crate::integrate`].

mod crazyflie;
mod mc;
mod tailsitter;
mod wind;

pub use crazyflie::crazyflie_model;
pub use mc::mc_model;
pub use tailsitter::{
    aerodynamic_force_model, aerodynamic_torque_model, clamp_actuators, propeller_force_model,
    propeller_torque_model, vtol_model, Airflow,
};
pub use wind::add_wind;

use crate::Vec3;

/// Torque `τ_B` \[N·m\] and force `F_B` \[N\] acting on the body, both in the body frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// Torque in B.
    pub torque_b: Vec3,
    /// Force in B.
    pub force_b: Vec3,
}
