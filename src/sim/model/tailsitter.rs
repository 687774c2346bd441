//! ETH flying-wing tailsitter, `vtol_model` and its four sub-models (docs/models.md; Ritz & D'Andrea 2017).
//!
//! Actions are `[f_r, f_l, δ_r, δ_l]`: right/left rotor thrust [N] and right/left flap angle [rad].
//! The body frame is FRD with `x_B` the thrust direction. [Quirk, kept] The angle of attack,
//! airspeed and flap airspeeds use `v_B[3]` (z_B), not `v_B[2]`.

use crate::sim::model::{WingTerms, Wrench};
use crate::sim::params::VtolParams;
use crate::Vec3;

/// Angle of attack and airspeed seen by the wing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Airflow {
    /// `α = atan2(v_z, v_x)` \[rad\].
    pub angle_of_attack: f64,
    /// `ν = sqrt(v_z² + v_x²)` [m/s].
    pub airspeed: f64,
}

impl Airflow {
    /// From the wind-corrected body velocity: `α = atan2(v_z, v_x)`, `ν = sqrt(v_z² + v_x²)`
    /// (`v_y` is ignored).
    pub fn from_velocity(v_b: &Vec3) -> Self {
        Airflow {
            angle_of_attack: v_b.z.atan2(v_b.x),
            airspeed: (v_b.z.powi(2) + v_b.x.powi(2)).sqrt(),
        }
    }
}

/// Actuator limits: `f = max(f_min, min(f, f_max))` for both rotors, `δ = max(δ_min, min(δ, δ_max))`
/// for both flaps.
pub fn clamp_actuators(actions: &[f64; 4], p: &VtolParams) -> [f64; 4] {
    let f = |x: f64| crate::sim::model::clamp(x, p.f_min, p.f_max);
    let d = |x: f64| crate::sim::model::clamp(x, p.delta_min, p.delta_max);
    [f(actions[0]), f(actions[1]), d(actions[2]), d(actions[3])]
}

/// Aerodynamic torque `[roll, pitch, yaw]` on the body (`aerodynamic_torque_model`):
///
/// `v_{x,s} = sqrt(2 f_s / (ρ A_d) + max(0, v_x)²)`, `v_s = sqrt(v_z² + v_{x,s}²)` for s ∈ {l, r};
/// `m_pitch = kp1 sin α ν²`;
/// `roll = (b_roll + c_roll δ_r) v_r² − (b_roll + c_roll δ_l) v_l²`,
/// `pitch = (b_pitch + c_pitch δ_l) v_l² + (b_pitch + c_pitch δ_r) v_r² + m_pitch`,
/// `yaw = b_yaw v_r² − b_yaw v_l²`.
pub fn aerodynamic_torque_model(v_b: &Vec3, a: &[f64; 4], flow: &Airflow, p: &VtolParams) -> Vec3 {
    let [f_r, f_l, delta_r, delta_l] = *a;
    let slip = 0.0f64.max(v_b.x).powi(2);
    let disk = p.air_density * p.prop_disk;
    let v_xl = ((2.0 * f_l) / disk + slip).sqrt();
    let v_xr = ((2.0 * f_r) / disk + slip).sqrt();
    let v_l = (v_b.z.powi(2) + v_xl.powi(2)).sqrt();
    let v_r = (v_b.z.powi(2) + v_xr.powi(2)).sqrt();
    let m_pitch = p.kp1 * flow.angle_of_attack.sin() * flow.airspeed.powi(2);
    let pitch = (p.b_pitch + p.c_pitch * delta_l) * v_l.powi(2)
        + (p.b_pitch + p.c_pitch * delta_r) * v_r.powi(2)
        + m_pitch;
    let roll = (p.b_roll + p.c_roll * delta_r) * v_r.powi(2) - (p.b_roll + p.c_roll * delta_l) * v_l.powi(2);
    let yaw = p.b_yaw * v_r.powi(2) - p.b_yaw * v_l.powi(2);
    Vec3::new(roll, pitch, yaw)
}

/// Propeller torque (`propeller_torque_model`): `[κ (f_r − f_l), 0, l (f_l − f_r)]`.
pub fn propeller_torque_model(a: &[f64; 4], p: &VtolParams) -> Vec3 {
    Vec3::new(
        p.torque_to_thrust * (a[0] - a[1]),
        0.0,
        p.prop_distance * (a[1] - a[0]),
    )
}

/// Aerodynamic force (`aerodynamic_force_model`): with `f_avg = (f_l + f_r)/2`,
/// `f_lift = (kl1 sin α cos²α + kl2 sin³α) ν² + kl3 f_avg`,
/// `f_drag = (kd1 sin²α cos α + kd2 cos α) ν² + kd3 f_avg`, returns `[−f_drag, 0, −f_lift]`.
pub fn aerodynamic_force_model(a: &[f64; 4], flow: &Airflow, p: &VtolParams) -> Vec3 {
    aerodynamic_force(a, flow, p, 1.0)
}

/// [`aerodynamic_force_model`] with the lift polynomial times `stall` (1 leaves it as it is, bit
/// for bit).
fn aerodynamic_force(a: &[f64; 4], flow: &Airflow, p: &VtolParams, stall: f64) -> Vec3 {
    let avg = (a[1] + a[0]) / 2.0;
    let (s, c) = (flow.angle_of_attack.sin(), flow.angle_of_attack.cos());
    let nu2 = flow.airspeed.powi(2);
    let lift = stall * (p.kl1 * s * c.powi(2) + p.kl2 * s.powi(3)) * nu2 + p.kl3 * avg;
    let drag = (p.kd1 * s.powi(2) * c + p.kd2 * c) * nu2 + p.kd3 * avg;
    Vec3::new(-drag, 0.0, -lift)
}

/// Propeller force (`propeller_force_model`): `[f_l + f_r, 0, 0]`.
pub fn propeller_force_model(a: &[f64; 4]) -> Vec3 {
    Vec3::new(a[1] + a[0], 0.0, 0.0)
}

/// Body wrench of the tailsitter: clamp the actuators, then
/// `τ_B = aerodynamic_torque + propeller_torque`, `F_B = aerodynamic_force + propeller_force`.
/// `v_b` is the wind-corrected body velocity (see [`crate::sim::model::add_wind`]).
pub fn vtol_model(v_b: &Vec3, actions: &[f64; 4], p: &VtolParams) -> Wrench {
    vtol_wrench(v_b, &clamp_actuators(actions, p), p)
}

/// [`vtol_model`] without the actuator clamp: `a` is used as given (the environment's motor model
/// and thrust randomisation hand it forces that are already limited).
pub fn vtol_wrench(v_b: &Vec3, a: &[f64; 4], p: &VtolParams) -> Wrench {
    let flow = Airflow::from_velocity(v_b);
    let aero = aerodynamic_force_model(a, &flow, p);
    assemble(v_b, a, &flow, p, aero)
}

/// `τ_B = aerodynamic_torque + propeller_torque`, `F_B = aero + propeller_force` for the
/// aerodynamic force `aero` (the model's, or with the [`WingTerms`]).
fn assemble(v_b: &Vec3, a: &[f64; 4], flow: &Airflow, p: &VtolParams, aero: Vec3) -> Wrench {
    Wrench {
        torque_b: aerodynamic_torque_model(v_b, a, flow, p) + propeller_torque_model(a, p),
        force_b: aero + propeller_force_model(a),
    }
}

/// [`vtol_wrench`] with the named [`WingTerms`] (docs/models.md, "Side force and stall"): the lift
/// polynomial times the stall factor `1 − (1 − p)·σ(α)`, and `F_y = −k_Y·v_y·|v_y|`. With no term
/// on it is [`vtol_wrench`], bit for bit.
pub fn vtol_wrench_with(v_b: &Vec3, a: &[f64; 4], p: &VtolParams, terms: &WingTerms) -> Wrench {
    if !terms.any() {
        return vtol_wrench(v_b, a, p);
    }
    let flow = Airflow::from_velocity(v_b);
    let aero = aerodynamic_force_with(v_b, a, &flow, p, terms);
    assemble(v_b, a, &flow, p, aero)
}

/// [`aerodynamic_force_model`] with the [`WingTerms`]: the lift polynomial times the stall factor,
/// plus the side force `−k_Y·v_y·|v_y|` along body y.
pub fn aerodynamic_force_with(
    v_b: &Vec3,
    a: &[f64; 4],
    flow: &Airflow,
    p: &VtolParams,
    terms: &WingTerms,
) -> Vec3 {
    let stall = terms.stall.map_or(1.0, |s| s.lift_factor(flow.angle_of_attack));
    let mut force = aerodynamic_force(a, flow, p, stall);
    force.y += terms.side_force(v_b);
    force
}
