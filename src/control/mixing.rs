//! The Crazyflie firmware's legacy power distribution (quadrotor "X" mixing).

/// Four motor commands \[PWM\] from the collective thrust command `thrust` \[PWM\] and the rate
/// loops' roll, pitch and yaw outputs \[PWM\].
///
/// ```text
/// r = roll/2,  p = −pitch/2      (the firmware's pitch follows the left-hand rule)
/// m1 = T − r + p + y,   m2 = T − r − p − y,   m3 = T + r − p + y,   m4 = T + r + p − y
/// ```
///
/// Nothing is clamped here; `crazyflie_model` clamps each command to [0, 65535]. With the motor
/// layout of `docs/frames.md`, positive `roll`, `pitch`, `yaw` give positive body torques about
/// x, y, z: `T3 + T4 − T1 − T2 ∝ 2·roll`, `T2 + T3 − T1 − T4 ∝ 2·pitch`, `Q1 + Q3 − Q2 − Q4 ∝ 4·yaw`
/// (to first order in the PWM differences).
#[inline]
pub fn power_distribution_legacy(roll: f64, pitch: f64, yaw: f64, thrust: f64) -> [f64; 4] {
    let r = roll / 2.0;
    let p = -(pitch / 2.0);
    [
        thrust - r + p + yaw,
        thrust - r - p - yaw,
        thrust + r - p + yaw,
        thrust + r + p - yaw,
    ]
}
