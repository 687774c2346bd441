//! Crazyflie 2.0 quadrotor, `crazyflie_model` (docs/models.md; Förster 2015 system identification).

use crate::sim::model::Wrench;
use crate::sim::params::ThrustCoefficients;
use crate::Vec3;

/// Thrust of one motor for a PWM command: `p = clamp(pwm, 0, pwm_max)`, `T = a·p² + b·p + c` \[N\].
#[inline(always)]
pub fn rotor_thrust(pwm: f64, k: &ThrustCoefficients) -> f64 {
    let p = crate::sim::model::clamp(pwm, 0.0, k.pwm_max);
    k.a * (p * p) + k.b * p + k.c
}

/// Body wrench of the Crazyflie for four rotor thrusts `T_i` \[N\]:
/// `Q_i = κ_Q·T_i + d`, `τ_B = [arm·(T3 + T4 − T1 − T2), arm·(T2 + T3 − T1 − T4), Q1 + Q3 − Q2 − Q4]`,
/// `F_B = [0, 0, T1 + T2 + T3 + T4]` (thrust along +z_B).
#[inline(always)]
pub fn crazyflie_wrench(thrust: &[f64; 4], k: &ThrustCoefficients) -> Wrench {
    let mut torque = [0.0; 4];
    for i in 0..4 {
        torque[i] = k.torque_per_thrust * thrust[i] + k.d;
    }
    let [t1, t2, t3, t4] = *thrust;
    let [q1, q2, q3, q4] = torque;
    Wrench {
        torque_b: Vec3::new(
            (t3 + t4 - t1 - t2) * k.arm,
            (t2 + t3 - t1 - t4) * k.arm,
            q1 + q3 - q2 - q4,
        ),
        force_b: Vec3::new(0.0, 0.0, t1 + t2 + t3 + t4),
    }
}

/// Body wrench of the Crazyflie for four motor PWM commands: [`rotor_thrust`] of each, then
/// [`crazyflie_wrench`]. The thrust floor at PWM 0 is `c`, not 0.
#[inline]
pub fn crazyflie_model(pwm: &[f64; 4], k: &ThrustCoefficients) -> Wrench {
    let thrust = [
        rotor_thrust(pwm[0], k),
        rotor_thrust(pwm[1], k),
        rotor_thrust(pwm[2], k),
        rotor_thrust(pwm[3], k),
    ];
    crazyflie_wrench(&thrust, k)
}
