//! Simplified "brett" VTOL3 model, `MC_model` (docs/models.md). Used by no environment.

use crate::sim::model::Wrench;
use crate::sim::params::McParams;
use crate::Vec3;

/// Body wrench of the brett VTOL3 for four PWM commands.
///
/// `a1 = (p1 − f_shift)·f_scale`, `a2 = (p2 − f_shift)·f_scale`, `a3 = (p3 − δr_shift)·δ_scale`,
/// `a4 = (p4 − δl_shift)·(−1)·δ_scale`;
/// `τ_pitch = c_pitch (a4·a2 + a3·a1)`, `τ_roll = c_roll (a3·a1 − a4·a2)`,
/// `α = atan2(v_z, v_x)`, `ν² = v_z² + v_x²`, `m_pitch = kp1·sin α·ν²`,
/// `τ_yaw = (l − shift)·a2 − (l + shift)·a1`;
/// `τ_B = [τ_roll, τ_pitch + m_pitch, τ_yaw]`, `F_B = [a2 + a1, 0, 0]`.
pub fn mc_model(v_b: &Vec3, pwm: &[f64; 4], p: &McParams) -> Wrench {
    let a1 = (pwm[0] - p.f_shift) * p.f_scale;
    let a2 = (pwm[1] - p.f_shift) * p.f_scale;
    let a3 = (pwm[2] - p.delta_r_shift) * p.delta_scale;
    // `(p4 − shift)·(−1)·δ_scale`: negation is exact, so this is the same f64 as the original.
    let a4 = -(pwm[3] - p.delta_l_shift) * p.delta_scale;
    // The original names a2/a1 "airspeed over the left/right flap"; they are the rotor forces.
    let (flow_l, flow_r) = (a2, a1);
    let torque_pitch = p.c_pitch * (a4 * flow_l + a3 * flow_r);
    let torque_roll = p.c_roll * (a3 * flow_r - a4 * flow_l);
    let alpha = v_b.z.atan2(v_b.x);
    let airspeed = (v_b.z.powi(2) + v_b.x.powi(2)).sqrt();
    let m_pitch = p.kp1 * alpha.sin() * airspeed.powi(2);
    let torque_yaw = (p.prop_distance - p.prop_shift) * a2 - (p.prop_distance + p.prop_shift) * a1;
    Wrench {
        torque_b: Vec3::new(torque_roll, torque_pitch + m_pitch, torque_yaw),
        force_b: Vec3::new(a2 + a1, 0.0, 0.0),
    }
}
