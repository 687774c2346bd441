//! What a vehicle brings to the waypoint environment ([`crate::env::waypoint_env`]): its dynamics
//! step, its action spaces, its observation layout and thresholds, as the [`Vehicle`] trait; the
//! 3D quadrotor and the planar tailsitter implement it.

use crate::env::config::{EnvConfig, NextNextAfterLast};
use crate::env::course::Course;
use crate::env::environment::BoxSpace;
use crate::env::perturb::config::{MotorInput, Scales};
use crate::error::Result;
use crate::sim::integrate::{RigidBodyState, SimpleOptions};
use crate::Vec3;

/// A vehicle: its dynamics step and the parts of the environment that differ between 3D and 2D.
pub trait Vehicle: Clone + Send + std::fmt::Debug + 'static {
    /// Whether it flies in the world x–z plane only (every waypoint needs y = 0).
    const PLANAR: bool;
    /// Length of the observation.
    const OBS_DIM: usize;
    /// Length of the action.
    const ACTION_DIM: usize;
    /// The episode ends below this height \[m\].
    const Z_MIN: f64;
    /// The fall penalty is paid below this height \[m\].
    const FALL_HEIGHT: f64;
    /// Names of the observation entries of an env with config `cfg` (its look-ahead and velocity
    /// frame choose the layout).
    fn observation_names(cfg: &EnvConfig) -> &'static [&'static str];
    /// Names of the action entries.
    const ACTION_NAMES: &'static [&'static str];

    /// Build from a config (already validated); errors if the kind does not fit this vehicle.
    fn from_config(cfg: &EnvConfig) -> Result<Self>;
    /// Declared and effective action bounds.
    fn action_spaces(&self) -> (BoxSpace, BoxSpace);
    /// Model + (2D restriction) + `rigid_body_simple`: the state Δt after `from` under the raw
    /// `action`, written into `to`. (`from` may be modified: the 2D restriction zeroes parts of it
    /// in place, as the original does.) Two buffers let the integrator write its result in place.
    fn advance(
        &self,
        action: &[f64],
        from: &mut RigidBodyState,
        to: &mut RigidBodyState,
        dt: f64,
        opt: &SimpleOptions,
    );
    /// The body-rate measure of the reward, given `ω_B` and `‖ω_B‖`.
    fn body_rate_penalty(omega_b: &Vec3, omega_norm: f64) -> f64;
    /// Write the observation.
    fn observe(obs: &mut [f64], s: &RigidBodyState, course: &Course, after_last: NextNextAfterLast);

    /// Where the observation noise groups sit in the observation.
    const OBS_LAYOUT: ObsLayout;
    /// The vehicle with the per-episode scales `s` applied to its parameters (all but the thrust
    /// scale, which [`Vehicle::advance_actuated`] applies).
    fn scaled(&self, s: &Scales) -> Self;
    /// The raw action that hovers under gravity magnitude `gravity` (written into `action`).
    fn hover_action(&self, gravity: f64, action: &mut [f64]);
    /// The actuator values `u` a raw action commands (what the motors settle to): clamped PWM
    /// (`input = Pwm`) or the rotor thrust of the clamped command \[N\]. Only the first
    /// `ACTION_DIM` entries are used.
    fn actuator_target(&self, action: &[f64], input: MotorInput, u: &mut [f64; 4]);
    /// Like [`Vehicle::advance`], but from actuator values (of [`Vehicle::actuator_target`]'s
    /// kind) with the rotor thrust scaled. With the target of an action and a thrust scale of 1
    /// it gives the same state as [`Vehicle::advance`] of that action, bit for bit.
    fn advance_actuated(
        &self,
        a: &Actuators,
        from: &mut RigidBodyState,
        to: &mut RigidBodyState,
        dt: f64,
        opt: &SimpleOptions,
    );
}

/// What [`Vehicle::advance_actuated`] applies in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuators {
    /// The actuator values `m` (the first `ACTION_DIM` are used).
    pub values: [f64; 4],
    /// Their kind.
    pub input: MotorInput,
    /// The episode's thrust scale `s_T`.
    pub thrust_scale: f64,
}

/// Index ranges of the observation entries that each noise group perturbs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObsLayout {
    /// Position entries.
    pub position: std::ops::Range<usize>,
    /// The relative target `w − x` (the same components as `position`, shifted by minus its noise).
    pub target: std::ops::Range<usize>,
    /// Attitude entries.
    pub attitude: std::ops::Range<usize>,
    /// Velocity entries.
    pub velocity: std::ops::Range<usize>,
    /// Body-rate entries.
    pub rate: std::ops::Range<usize>,
}

impl ObsLayout {
    /// The 21-value 3D observation's groups (quadrotor3d, office, vtol3d; docs/environments.md).
    pub const THREE_D: ObsLayout = ObsLayout {
        position: 0..3,
        target: 15..18,
        attitude: 3..9,
        velocity: 9..12,
        rate: 12..15,
    };
}
