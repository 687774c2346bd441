//! Quadrotor3d (and Office): the Crazyflie 2.0 in 3D (docs/environments.md: `quadrotor3d` and `office`).
//!
//! Step: `pwm = 22000·a` (raw, unclipped), `crazyflie_model(pwm)`, `rigid_body_simple` with the
//! Crazyflie body; 21 observations; episode ends below z = −1 m; fall penalty below z = 0.

use crate::env::config::{EnvConfig, NextNextAfterLast};
use crate::env::course::Course;
use crate::env::environment::BoxSpace;
use crate::env::kind::EnvKind;
use crate::env::observation::{self, OBS_DIM_3D};
use crate::env::perturb::config::{MotorInput, Scales};
use crate::env::vehicle::{Actuators, ObsLayout, Vehicle};
use crate::env::waypoint_env::{expect_kind, WaypointEnv};
use crate::error::Result;
use crate::sim::integrate::{rigid_body_simple, RigidBodyState, SimpleOptions};
use crate::sim::model::{crazyflie_model, crazyflie_wrench, rotor_thrust};
use crate::sim::params::CrazyflieParams;
use crate::Vec3;

/// Raw policy output → PWM: `pwm_i = 22000 · a_i` (`scale_actions`).
pub const PWM_PER_ACTION: f64 = 22000.0;

/// The Crazyflie as an environment vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Quadrotor {
    /// Motor polynomial and rigid body (the chosen coefficient set).
    pub params: CrazyflieParams,
}

impl Quadrotor {
    /// The raw action that makes every motor produce `m·g/4` for gravity magnitude `g`:
    /// `a = p/22000` with `A p² + B p + C = m g / 4`, i.e. `p = (−B + sqrt(B² − 4A(C − mg/4)))/(2A)`,
    /// clamped to [0, pwm_max] (below the thrust floor C the answer is p = 0).
    /// Corrected set, g = 9.81: p ≈ 37287, a ≈ 1.695 (docs/models.md).
    pub fn hover_action(&self, gravity: f64) -> f64 {
        let k = &self.params.thrust;
        let per_motor = self.params.body.mass() * gravity / 4.0;
        let disc = k.b * k.b - 4.0 * k.a * (k.c - per_motor);
        let p = if per_motor <= k.c || disc < 0.0 {
            0.0
        } else {
            ((-k.b + disc.sqrt()) / (2.0 * k.a)).min(k.pwm_max)
        };
        p / PWM_PER_ACTION
    }
}

impl Vehicle for Quadrotor {
    const PLANAR: bool = false;
    const OBS_DIM: usize = OBS_DIM_3D;
    const ACTION_DIM: usize = 4;
    const Z_MIN: f64 = -1.0;
    const FALL_HEIGHT: f64 = 0.0;
    const ACTION_NAMES: &'static [&'static str] = &["motor 1", "motor 2", "motor 3", "motor 4"];

    fn observation_names(cfg: &EnvConfig) -> &'static [&'static str] {
        observation::names_3d(cfg.lookahead_targets, cfg.velocity_frame)
    }

    fn from_config(cfg: &EnvConfig) -> Result<Self> {
        expect_kind(cfg, &[EnvKind::Quadrotor3d, EnvKind::Office], "Quadrotor3d")?;
        Ok(Quadrotor {
            params: CrazyflieParams::with_coefficients(cfg.coefficients),
        })
    }

    fn action_spaces(&self) -> (BoxSpace, BoxSpace) {
        let declared = BoxSpace {
            low: vec![0.0; 4],
            high: vec![1.0; 4],
        };
        let effective = BoxSpace {
            low: vec![0.0; 4],
            high: vec![self.params.thrust.pwm_max / PWM_PER_ACTION; 4],
        };
        (declared, effective)
    }

    /// `pwm = 22000·a`, `(τ_B, F_B) = crazyflie_model(pwm)`, then `rigid_body_simple` (time from
    /// the integrator). The unused `vtol_add_wind` of the original is skipped (zero wind).
    #[inline]
    fn advance(
        &self,
        action: &[f64],
        from: &mut RigidBodyState,
        to: &mut RigidBodyState,
        dt: f64,
        opt: &SimpleOptions,
    ) {
        let pwm = [
            action[0] * PWM_PER_ACTION,
            action[1] * PWM_PER_ACTION,
            action[2] * PWM_PER_ACTION,
            action[3] * PWM_PER_ACTION,
        ];
        let w = crazyflie_model(&pwm, &self.params.thrust);
        *to = rigid_body_simple(&w, from, dt, &self.params.body, opt);
    }

    /// `‖ω_B‖`.
    #[inline]
    fn body_rate_penalty(_omega_b: &Vec3, omega_norm: f64) -> f64 {
        omega_norm
    }

    #[inline]
    fn observe(obs: &mut [f64], s: &RigidBodyState, course: &Course, after_last: NextNextAfterLast) {
        observation::write_3d(obs, s, course, after_last);
    }

    const OBS_LAYOUT: ObsLayout = ObsLayout::THREE_D;

    /// `m·s_m`, `J·s_J`, `D·s_D`, `arm·s_arm`, `κ·s_Q` and `d·s_Q`.
    fn scaled(&self, s: &Scales) -> Self {
        let mut p = self.params.clone();
        p.body = p.body.scaled(s.mass, s.inertia, s.rotation_damping);
        p.thrust.arm *= s.arm;
        p.thrust.torque_per_thrust *= s.rotor_torque;
        p.thrust.d *= s.rotor_torque;
        Quadrotor { params: p }
    }

    /// [`Quadrotor::hover_action`] on every motor.
    fn hover_action(&self, gravity: f64, action: &mut [f64]) {
        action[..4].fill(Quadrotor::hover_action(self, gravity));
    }

    /// `p_i = clamp(22000·a_i, 0, pwm_max)`, or the thrust `T(p_i)` of it.
    #[inline]
    fn actuator_target(&self, action: &[f64], input: MotorInput, u: &mut [f64; 4]) {
        let k = &self.params.thrust;
        for i in 0..4 {
            let pwm = action[i] * PWM_PER_ACTION;
            u[i] = match input {
                MotorInput::Thrust => rotor_thrust(pwm, k),
                MotorInput::Pwm => crate::sim::model::clamp(pwm, 0.0, k.pwm_max),
            };
        }
    }

    /// `T_i = s_T·m_i` (thrust) or `s_T·T(m_i)` (PWM), then [`crazyflie_wrench`] and
    /// `rigid_body_simple`.
    #[inline]
    fn advance_actuated(
        &self,
        a: &Actuators,
        from: &mut RigidBodyState,
        to: &mut RigidBodyState,
        dt: f64,
        opt: &SimpleOptions,
    ) {
        let k = &self.params.thrust;
        let mut thrust = [0.0; 4];
        for (t, &m) in thrust.iter_mut().zip(&a.values) {
            *t = a.thrust_scale
                * match a.input {
                    MotorInput::Thrust => m,
                    MotorInput::Pwm => rotor_thrust(m, k),
                };
        }
        let w = crazyflie_wrench(&thrust, k);
        *to = rigid_body_simple(&w, from, dt, &self.params.body, opt);
    }
}

/// The Crazyflie environment: Quadrotor3d with [`EnvConfig::quadrotor3d`], Office with
/// [`EnvConfig::office`] (the same code, one configuration apart).
pub type Quadrotor3d = WaypointEnv<Quadrotor>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::model::crazyflie_model;

    #[test]
    fn hover_action_balances_gravity() {
        for c in [
            crate::sim::params::Coefficients::Corrected,
            crate::sim::params::Coefficients::Uncorrected,
        ] {
            let q = Quadrotor {
                params: CrazyflieParams::with_coefficients(c),
            };
            let a = q.hover_action(9.81);
            let p = a * PWM_PER_ACTION;
            let w = crazyflie_model(&[p; 4], &q.params.thrust);
            // Total thrust = m g = 0.028 · 9.81 = 0.27468 N.
            assert!((w.force_b.z - 0.27468).abs() < 1e-12, "{c:?}: {}", w.force_b.z);
        }
        let q = Quadrotor {
            params: CrazyflieParams::crazyflie(),
        };
        // docs/models.md: pwm ≈ 37287 (a ≈ 1.695) with the corrected coefficients (the exact
        // root of 2.130295e-11 p² + 1.032633e-6 p + 5.48456e-4 = 0.06867 is p = 37286.94).
        assert!((q.hover_action(9.81) * PWM_PER_ACTION - 37286.94).abs() < 0.01);
        assert!((q.hover_action(9.81) - 1.695).abs() < 1e-3);
        assert_eq!(q.hover_action(0.0), 0.0);
    }
}
