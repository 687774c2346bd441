//! `crazyflie_pid_rollout` cases: the Crazyflie cascade (`crate::control`) stepped from zero
//! state through a sequence of vehicle states and set-points; the expected outputs are the four
//! motor commands of every step.
//!
//! `params` (all optional): `gains` (`"upstream"`, the default, or `"notebook"`),
//! `yaw_setpoint_deg` (0), `rate_feedback` (`"radians"` or `"degrees"`), `velocity_limit` (a
//! number \[m/s\]; absent: the preset's). Upstream Flyonic can only be recorded with the defaults.
//! `input`: `steps`, a list of objects with `R_W` (3 rows), `omega_B`, `v_B`, `x_W`, `x_des_W` and
//! `dt` (> 0). `expected`: `motors` \[T\]\[4\] PWM.

use crate::control::{CascadeParams, CrazyflieCascade, RateFeedback};
use crate::error::Result;
use crate::parity::cases::eval::{Output, Outputs};
use crate::parity::cases::input::Fields;
use crate::sim::integrate::RigidBodyState;
use crate::Vec3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Map, Value};

/// One controller call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidStep {
    /// Vehicle state (its `t` is unused).
    pub state: RigidBodyState,
    /// Desired position in W \[m\].
    pub x_des_w: Vec3,
    /// Step \[s\].
    pub dt: f64,
}

/// A parsed `crazyflie_pid_rollout` case.
#[derive(Debug, Clone, PartialEq)]
pub struct PidRolloutCase {
    /// Cascade parameters of `params`.
    pub params: CascadeParams,
    /// `input.steps`.
    pub steps: Vec<PidStep>,
}

/// The `params` keys of `crazyflie_pid_rollout`.
pub const PARAM_KEYS: [&str; 4] = ["gains", "yaw_setpoint_deg", "rate_feedback", "velocity_limit"];

const STEP_KEYS: [&str; 6] = ["R_W", "omega_B", "v_B", "x_W", "x_des_W", "dt"];

/// Extract a case from its `params` and `input` (`case_id` names the steps in errors).
pub fn parse(case_id: &str, params: &Fields<'_>, input: &Fields<'_>) -> Result<PidRolloutCase> {
    params.check_keys(&PARAM_KEYS)?;
    input.check_keys(&["steps"])?;
    let mut p = params.choice(
        "gains",
        &[
            ("upstream", CascadeParams::upstream()),
            ("notebook", CascadeParams::notebook()),
        ],
        CascadeParams::upstream(),
    )?;
    p.yaw_setpoint_deg = params.real_or("yaw_setpoint_deg", p.yaw_setpoint_deg)?;
    p.rate_feedback = params.choice(
        "rate_feedback",
        &[
            ("radians", RateFeedback::Radians),
            ("degrees", RateFeedback::Degrees),
        ],
        p.rate_feedback,
    )?;
    if params.get("velocity_limit").is_some() {
        p.velocity_limit = Some(params.real("velocity_limit")?);
    }
    p.validate().map_err(|e| params_error(params, e))?;
    let Some(Value::Array(list)) = input.get("steps") else {
        return Err(input.error("steps", "missing or not a list", "a list of step objects"));
    };
    let mut steps = Vec::with_capacity(list.len());
    for (i, v) in list.iter().enumerate() {
        let section = format!("input.steps[{i}]");
        let Value::Object(m) = v else {
            return Err(input.error(
                &format!("steps[{i}]"),
                v,
                "an object with keys R_W, omega_B, v_B, x_W, x_des_W, dt",
            ));
        };
        let s = Fields::new(case_id, &section, m);
        s.check_keys(&STEP_KEYS)?;
        let dt = s.real("dt")?;
        if dt <= 0.0 {
            return Err(s.error("dt", dt, "must be > 0"));
        }
        steps.push(PidStep {
            state: RigidBodyState {
                x_w: s.vec3("x_W")?,
                v_b: s.vec3("v_B")?,
                r_w: s.mat3("R_W")?,
                omega_b: s.vec3("omega_B")?,
                t: 0.0,
            },
            x_des_w: s.vec3("x_des_W")?,
            dt,
        });
    }
    Ok(PidRolloutCase { params: p, steps })
}

fn params_error(params: &Fields<'_>, e: crate::Error) -> crate::Error {
    match e {
        crate::Error::Invalid {
            field,
            value,
            allowed,
        } => params.error(&field, value, allowed),
        other => other,
    }
}

/// The motor commands of every step, from a fresh cascade.
pub fn evaluate(c: &PidRolloutCase) -> Result<Outputs> {
    let mut cascade = CrazyflieCascade::new(c.params)?;
    let motors = c
        .steps
        .iter()
        .map(|s| cascade.step(&s.state, &s.x_des_w, s.dt).to_vec())
        .collect();
    let mut o = Outputs::new();
    o.push("motors", Output::Matrix(motors));
    Ok(o)
}

/// Random input for the Julia recorder: 1–5 steps with attitude `R_W` (rows), ω ∈ U(−5, 5) rad/s,
/// v_B ∈ U(−5, 5) m/s, x_W and x_des_W ∈ U(−3, 3) m per component, Δt ∈ {0.001, 0.01, 0.025};
/// default params (what upstream Flyonic can be recorded with).
pub fn random_case(
    rng: &mut ChaCha8Rng,
    mut rotation: impl FnMut(&mut ChaCha8Rng) -> [[f64; 3]; 3],
) -> Map<String, Value> {
    let u3 = |rng: &mut ChaCha8Rng, a: f64| -> [f64; 3] {
        std::array::from_fn(|_| a * (2.0 * rng.random::<f64>() - 1.0))
    };
    let dt = [0.001, 0.01, 0.025][rng.random_range(0..3)];
    let steps: Vec<Value> = (0..rng.random_range(1..=5))
        .map(|_| {
            json!({
                "R_W": rotation(rng),
                "omega_B": u3(rng, 5.0),
                "v_B": u3(rng, 5.0),
                "x_W": u3(rng, 3.0),
                "x_des_W": u3(rng, 3.0),
                "dt": dt,
            })
        })
        .collect();
    let mut m = Map::new();
    m.insert("steps".into(), Value::Array(steps));
    m
}
