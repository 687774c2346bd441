//! The seeded random case generator shared by the tests and `flyonic parity`: input-only cases
//! of every function over physically sensible ranges that also exercise the clamps.
//!
//! Each function draws from its own ChaCha8 stream (`seed`, stream = its index + 1), so adding a
//! function or changing how many rollouts are drawn never changes the cases of another function.
//!
//! Ranges: PWM ∈ U(−5000, 70000) (beyond both Crazyflie clamps); tailsitter thrusts and flaps 30 %
//! of their range beyond each limit; v_B ∈ U(−15, 15) m/s, ω ∈ U(−20, 20) rad/s, x_W ∈ U(−10, 10) m
//! per component; attitudes from uniform random unit quaternions (Shoemake), converted to matrices
//! with the Rotations.jl `Matrix(q)` formula; torques up to 200·J_ii and forces up to 3·m·g per
//! component; t ∈ U(0, 20) s; Δt = 0.025 s in half of the cases, else U(0.001, 0.05); waypoint
//! paths of 2–6 points with segments of at least 0.5 m and x_W within about 2 m of them.

use crate::parity::cases::format::{Case, CaseFile};
use crate::parity::cases::input::BodySet;
use crate::parity::cases::Function;
use crate::sim::params::{Coefficients, VtolParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Map, Value};

/// What [`random_cases_with`] draws. The default ([`RandomOptions::mixed`]) varies every switch;
/// a Julia checkout has gravity and thrust coefficients hard-coded, so `flyonic parity` fixes them.
///
/// Fixing a switch keeps the other inputs: its draw still happens and is overridden (only the
/// tailsitter actions of a case whose `brett_vtol3` is replaced by `eth_vtol` change, as their
/// ranges follow the set).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomOptions {
    /// Also draw `env_rollout` cases ([`crate::parity::cases::rollout::random_case`]).
    pub include_rollouts: bool,
    /// `params.gravity` of every `rigid_body_simple` case; `None`: a mix of absent (the default
    /// −9.81), `[0, 0, 0]` and `[0, 0, −9.81]`. (`rigid_body_quaternion` cases never set it: the
    /// original hard-codes −9.81 there.)
    pub gravity: Option<[f64; 3]>,
    /// `params.coefficients` of every `crazyflie_model` case; `None`: a mix of absent,
    /// `"corrected"` and `"uncorrected"`.
    pub coefficients: Option<Coefficients>,
    /// Draw the parameter sets only upstream Flyonic defines (`brett_vtol3` for `vtol_model`, and
    /// every `mc_model` case, whose `brett_simple_MC` the paper's repository lacks).
    pub upstream_sets: bool,
}

impl RandomOptions {
    /// Every switch varied, upstream sets included, no rollouts: what [`random_cases`] draws.
    pub fn mixed() -> Self {
        RandomOptions {
            include_rollouts: false,
            gravity: None,
            coefficients: None,
            upstream_sets: true,
        }
    }
}

impl Default for RandomOptions {
    fn default() -> Self {
        Self::mixed()
    }
}

/// `n_per_fn` random input-only cases of every single-call function, from `seed`.
pub fn random_cases(n_per_fn: usize, seed: u64) -> CaseFile {
    random_cases_with(n_per_fn, seed, &RandomOptions::default())
}

/// [`random_cases`] with options. Case ids are `<fn>-<k>` with k = 1, 2, … (3 digits).
pub fn random_cases_with(n_per_fn: usize, seed: u64, opt: &RandomOptions) -> CaseFile {
    let mut file = CaseFile::new(Some(format!(
        "flyonic-rs {} cases::random_cases(n_per_fn = {n_per_fn}, seed = {seed}), input only",
        env!("CARGO_PKG_VERSION")
    )));
    for (index, f) in Function::ALL.into_iter().enumerate() {
        let rollout = matches!(f, Function::EnvRollout | Function::CrazyfliePidRollout);
        if (rollout && !opt.include_rollouts) || (f == Function::McModel && !opt.upstream_sets) {
            continue;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(index as u64 + 1);
        for k in 1..=n_per_fn {
            let id = format!("{}-{k:03}", f.name());
            if let Some(case) = random_case(f, id, &mut rng, opt) {
                file.cases.push(case);
            }
        }
    }
    file
}

fn random_case(f: Function, id: String, rng: &mut ChaCha8Rng, opt: &RandomOptions) -> Option<Case> {
    let (params, input) = match f {
        Function::CrazyflieModel => {
            let mut c = pick(rng, &[None, Some("corrected"), Some("uncorrected")]);
            if let Some(fixed) = opt.coefficients {
                c = Some(match fixed {
                    Coefficients::Corrected => "corrected",
                    Coefficients::Uncorrected => "uncorrected",
                });
            }
            let params = c.map(|c| obj(json!({ "coefficients": c })));
            (
                params,
                obj(json!({ "pwm": uniforms::<4>(rng, -5000.0, 70000.0) })),
            )
        }
        Function::VtolModel => {
            let mut set = pick(rng, &[None, Some("eth_vtol"), Some("brett_vtol3")]);
            if !opt.upstream_sets && set == Some("brett_vtol3") {
                set = Some("eth_vtol");
            }
            let p = if set == Some("brett_vtol3") {
                VtolParams::brett_vtol3()
            } else {
                VtolParams::eth_vtol()
            };
            let (f_lo, f_hi) = beyond(p.f_min, p.f_max);
            let (d_lo, d_hi) = beyond(p.delta_min, p.delta_max);
            let actions = [
                uniform(rng, f_lo, f_hi),
                uniform(rng, f_lo, f_hi),
                uniform(rng, d_lo, d_hi),
                uniform(rng, d_lo, d_hi),
            ];
            let input = obj(json!({ "v_B": uniforms::<3>(rng, -15.0, 15.0), "actions": actions }));
            (set.map(|s| obj(json!({ "set": s }))), input)
        }
        Function::McModel => {
            let params = pick(rng, &[None, Some("brett_simple_mc")]).map(|s| obj(json!({ "set": s })));
            let v_b = uniforms::<3>(rng, -15.0, 15.0);
            let pwm = [
                uniform(rng, 900.0, 2100.0),
                uniform(rng, 900.0, 2100.0),
                uniform(rng, 1000.0, 2000.0),
                uniform(rng, 1000.0, 2000.0),
            ];
            (params, obj(json!({ "v_B": v_b, "actions_pwm": pwm })))
        }
        Function::AddWind => {
            let v_b = uniforms::<3>(rng, -15.0, 15.0);
            let r_w = rotation_rows(&unit_quaternion(rng));
            let wind = uniforms::<3>(rng, -10.0, 10.0);
            (None, obj(json!({ "v_B": v_b, "R_W": r_w, "wind_W": wind })))
        }
        Function::RigidBodySimple => {
            let (set_name, set) = body_set(rng);
            let mut params = Map::new();
            if let Some(s) = set_name {
                params.insert("set".into(), json!(s));
            }
            let mut gravity = pick(rng, &[None, Some([0.0, 0.0, 0.0]), Some([0.0, 0.0, -9.81])]);
            if opt.gravity.is_some() {
                gravity = opt.gravity;
            }
            if let Some(g) = gravity {
                params.insert("gravity".into(), json!(g));
            }
            let mut input = rigid_inputs(rng, set);
            input.insert("R_W".into(), json!(rotation_rows(&unit_quaternion(rng))));
            (Some(params).filter(|p| !p.is_empty()), input)
        }
        Function::RigidBodyQuaternion => {
            let (set_name, set) = body_set(rng);
            let mut params = Map::new();
            if let Some(s) = set_name {
                params.insert("set".into(), json!(s));
            }
            // Only eth_vtol_param has Cw and air_density; the damping surface is drawn for it only.
            if set == BodySet::EthVtol && rng.random_bool(0.5) {
                params.insert(
                    "rotation_damping_surface".into(),
                    json!(uniforms::<3>(rng, 0.0, 1e-5)),
                );
            }
            let mut input = rigid_inputs(rng, set);
            let mut q = unit_quaternion(rng);
            if rng.random_bool(0.25) {
                // A slightly non-unit attitude: the original neither requires nor restores |q| = 1.
                let s = uniform(rng, 0.98, 1.02);
                q.iter_mut().for_each(|c| *c *= s);
            }
            input.insert("q_W".into(), json!(q));
            (Some(params).filter(|p| !p.is_empty()), input)
        }
        Function::CalculateProgress => {
            let k = rng.random_range(2..=6usize);
            let mut pts = vec![uniforms::<3>(rng, -5.0, 5.0)];
            while pts.len() < k {
                let d = loop {
                    let d = uniforms::<3>(rng, -5.0, 5.0);
                    if d.iter().map(|x| x * x).sum::<f64>() >= 0.25 {
                        break d;
                    }
                };
                let last = pts[pts.len() - 1];
                pts.push([last[0] + d[0], last[1] + d[1], last[2] + d[2]]);
            }
            let s = rng.random_range(0..k - 1);
            let t = uniform(rng, -0.2, 1.2);
            let noise = uniforms::<3>(rng, -2.0, 2.0);
            let x: Vec<f64> = (0..3)
                .map(|j| pts[s][j] + t * (pts[s + 1][j] - pts[s][j]) + noise[j])
                .collect();
            (None, obj(json!({ "waypoints": pts, "x_W": x })))
        }
        Function::EnvRollout => {
            crate::parity::cases::rollout::random_case(rng, opt.gravity, opt.coefficients)
        }
        Function::CrazyfliePidRollout => (
            None,
            crate::parity::cases::pid_rollout::random_case(rng, |r| rotation_rows(&unit_quaternion(r))),
        ),
    };
    let mut case = Case::new(id, f.name(), input);
    case.params = params;
    Some(case)
}

fn obj(v: Value) -> Map<String, Value> {
    match v {
        Value::Object(m) => m,
        _ => Map::new(),
    }
}

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

fn uniforms<const N: usize>(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> [f64; N] {
    std::array::from_fn(|_| uniform(rng, lo, hi))
}

fn pick<T: Copy>(rng: &mut ChaCha8Rng, options: &[T]) -> T {
    options[rng.random_range(0..options.len())]
}

/// `[lo − 0.3·(hi − lo), hi + 0.3·(hi − lo)]`: draws that hit both clamps.
fn beyond(lo: f64, hi: f64) -> (f64, f64) {
    let r = hi - lo;
    (lo - 0.3 * r, hi + 0.3 * r)
}

fn body_set(rng: &mut ChaCha8Rng) -> (Option<&'static str>, BodySet) {
    pick(
        rng,
        &[
            (None, BodySet::Crazyflie),
            (Some("crazyflie"), BodySet::Crazyflie),
            (Some("crazyflie_uncorrected"), BodySet::CrazyflieUncorrected),
            (Some("eth_vtol"), BodySet::EthVtol),
        ],
    )
}

/// Wrench, position, velocities and times of a rigid-body case for the body of `set`.
fn rigid_inputs(rng: &mut ChaCha8Rng, set: BodySet) -> Map<String, Value> {
    let body = set.body();
    let j = body.inertia();
    let torque: Vec<f64> = (0..3)
        .map(|i| 200.0 * j[(i, i)] * uniform(rng, -1.0, 1.0))
        .collect();
    let f_max = 3.0 * body.mass() * 9.81;
    let force = uniforms::<3>(rng, -f_max, f_max);
    let x_w = uniforms::<3>(rng, -10.0, 10.0);
    let v_b = uniforms::<3>(rng, -15.0, 15.0);
    let omega = uniforms::<3>(rng, -20.0, 20.0);
    let t = uniform(rng, 0.0, 20.0);
    let dt = if rng.random_bool(0.5) {
        0.025
    } else {
        uniform(rng, 0.001, 0.05)
    };
    obj(json!({
        "torque_B": torque, "force_B": force, "x_W": x_w, "v_B": v_b,
        "omega_B": omega, "t": t, "dt": dt,
    }))
}

/// A uniformly distributed unit quaternion `[w, x, y, z]` (Shoemake 1992): with u1, u2, u3 ∈ U(0, 1),
/// `(√(1−u1) sin 2πu2, √(1−u1) cos 2πu2, √u1 sin 2πu3, √u1 cos 2πu3)`.
fn unit_quaternion(rng: &mut ChaCha8Rng) -> [f64; 4] {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    [
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ]
}

/// Rotations.jl `Matrix(q)` for q = [w, x, y, z], as rows.
fn rotation_rows(q: &[f64; 4]) -> [[f64; 3]; 3] {
    let m = crate::sim::rotation::Quaternion::from_array(*q).to_rotation_matrix();
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_cases_and_streams_are_independent() {
        let a = random_cases(3, 7);
        let b = random_cases(3, 7);
        assert_eq!(a, b);
        // Every function but the two rollout ones (drawn only with `include_rollouts`).
        assert_eq!(a.cases.len(), 3 * (Function::ALL.len() - 2));
        // More cases per function: the first three of each function are unchanged.
        let c = random_cases(4, 7);
        for case in &a.cases {
            assert!(c.cases.contains(case), "{}", case.id);
        }
        assert_ne!(random_cases(3, 8), a);
    }

    #[test]
    fn fixed_switches_keep_every_other_input() {
        let mixed = random_cases(6, 3);
        let opt = RandomOptions {
            gravity: Some([0.0, 0.0, 0.0]),
            coefficients: Some(Coefficients::Uncorrected),
            upstream_sets: false,
            ..RandomOptions::mixed()
        };
        let fixed = random_cases_with(6, 3, &opt);
        assert!(fixed.cases.iter().all(|c| c.fn_name != "mc_model"));
        for c in &fixed.cases {
            let m = mixed.cases.iter().find(|m| m.id == c.id).expect("same ids");
            let replaced_set = m.params.as_ref().and_then(|p| p.get("set")) == Some(&json!("brett_vtol3"));
            if replaced_set {
                assert_eq!(c.input["v_B"], m.input["v_B"], "{}", c.id);
            } else {
                assert_eq!(c.input, m.input, "{}", c.id);
            }
            let p = c.params.clone().unwrap_or_default();
            match c.fn_name.as_str() {
                "rigid_body_simple" => assert_eq!(p["gravity"], json!([0.0, 0.0, 0.0])),
                "crazyflie_model" => assert_eq!(p["coefficients"], json!("uncorrected")),
                "vtol_model" => assert_ne!(p.get("set"), Some(&json!("brett_vtol3"))),
                _ => {}
            }
        }
    }

    #[test]
    fn rotations_are_orthonormal() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..100 {
            let r = rotation_rows(&unit_quaternion(&mut rng));
            let m = crate::Mat3::new(
                r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
            );
            assert!(crate::sim::rotation::orthonormality_error(&m) < 1e-14);
            assert!((m.determinant() - 1.0).abs() < 1e-14);
        }
    }
}
