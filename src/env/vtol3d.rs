//! Vtol3d: the ETH flying-wing tailsitter in full 3D, with its wing (docs/environments.md, Vtol3d;
//! not in the original, whose tailsitter flies only in the x–z plane).
//!
//! Step: actions `[f_r, f_l, δ_r, δ_l]` (rotor thrusts \[N\], flap angles \[rad\]) → clamped to
//! the model's limits → `vtol_model(v_B + R_Wᵀ·wind, a)` (lift, drag, flap and propeller
//! moments: docs/models.md) → `rigid_body_simple`, with no planar restriction. The observation is
//! the 3D quadrotor's (21 entries: position, the body axes x_B (the nose) and z_B (the wing's lift
//! axis), v_B, ω_B, the two target vectors); reward and termination are the 2D env's with the
//! body-rate penalty `‖ω_B‖` of the 3D env; the episode ends below z = −5 m, the fall penalty is
//! paid below z = −2 m, as in vtol2d. The env key `wing` adds a side force and a stall to the
//! model ([`WingTerms`]; none by default).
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
use crate::sim::model::{add_wind, clamp_actuators, vtol_wrench_with, WingTerms};
use crate::sim::params::VtolParams;
use crate::Vec3;

/// The tailsitter in 3D as an environment vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Tailsitter {
    /// `eth_vtol_param`.
    pub params: VtolParams,
    /// The terms added to the model (env key `wing`; none by default).
    pub wing: WingTerms,
}

impl Tailsitter {
    /// The step of [`Vehicle::advance`] from the clamped actuators `a`.
    #[inline(always)]
    fn integrate(
        &self,
        a: &[f64; 4],
        s: &RigidBodyState,
        to: &mut RigidBodyState,
        dt: f64,
        opt: &SimpleOptions,
    ) {
        let v_in_wind = add_wind(&s.v_b, &s.r_w, &Vec3::zeros());
        let w = vtol_wrench_with(&v_in_wind, a, &self.params, &self.wing);
        *to = rigid_body_simple(&w, s, dt, &self.params.body, opt);
    }
}

impl Vehicle for Tailsitter {
    const PLANAR: bool = false;
    const OBS_DIM: usize = OBS_DIM_3D;
    const ACTION_DIM: usize = 4;
    const Z_MIN: f64 = -5.0;
    const FALL_HEIGHT: f64 = -2.0;
    const ACTION_NAMES: &'static [&'static str] = &[
        "right rotor thrust f_r [N]",
        "left rotor thrust f_l [N]",
        "right flap angle delta_r [rad]",
        "left flap angle delta_l [rad]",
    ];

    fn observation_names(cfg: &EnvConfig) -> &'static [&'static str] {
        observation::names_3d(cfg.lookahead_targets, cfg.velocity_frame)
    }

    fn from_config(cfg: &EnvConfig) -> Result<Self> {
        expect_kind(cfg, &[EnvKind::Vtol3d], "Vtol3d")?;
        Ok(Tailsitter {
            params: VtolParams::eth_vtol(),
            wing: cfg.wing.unwrap_or_default(),
        })
    }

    /// The model's clamps, declared and effective alike: `f ∈ [f_min, f_max]` (0.1–1.2 N),
    /// `δ ∈ [δ_min, δ_max]` (−0.87–0.79 rad).
    fn action_spaces(&self) -> (BoxSpace, BoxSpace) {
        let p = &self.params;
        let space = BoxSpace {
            low: vec![p.f_min, p.f_min, p.delta_min, p.delta_min],
            high: vec![p.f_max, p.f_max, p.delta_max, p.delta_max],
        };
        (space.clone(), space)
    }

    #[inline]
    fn advance(
        &self,
        action: &[f64],
        s: &mut RigidBodyState,
        to: &mut RigidBodyState,
        dt: f64,
        opt: &SimpleOptions,
    ) {
        let a = clamp_actuators(&[action[0], action[1], action[2], action[3]], &self.params);
        self.integrate(&a, s, to, dt, opt);
    }

    /// `‖ω_B‖`, as the 3D quadrotor env.
    #[inline]
    fn body_rate_penalty(_omega_b: &Vec3, omega_norm: f64) -> f64 {
        omega_norm
    }

    #[inline]
    fn observe(obs: &mut [f64], s: &RigidBodyState, course: &Course, after_last: NextNextAfterLast) {
        observation::write_3d(obs, s, course, after_last);
    }

    const OBS_LAYOUT: ObsLayout = ObsLayout::THREE_D;

    /// `m·s_m`, `J·s_J` and the propeller offset `l·s_arm` (the config refuses the rotor-torque
    /// and damping scales; thrust is applied by [`Vehicle::advance_actuated`]).
    fn scaled(&self, s: &Scales) -> Self {
        Tailsitter {
            params: self.params.scaled(s.mass, s.inertia, s.arm),
            wing: self.wing,
        }
    }

    /// Both rotors at [`VtolParams::hover_thrust`], both flaps at the trim `δ* = −b_pitch/c_pitch`
    /// (−0.0342 rad), where the propeller wash's pitch moment vanishes (docs/environments.md,
    /// Vtol3d); with the ETH parameters' `kl3 = kd3 = 0` an equilibrium.
    fn hover_action(&self, gravity: f64, action: &mut [f64]) {
        let f = self.params.hover_thrust(gravity);
        let trim = -self.params.b_pitch / self.params.c_pitch;
        action[..4].copy_from_slice(&[f, f, trim, trim]);
    }

    /// The clamped command: rotor thrusts and flap angles (the config refuses PWM and motor lag).
    #[inline]
    fn actuator_target(&self, action: &[f64], _input: MotorInput, u: &mut [f64; 4]) {
        *u = clamp_actuators(&[action[0], action[1], action[2], action[3]], &self.params);
    }

    /// The rotor forces `s_T·m_r`, `s_T·m_l` and the flap angles as they are, then as
    /// [`Vehicle::advance`].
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
        self.integrate(&[s * m[0], s * m[1], m[2], m[3]], from, to, dt, opt);
    }
}

/// The 3D tailsitter environment ([`EnvConfig::vtol3d`]).
pub type Vtol3d = WaypointEnv<Tailsitter>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Environment;
    use crate::sim::model::vtol_model;
    use crate::Mat3;

    /// The env: 4 actions with the model's limits, the 21 observations of the 3D layout starting
    /// nose-up at the origin, and the trimmed hover, which holds the start state exactly until
    /// the time limit ends the episode.
    #[test]
    fn the_env_has_the_models_spaces_and_the_3d_observation() {
        let mut e = Vtol3d::new(&EnvConfig::vtol3d()).unwrap();
        let spec = e.spec();
        assert_eq!(
            (spec.obs_dim(), spec.action_space.low.clone()),
            (21, vec![0.1, 0.1, -0.87, -0.87])
        );
        assert_eq!(spec.action_space.high, vec![1.2, 1.2, 0.79, 0.79]);
        let obs = e
            .reset_on(&[
                Vec3::zeros(),
                Vec3::new(3.0, -2.0, 4.0),
                Vec3::new(6.0, 1.0, 9.0),
                Vec3::new(0.0, 0.0, 12.0),
                Vec3::new(1.0, 1.0, 15.0),
                Vec3::new(1.0, 1.0, 16.0),
            ])
            .unwrap()
            .to_vec();
        assert_eq!(
            &obs[..9],
            &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0],
            "position, x_B up, z_B along −y"
        );
        assert_eq!(&obs[15..18], &[3.0, -2.0, 4.0]);
        let mut a = [0.0; 4];
        e.vehicle().hover_action(9.81, &mut a);
        let mut steps = 0;
        loop {
            steps += 1;
            if e.step(&a).unwrap().done() {
                break;
            }
        }
        let st = e.state();
        assert_eq!(steps, 5 * 120, "the time limit of 5 targets × 3 s");
        assert_eq!(
            (st.x_w, st.v_b, st.omega_b),
            (Vec3::zeros(), Vec3::zeros(), Vec3::zeros())
        );
    }

    /// At rest, both rotors at m·g/2 and the flaps at the trim `δ* = −b_pitch/c_pitch`: the
    /// propeller wash's pitch moment `2(b_pitch + c_pitch δ*)·v²` vanishes, roll and yaw cancel
    /// between the equal rotors, and so does the propeller torque: no moment at all (docs/models.md).
    #[test]
    fn the_hover_action_is_trimmed() {
        let t = Tailsitter {
            params: VtolParams::eth_vtol(),
            wing: WingTerms::default(),
        };
        let mut a = [0.0; 4];
        t.hover_action(9.81, &mut a);
        let f = 0.15 * 9.81 / 2.0;
        let trim = -7.46e-6 / 2.18e-4;
        assert!((a[0] - f).abs() < 1e-15 && a[0] == a[1], "{a:?}");
        assert!((a[2] - trim).abs() < 1e-15 && a[2] == a[3], "{a:?}");
        let w = vtol_model(&Vec3::zeros(), &a, &t.params);
        assert!(w.torque_b.norm() < 1e-18, "{:?}", w.torque_b);
        assert_eq!(w.force_b.y, 0.0);
    }

    fn state(r_w: Mat3, v_b: Vec3) -> RigidBodyState {
        RigidBodyState {
            x_w: Vec3::zeros(),
            v_b,
            r_w,
            omega_b: Vec3::zeros(),
            t: 0.0,
        }
    }

    /// The wing carries it: nose level along world x with the lift axis z_B down-to-up
    /// (`R = [0 0 1; 0 1 0; −1 0 0]ᵀ`-like: x_B = e_x, z_B = e_z), 12 m/s along the nose and a small
    /// angle of attack. The model's body force along z_B is the lift (non-zero, of the sign that
    /// lifts), and the env's step changes the velocity by `F/m·Δt` plus gravity, as
    /// `rigid_body_simple` says.
    #[test]
    fn forward_flight_makes_lift_on_the_wing() {
        let t = Tailsitter {
            params: VtolParams::eth_vtol(),
            wing: WingTerms::default(),
        };
        let r = Mat3::identity();
        let alpha: f64 = 0.08;
        let v_b = Vec3::new(12.0 * alpha.cos(), 0.0, 12.0 * alpha.sin());
        let a = [0.3, 0.3, 0.0, 0.0];
        let w = vtol_model(&v_b, &a, &t.params);
        assert!(
            w.force_b.z.abs() > 0.1 * t.params.body.mass() * 9.81,
            "lift {:?}",
            w.force_b
        );
        let (mut from, mut to) = (state(r, v_b), state(r, v_b));
        t.advance(&a, &mut from, &mut to, 0.025, &SimpleOptions::default());
        assert!((to.v_b - v_b).norm() > 1e-6);
    }

    /// The planar special case: vtol2d's step is vtol3d's wrench with `F_z`, `τ_x`, `τ_y` (and
    /// `v_z`, `ω_x`, `ω_y` of the state) zeroed, through the same integrator, bit for bit. Out of
    /// the plane the wing's moments are not zero: with no flap deflection the propeller wash
    /// pitches and rolls the body, which the 2D restriction hides.
    #[test]
    fn the_2d_env_is_the_3d_model_with_the_restriction() {
        let t3 = Tailsitter {
            params: VtolParams::eth_vtol(),
            wing: WingTerms::default(),
        };
        let t2 = crate::env::PlanarTailsitter {
            params: VtolParams::eth_vtol(),
        };
        let r = Mat3::from_row_slice(&crate::env::config::VTOL2D_ROTATION.concat());
        let opt = SimpleOptions::default();
        for (v, a) in [
            (Vec3::new(2.0, -1.0, 0.0), [0.9, 0.7]),
            (Vec3::new(0.0, 3.0, 0.0), [0.2, 1.1]),
        ] {
            let mut s = state(r, v);
            s.omega_b = Vec3::new(0.0, 0.0, 0.4);
            let a4 = [a[0], a[1], 0.0, 0.0];
            let mut w = vtol_model(&v, &a4, &t3.params);
            assert!(w.torque_b.x != 0.0 && w.torque_b.y != 0.0, "{w:?}");
            (w.force_b.z, w.torque_b.x, w.torque_b.y) = (0.0, 0.0, 0.0);
            let restricted = rigid_body_simple(&w, &s, 0.025, &t3.params.body, &opt);
            let (mut f2, mut to2) = (s, s);
            t2.advance(&a, &mut f2, &mut to2, 0.025, &opt);
            assert_eq!(restricted, to2);
            let (mut f3, mut to3) = (s, s);
            t3.advance(&a4, &mut f3, &mut to3, 0.025, &opt);
            assert_ne!(to3, to2, "out of the plane the 3D step differs");
        }
    }

    /// `[wing]` from a config reaches the vehicle, and each term changes only its own entry of
    /// the wrench: the side force `F_y = −k_Y v_y |v_y|` (here −0.025·3·3 = −0.225 N), the stall
    /// the lift `F_z` by its factor `1 − (1 − p)σ(α)` (at α = 40°, well past α₀ = 15°: ½); drag,
    /// thrust and every moment stay the model's.
    #[test]
    fn the_wing_terms_change_only_the_side_force_and_the_lift() {
        let cfg = EnvConfig::from_toml_str(
            "env = \"vtol3d\"\n[wing]\nside_force = 0.025\nstall = { angle = 0.26 }\n",
            "t",
        )
        .unwrap();
        let e = Vtol3d::new(&cfg).unwrap();
        let t = e.vehicle();
        assert_eq!(t.wing.side_force, 0.025);
        let stall = t.wing.stall.unwrap();
        assert_eq!(
            (stall.angle, stall.sharpness, stall.post_stall),
            (0.26, 50.0, 0.5)
        );
        let alpha = 40f64.to_radians();
        let v_b = Vec3::new(8.0 * alpha.cos(), 3.0, 8.0 * alpha.sin());
        let a = [0.6, 0.5, 0.1, -0.2];
        let model = vtol_model(&v_b, &a, &t.params);
        let with = vtol_wrench_with(&v_b, &a, &t.params, &t.wing);
        assert_eq!(with.torque_b, model.torque_b);
        assert_eq!((with.force_b.x, model.force_b.y), (model.force_b.x, 0.0));
        assert!((with.force_b.y + 0.225).abs() < 1e-15, "{with:?}");
        assert!((with.force_b.z - 0.5 * model.force_b.z).abs() < 1e-9 * model.force_b.z.abs());
        // No term on: the faithful wrench bit for bit, and a config without `[wing]` has none.
        assert_eq!(
            vtol_wrench_with(&v_b, &a, &t.params, &WingTerms::default()),
            model
        );
        assert_eq!(
            Vtol3d::new(&EnvConfig::vtol3d()).unwrap().vehicle().wing,
            WingTerms::default()
        );
    }

    /// `[wing]` belongs to vtol3d: the other envs refuse it, naming the key.
    #[test]
    fn only_vtol3d_takes_wing_terms() {
        for env in ["vtol2d", "quadrotor3d", "office"] {
            let text = format!("env = \"{env}\"\n[wing]\nside_force = 0.01\n");
            let e = EnvConfig::from_toml_str(&text, "t").unwrap_err().to_string();
            assert!(e.contains("wing") && e.contains(env), "{e}");
        }
        let e = EnvConfig::from_toml_str("env = \"vtol3d\"\n[wing]\nside_force = 2.0\n", "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("wing.side_force") && e.contains("[0, 1]"), "{e}");
    }
}
