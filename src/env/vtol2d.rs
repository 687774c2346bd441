//! Vtol2d: the ETH flying-wing tailsitter restricted to the world x–z plane (docs/environments.md).
//!
//! Step: actions `[f_r, f_l]` → `vtol_model(v_B + R_Wᵀ·wind, [f_r, f_l, 0, 0])`, then the 2D
//! restriction (docs/environments.md, The 2D restriction), then `rigid_body_simple`; 11 observations;
//! episode ends below z = −5 m; fall penalty below z = −2 m; body-rate penalty `|ω_z|`.

use crate::env::config::{EnvConfig, NextNextAfterLast};
use crate::env::course::Course;
use crate::env::environment::BoxSpace;
use crate::env::kind::EnvKind;
use crate::env::observation::{self, OBS_DIM_2D};
use crate::env::perturb::config::{MotorInput, Scales};
use crate::env::vehicle::{Actuators, ObsLayout, Vehicle};
use crate::env::waypoint_env::{expect_kind, WaypointEnv};
use crate::error::Result;
use crate::sim::integrate::{rigid_body_simple, RigidBodyState, SimpleOptions};
use crate::sim::model::{add_wind, clamp_actuators, vtol_wrench};
use crate::sim::params::VtolParams;
use crate::Vec3;

/// The tailsitter in the plane as an environment vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarTailsitter {
    /// `eth_vtol_param`.
    pub params: VtolParams,
}

impl PlanarTailsitter {
    /// Rotor thrust that holds the weight with the nose up ([`VtolParams::hover_thrust`]).
    pub fn hover_thrust(&self, gravity: f64) -> f64 {
        self.params.hover_thrust(gravity)
    }
}

impl Vehicle for PlanarTailsitter {
    const PLANAR: bool = true;
    const OBS_DIM: usize = OBS_DIM_2D;
    const ACTION_DIM: usize = 2;
    const Z_MIN: f64 = -5.0;
    const FALL_HEIGHT: f64 = -2.0;
    const ACTION_NAMES: &'static [&'static str] =
        &["right rotor thrust f_r [N]", "left rotor thrust f_l [N]"];

    fn observation_names(_cfg: &EnvConfig) -> &'static [&'static str] {
        &observation::NAMES_2D
    }

    fn from_config(cfg: &EnvConfig) -> Result<Self> {
        expect_kind(cfg, &[EnvKind::Vtol2d], "Vtol2d")?;
        Ok(PlanarTailsitter {
            params: VtolParams::eth_vtol(),
        })
    }

    fn action_spaces(&self) -> (BoxSpace, BoxSpace) {
        let declared = BoxSpace {
            low: vec![0.0; 2],
            high: vec![2.0; 2],
        };
        let effective = BoxSpace {
            low: vec![self.params.f_min; 2],
            high: vec![self.params.f_max; 2],
        };
        (declared, effective)
    }

    /// The model sees the wind-corrected velocity *before* the restriction; then
    /// `F_z = 0`, `τ_x = τ_y = 0`, and in the state `v_z = 0`, `ω_x = ω_y = 0`; then
    /// `rigid_body_simple`. (The original discards the integrator's time and adds Δt later; the
    /// value is the same `t + Δt`.)
    #[inline]
    fn advance(
        &self,
        action: &[f64],
        s: &mut RigidBodyState,
        to: &mut RigidBodyState,
        dt: f64,
        opt: &SimpleOptions,
    ) {
        let a = clamp_actuators(&[action[0], action[1], 0.0, 0.0], &self.params);
        self.integrate(&a, s, to, dt, opt);
    }

    /// `|ω_B,z|` (the 2D notebook's `norm(ω_B[3])`).
    #[inline]
    fn body_rate_penalty(omega_b: &Vec3, _omega_norm: f64) -> f64 {
        omega_b.z.abs()
    }

    #[inline]
    fn observe(obs: &mut [f64], s: &RigidBodyState, course: &Course, after_last: NextNextAfterLast) {
        observation::write_2d(obs, s, course, after_last);
    }

    const OBS_LAYOUT: ObsLayout = ObsLayout {
        position: 0..2,
        target: 7..9,
        attitude: 2..4,
        velocity: 4..6,
        rate: 6..7,
    };

    /// `m·s_m`, `J·s_J` and the propeller offset `l·s_arm` (the config refuses the other scales
    /// but thrust, which [`Vehicle::advance_actuated`] applies).
    fn scaled(&self, s: &Scales) -> Self {
        PlanarTailsitter {
            params: self.params.scaled(s.mass, s.inertia, s.arm),
        }
    }

    /// [`PlanarTailsitter::hover_thrust`] on both rotors.
    fn hover_action(&self, gravity: f64, action: &mut [f64]) {
        action[..2].fill(self.hover_thrust(gravity));
    }

    /// `f = clamp(a, f_min, f_max)` for both rotors (thrust only: the config refuses PWM).
    #[inline]
    fn actuator_target(&self, action: &[f64], _input: MotorInput, u: &mut [f64; 4]) {
        *u = clamp_actuators(&[action[0], action[1], 0.0, 0.0], &self.params);
    }

    /// The rotor forces `s_T·m_r`, `s_T·m_l` (already inside the limits, not clamped again),
    /// then as [`Vehicle::advance`].
    #[inline]
    fn advance_actuated(
        &self,
        a: &Actuators,
        from: &mut RigidBodyState,
        to: &mut RigidBodyState,
        dt: f64,
        opt: &SimpleOptions,
    ) {
        let (s, m) = (a.thrust_scale, &a.values);
        self.integrate(&[s * m[0], s * m[1], 0.0, 0.0], from, to, dt, opt);
    }
}

impl PlanarTailsitter {
    /// The step of [`Vehicle::advance`] from the clamped actuators `a`.
    #[inline(always)]
    fn integrate(
        &self,
        a: &[f64; 4],
        s: &mut RigidBodyState,
        to: &mut RigidBodyState,
        dt: f64,
        opt: &SimpleOptions,
    ) {
        let v_in_wind = add_wind(&s.v_b, &s.r_w, &Vec3::zeros());
        let mut w = vtol_wrench(&v_in_wind, a, &self.params);
        w.force_b.z = 0.0;
        s.v_b.z = 0.0;
        w.torque_b.x = 0.0;
        w.torque_b.y = 0.0;
        s.omega_b.x = 0.0;
        s.omega_b.y = 0.0;
        *to = rigid_body_simple(&w, s, dt, &self.params.body, opt);
    }
}

/// The 2D tailsitter environment ([`EnvConfig::vtol2d`]).
pub type Vtol2d = WaypointEnv<PlanarTailsitter>;
