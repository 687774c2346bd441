//! Evaluation of a case with this crate's physics, and the typed outputs it produces.

use crate::error::Result;
use crate::parity::cases::input::CaseInput;
use crate::parity::cases::Function;
use crate::sim::integrate::{rigid_body_quaternion, rigid_body_simple};
use crate::sim::model::{add_wind, crazyflie_model, mc_model, vtol_model, Wrench};
use crate::sim::path::{calculate_progress, path_progress};
use crate::{Mat3, Vec3};
use serde_json::{Map, Value};

/// One output value.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// A scalar.
    Real(f64),
    /// An integer (e.g. the 1-based `segment`).
    Int(i64),
    /// A vector or list.
    Vector(Vec<f64>),
    /// A matrix as rows (also a list of rows such as rollout observations).
    Matrix(Vec<Vec<f64>>),
    /// A list of booleans.
    Bools(Vec<bool>),
}

/// The named outputs of one case, in the order of [`Function::outputs`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Outputs {
    fields: Vec<(&'static str, Output)>,
}

impl Outputs {
    /// No outputs.
    pub fn new() -> Self {
        Outputs::default()
    }

    /// Append output `name`.
    pub fn push(&mut self, name: &'static str, value: Output) {
        self.fields.push((name, value));
    }

    /// The output `name`, if present.
    pub fn get(&self, name: &str) -> Option<&Output> {
        self.fields.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
    }

    /// All outputs, in order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, &Output)> {
        self.fields.iter().map(|(n, v)| (*n, v))
    }

    /// Put the outputs in the order of `f`'s schema.
    pub fn sort_by_schema(&mut self, f: Function) {
        let rank = |n: &str| {
            f.outputs()
                .iter()
                .position(|(m, _)| *m == n)
                .unwrap_or(usize::MAX)
        };
        self.fields.sort_by_key(|(n, _)| rank(n));
    }

    /// The outputs as the JSON `expected` object; a non-finite value is written as `"NaN"`,
    /// `"inf"` or `"-inf"` (docs/cases.md, "Non-finite values").
    pub fn to_json(&self) -> Map<String, Value> {
        let num = |x: f64| match crate::io::json_f64::non_finite_name(x) {
            Some(name) => Value::String(name.into()),
            None => Value::from(x),
        };
        let list = |v: &[f64]| Value::Array(v.iter().map(|x| num(*x)).collect());
        let mut m = Map::new();
        for (name, v) in &self.fields {
            let json = match v {
                Output::Real(x) => num(*x),
                Output::Int(i) => Value::from(*i),
                Output::Vector(v) => list(v),
                Output::Matrix(rows) => Value::Array(rows.iter().map(|r| list(r)).collect()),
                Output::Bools(b) => Value::Array(b.iter().map(|x| Value::Bool(*x)).collect()),
            };
            m.insert(name.to_string(), json);
        }
        m
    }
}

fn vec3(v: &Vec3) -> Output {
    Output::Vector(vec![v.x, v.y, v.z])
}

fn mat3(m: &Mat3) -> Output {
    Output::Matrix((0..3).map(|i| (0..3).map(|j| m[(i, j)]).collect()).collect())
}

fn wrench(w: &Wrench) -> Outputs {
    let mut o = Outputs::new();
    o.push("torque_B", vec3(&w.torque_b));
    o.push("force_B", vec3(&w.force_b));
    o
}

/// Evaluate one case in Rust and return its outputs in the order of [`Function::outputs`].
///
/// `calculate_progress` returns the 1-based `segment` of the format (the Rust API's
/// [`crate::sim::path::Projection::segment`] is 0-based) and `progress` =
/// [`crate::sim::path::path_progress`].
pub fn evaluate(input: &CaseInput) -> Result<Outputs> {
    Ok(match input {
        CaseInput::CrazyflieModel { thrust, pwm } => wrench(&crazyflie_model(pwm, thrust)),
        CaseInput::VtolModel { params, v_b, actions } => wrench(&vtol_model(v_b, actions, params)),
        CaseInput::McModel {
            params,
            v_b,
            actions_pwm,
        } => wrench(&mc_model(v_b, actions_pwm, params)),
        CaseInput::AddWind { v_b, r_w, wind_w } => {
            let mut o = Outputs::new();
            o.push("v_B", vec3(&add_wind(v_b, r_w, wind_w)));
            o
        }
        CaseInput::RigidBodySimple(c) => {
            let s = rigid_body_simple(&c.wrench, &c.state, c.dt, &c.body, &c.options);
            let mut o = Outputs::new();
            o.push("x_W", vec3(&s.x_w));
            o.push("v_B", vec3(&s.v_b));
            o.push("R_W", mat3(&s.r_w));
            o.push("omega_B", vec3(&s.omega_b));
            o.push("t", Output::Real(s.t));
            o
        }
        CaseInput::RigidBodyQuaternion(c) => {
            let s = rigid_body_quaternion(&c.wrench, &c.state, c.dt, &c.body, &c.options);
            let mut o = Outputs::new();
            o.push("x_W", vec3(&s.x_w));
            o.push("v_B", vec3(&s.v_b));
            o.push("q_W", Output::Vector(s.q_w.to_array().to_vec()));
            o.push("omega_B", vec3(&s.omega_b));
            o.push("t", Output::Real(s.t));
            o
        }
        CaseInput::CalculateProgress { waypoints, x_w } => {
            let p = calculate_progress(waypoints, x_w);
            let mut o = Outputs::new();
            o.push("segment", Output::Int(p.segment as i64 + 1));
            o.push("projected", vec3(&p.projected));
            o.push("progress", Output::Real(path_progress(waypoints, &p)));
            o
        }
        CaseInput::EnvRollout(c) => crate::parity::cases::rollout::evaluate(c)?,
        CaseInput::CrazyfliePidRollout(c) => crate::parity::cases::pid_rollout::evaluate(c)?,
    })
}
