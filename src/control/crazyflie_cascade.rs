//! The Crazyflie firmware's cascaded PID controller as Flyonic ships it: position → body-frame
//! velocity → ZYX Euler attitude (degrees) → body rates → legacy power distribution.

use crate::control::euler::euler_zyx;
use crate::control::mixing::power_distribution_legacy;
use crate::control::pid::{Pid, PidGains};
use crate::error::{Error, Result};
use crate::sim::integrate::RigidBodyState;
use crate::sim::model::clamp;
use crate::Vec3;
use std::f64::consts::PI;

/// What the rate loops compare their set-point (deg/s, from the attitude loops) with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RateFeedback {
    /// The body rates `ω_B` as the simulator gives them, in rad/s (upstream: a unit mismatch,
    /// the measured rate is 57.3× too small for the deg/s set-point).
    Radians,
    /// `ω_B·180/π` in deg/s, as the firmware's gyro reports them.
    Degrees,
}

/// Gains, limits and options of the cascade. Presets: [`CascadeParams::upstream`] (default),
/// [`CascadeParams::notebook`], [`CascadeParams::tuned`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CascadeParams {
    /// Position loops, x, y, z in W: position \[m\] → desired velocity in W \[m/s\]. Default: P 10.
    pub position: PidGains,
    /// Body x and y velocity loops: velocity \[m/s\] → desired pitch / (negated) roll \[deg\].
    /// Default: (25, 1, 1000, 0, 0).
    pub velocity_xy: PidGains,
    /// Body z velocity loop: velocity \[m/s\] → raw thrust, scaled by `thrust_scale`.
    /// Default: (25, 15, 1000, 0, 0).
    pub velocity_z: PidGains,
    /// Roll and pitch attitude loops: angle \[deg\] → desired rate \[deg/s\]. Default: (6, 3, 20, 0, 0).
    pub attitude_roll_pitch: PidGains,
    /// Yaw attitude loop: angle \[deg\] → desired rate \[deg/s\]. Default: (6, 1, 360, 0.35, 0).
    pub attitude_yaw: PidGains,
    /// Roll and pitch rate loops: rate → motor differential \[PWM\]. Default: (250, 500, 33.3, 2.5, 0).
    pub rate_roll_pitch: PidGains,
    /// Yaw rate loop: rate → motor differential \[PWM\]. Default: (120, 16.7, 166.7, 0, 0).
    pub rate_yaw: PidGains,
    /// Thrust command per unit of the z-velocity loop output \[PWM\]. Default: 1000.
    pub thrust_scale: f64,
    /// Thrust command added to the scaled output, meant as the hover command \[PWM\]. Default: 50000
    /// (the notebook: 5000).
    pub thrust_base: f64,
    /// Lower clamp of the thrust command \[PWM\]. Default: 2000.
    pub thrust_min: f64,
    /// Upper clamp of the thrust command \[PWM\] (UINT16). Default: 65535.
    pub thrust_max: f64,
    /// Clamp of the desired roll angle, ±\[deg\]. Default: 20.
    pub roll_limit_deg: f64,
    /// Clamp of the desired pitch angle, ±\[deg\]. Default: 20.
    pub pitch_limit_deg: f64,
    /// Clamp of the desired yaw rate, ±\[deg/s\]. Default: 20.
    pub yaw_rate_limit: f64,
    /// Clamp of each desired body velocity component, ±\[m/s\], before the velocity loops.
    /// Default: none (upstream); the notebook: 2.
    pub velocity_limit: Option<f64>,
    /// Units of the measured body rates in the rate loops. Default: [`RateFeedback::Radians`].
    pub rate_feedback: RateFeedback,
    /// Yaw set-point \[deg\]. Default: 0 (hard-coded upstream).
    pub yaw_setpoint_deg: f64,
}

impl Default for CascadeParams {
    fn default() -> Self {
        CascadeParams::upstream()
    }
}

impl CascadeParams {
    /// Upstream Flyonic's `init_crazyflie_controller()` (`src/CrazyflieController.jl`), with the
    /// firmware's attitude and rate gains.
    pub const fn upstream() -> Self {
        CascadeParams {
            position: PidGains::p(10.0),
            velocity_xy: PidGains::new(25.0, 1.0, 1000.0, 0.0, 0.0),
            velocity_z: PidGains::new(25.0, 15.0, 1000.0, 0.0, 0.0),
            attitude_roll_pitch: PidGains::new(6.0, 3.0, 20.0, 0.0, 0.0),
            attitude_yaw: PidGains::new(6.0, 1.0, 360.0, 0.35, 0.0),
            rate_roll_pitch: PidGains::new(250.0, 500.0, 33.3, 2.5, 0.0),
            rate_yaw: PidGains::new(120.0, 16.7, 166.7, 0.0, 0.0),
            thrust_scale: 1000.0,
            thrust_base: 50000.0,
            thrust_min: 2000.0,
            thrust_max: 65535.0,
            roll_limit_deg: 20.0,
            pitch_limit_deg: 20.0,
            yaw_rate_limit: 20.0,
            velocity_limit: None,
            rate_feedback: RateFeedback::Radians,
            yaw_setpoint_deg: 0.0,
        }
    }

    /// The paper repository's notebook copy (`init_crazyflie_controller2(2)`): position P 1,
    /// thrust base 5000 (the hover command of the uncorrected thrust coefficients) and a 2 m/s
    /// body-velocity limit; everything else as [`CascadeParams::upstream`].
    pub const fn notebook() -> Self {
        let mut p = CascadeParams::upstream();
        p.position = PidGains::p(1.0);
        p.thrust_base = 5000.0;
        p.velocity_limit = Some(2.0);
        p
    }

    /// Gains tuned here for speed on the office track (corrected coefficients, gravity on,
    /// Δt = 0.025 s): the best of `flyonic tune-pid --evaluations 400 --seed 3` (seeded random
    /// search, `controller::tune`; 5.000 s lap with the look-ahead
    /// [`TUNED_LOOKAHEAD`](crate::control::preset::TUNED_LOOKAHEAD)). Rate feedback in deg/s, 59.6° tilt
    /// limit, 14.5 m/s velocity limit; the other loops as upstream.
    pub const fn tuned() -> Self {
        let mut p = CascadeParams::upstream();
        p.position.kp = 1.2467325368316575;
        p.velocity_xy.kp = 91.39100230283047;
        p.attitude_roll_pitch.kp = 19.999999999999996;
        p.rate_roll_pitch = PidGains::new(
            14.231187263909721,
            4.553536916397139,
            33.3,
            1.0017095669901472,
            0.0,
        );
        p.thrust_base = 39863.940952592005;
        p.roll_limit_deg = 59.6175219086658;
        p.pitch_limit_deg = 59.6175219086658;
        p.velocity_limit = Some(14.455887533870303);
        p.rate_feedback = RateFeedback::Degrees;
        p
    }

    /// Errors on a non-finite value or a negative limit.
    pub fn validate(&self) -> Result<()> {
        let loops = [
            ("position", &self.position),
            ("velocity_xy", &self.velocity_xy),
            ("velocity_z", &self.velocity_z),
            ("attitude_roll_pitch", &self.attitude_roll_pitch),
            ("attitude_yaw", &self.attitude_yaw),
            ("rate_roll_pitch", &self.rate_roll_pitch),
            ("rate_yaw", &self.rate_yaw),
        ];
        for (name, g) in loops {
            for (key, v) in [("kp", g.kp), ("ki", g.ki), ("kd", g.kd), ("kff", g.kff)] {
                if !v.is_finite() {
                    return Err(Error::invalid(format!("{name}.{key}"), v, "must be finite"));
                }
            }
            non_negative(&format!("{name}.i_limit"), g.i_limit)?;
        }
        for (key, v) in [
            ("thrust_scale", self.thrust_scale),
            ("thrust_base", self.thrust_base),
            ("yaw_setpoint_deg", self.yaw_setpoint_deg),
        ] {
            if !v.is_finite() {
                return Err(Error::invalid(key, v, "must be finite"));
            }
        }
        non_negative("thrust_min", self.thrust_min)?;
        if !(self.thrust_max.is_finite() && self.thrust_max >= self.thrust_min) {
            return Err(Error::invalid(
                "thrust_max",
                self.thrust_max,
                "must be finite and ≥ thrust_min",
            ));
        }
        non_negative("roll_limit_deg", self.roll_limit_deg)?;
        non_negative("pitch_limit_deg", self.pitch_limit_deg)?;
        non_negative("yaw_rate_limit", self.yaw_rate_limit)?;
        if let Some(v) = self.velocity_limit {
            non_negative("velocity_limit", v)?;
        }
        Ok(())
    }
}

fn non_negative(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(field, v, "must be finite and ≥ 0"))
    }
}

/// The cascade and the state of its 12 PID loops (all zero at start and after [`reset`]).
///
/// [`reset`]: CrazyflieCascade::reset
#[derive(Debug, Clone, PartialEq)]
pub struct CrazyflieCascade {
    params: CascadeParams,
    position: [Pid; 3],
    velocity: [Pid; 3],
    attitude: [Pid; 3],
    rate: [Pid; 3],
}

/// Names of the loops in [`CrazyflieCascade::loops`] order.
pub const LOOP_NAMES: [&str; 12] = [
    "position_x",
    "position_y",
    "position_z",
    "velocity_x",
    "velocity_y",
    "velocity_z",
    "attitude_roll",
    "attitude_pitch",
    "attitude_yaw",
    "rate_roll",
    "rate_pitch",
    "rate_yaw",
];

impl CrazyflieCascade {
    /// A cascade with zero state; errors if `params` are invalid ([`CascadeParams::validate`]).
    pub fn new(params: CascadeParams) -> Result<Self> {
        params.validate()?;
        let p = &params;
        Ok(CrazyflieCascade {
            params,
            position: [Pid::new(p.position); 3],
            velocity: [
                Pid::new(p.velocity_xy),
                Pid::new(p.velocity_xy),
                Pid::new(p.velocity_z),
            ],
            attitude: [
                Pid::new(p.attitude_roll_pitch),
                Pid::new(p.attitude_roll_pitch),
                Pid::new(p.attitude_yaw),
            ],
            rate: [
                Pid::new(p.rate_roll_pitch),
                Pid::new(p.rate_roll_pitch),
                Pid::new(p.rate_yaw),
            ],
        })
    }

    /// The parameters.
    pub fn params(&self) -> &CascadeParams {
        &self.params
    }

    /// The loops, in [`LOOP_NAMES`] order (x, y, z; roll, pitch, yaw).
    pub fn loops(&self) -> impl Iterator<Item = &Pid> {
        self.position
            .iter()
            .chain(&self.velocity)
            .chain(&self.attitude)
            .chain(&self.rate)
    }

    /// Every loop back to zero state.
    pub fn reset(&mut self) {
        for pid in self
            .position
            .iter_mut()
            .chain(&mut self.velocity)
            .chain(&mut self.attitude)
            .chain(&mut self.rate)
        {
            pid.reset();
        }
    }

    /// Four motor commands \[PWM\] for vehicle state `s` (its `x_w`, `v_b`, `r_w`, `omega_b`), the
    /// desired position `x_des_w` and the step `dt` \[s\]. Allocation-free.
    ///
    /// ```text
    /// v*_W = PID_pos(x*_W, x_W)                                   per axis, W frame
    /// v*_B = R_Wᵀ v*_W, each component clamped to ±velocity_limit (if set)
    /// θ* = clamp(PID_vx(v*_Bx, v_Bx), ±pitch_limit)               \[deg\]
    /// φ* = clamp(−PID_vy(v*_By, v_By), ±roll_limit)               \[deg\]
    /// T  = clamp(PID_vz(v*_Bz, v_Bz)·thrust_scale + thrust_base, thrust_min, thrust_max)
    /// (ψ, θ, φ) = euler_zyx(R_W)·180/π                            \[deg\]
    /// p* = PID_roll(φ*, φ),  q* = PID_pitch(θ*, θ)                \[deg/s\]
    /// e_ψ = ψ* − ψ, then −360 if e_ψ > 180, +360 if e_ψ < −180 (once)
    /// r* = clamp(PID_yaw(e_ψ + ψ, ψ), ±yaw_rate_limit)
    /// (u_r, u_p, u_y) = PID_rate((p*, q*, r*), ω_B)               ω_B in rad/s upstream
    /// motors = power_distribution_legacy(u_r, u_p, u_y, T)
    /// ```
    pub fn step(&mut self, s: &RigidBodyState, x_des_w: &Vec3, dt: f64) -> [f64; 4] {
        let p = &self.params;
        let [px, py, pz] = &mut self.position;
        let v_des_w = Vec3::new(
            px.update(x_des_w.x, s.x_w.x, dt),
            py.update(x_des_w.y, s.x_w.y, dt),
            pz.update(x_des_w.z, s.x_w.z, dt),
        );
        let mut v_des_b = s.r_w.tr_mul(&v_des_w);
        if let Some(l) = p.velocity_limit {
            v_des_b = v_des_b.map(|v| clamp(v, -l, l));
        }

        let [vx, vy, vz] = &mut self.velocity;
        let pitch_des = clamp(
            vx.update(v_des_b.x, s.v_b.x, dt),
            -p.pitch_limit_deg,
            p.pitch_limit_deg,
        );
        let roll_des = clamp(
            -vy.update(v_des_b.y, s.v_b.y, dt),
            -p.roll_limit_deg,
            p.roll_limit_deg,
        );
        let thrust_raw = vz.update(v_des_b.z, s.v_b.z, dt);
        let thrust = clamp(
            thrust_raw * p.thrust_scale + p.thrust_base,
            p.thrust_min,
            p.thrust_max,
        );

        let [yaw, pitch, roll] = euler_zyx(&s.r_w).map(|a| a * 180.0 / PI);
        let [a_roll, a_pitch, a_yaw] = &mut self.attitude;
        let roll_rate_des = a_roll.update(roll_des, roll, dt);
        let pitch_rate_des = a_pitch.update(pitch_des, pitch, dt);
        let yaw_error = wrap_yaw_error(p.yaw_setpoint_deg - yaw);
        let yaw_rate_des = clamp(
            a_yaw.update(yaw_error + yaw, yaw, dt),
            -p.yaw_rate_limit,
            p.yaw_rate_limit,
        );

        let w = match p.rate_feedback {
            RateFeedback::Radians => s.omega_b,
            RateFeedback::Degrees => s.omega_b.map(|w| w * 180.0 / PI),
        };
        let [r_roll, r_pitch, r_yaw] = &mut self.rate;
        let roll_out = r_roll.update(roll_rate_des, w.x, dt);
        let pitch_out = r_pitch.update(pitch_rate_des, w.y, dt);
        let yaw_out = r_yaw.update(yaw_rate_des, w.z, dt);
        power_distribution_legacy(roll_out, pitch_out, yaw_out, thrust)
    }
}

/// The firmware's single-step yaw-error wrap \[deg\]: `e − 360` if `e > 180`, `e + 360` if
/// `e < −180`, else `e` (±180 itself is kept; errors beyond ±540 stay outside ±180).
#[inline]
pub fn wrap_yaw_error(e: f64) -> f64 {
    if e > 180.0 {
        e - 360.0
    } else if e < -180.0 {
        e + 360.0
    } else {
        e
    }
}
