//! Typed extraction of a case's `params`, `input` and `expected`, with errors that name the case
//! id and the field: `invalid case 'cf-03': input.pwm = [1,2,3]: expected 4 numbers, got 3`.
//!
//! Every number in `params` and `input` must be a finite JSON number (strings, `null`, booleans
//! are rejected); in `expected` a number may also be one of the strings `"NaN"`, `"inf"`, `"-inf"`
//! (docs/cases.md, "Non-finite values"), while `null` there is an error naming the field. Every
//! list must have the length of the format, and unknown `params`/`input` keys are errors (a typo
//! would otherwise silently select a default). Indices in messages are 0-based JSON positions.

use crate::error::{Error, Result};
use crate::parity::cases::eval::{Output, Outputs};
use crate::parity::cases::format::{snippet, type_name, Case};
use crate::parity::cases::{Function, Kind};
use crate::sim::integrate::{QuaternionOptions, QuaternionState, RigidBodyState, SimpleOptions, GRAVITY_W};
use crate::sim::model::Wrench;
use crate::sim::params::{Body, Coefficients, CrazyflieParams, McParams, ThrustCoefficients, VtolParams};
use crate::sim::rotation::Quaternion;
use crate::{Mat3, Vec3};
use serde_json::{Map, Value};

/// A view of one JSON object of a case (`params`, `input` or `expected`) that extracts typed
/// values and names `case '<id>': <section>.<key>` in every error.
#[derive(Debug, Clone, Copy)]
pub struct Fields<'a> {
    case_id: &'a str,
    section: &'a str,
    map: &'a Map<String, Value>,
    /// Numbers may be the strings `"NaN"`, `"inf"`, `"-inf"` (the `expected` section).
    non_finite: bool,
}

impl<'a> Fields<'a> {
    /// View `map`, the `section` (`"params"`, `"input"`, ...) of case `case_id`; its numbers must
    /// be finite JSON numbers.
    pub fn new(case_id: &'a str, section: &'a str, map: &'a Map<String, Value>) -> Self {
        Fields {
            case_id,
            section,
            map,
            non_finite: false,
        }
    }

    /// View `map`, the `expected` section of case `case_id`: a number may also be written as
    /// `"NaN"`, `"inf"` or `"-inf"`.
    pub fn expected(case_id: &'a str, map: &'a Map<String, Value>) -> Self {
        Fields {
            non_finite: true,
            ..Fields::new(case_id, "expected", map)
        }
    }

    /// `case '<id>': <section>.<path>`.
    pub fn field(&self, path: &str) -> String {
        format!("case '{}': {}.{}", self.case_id, self.section, path)
    }

    /// An [`Error::Invalid`] for `path` (a key, possibly with indices: `R_W[1][2]`).
    pub fn error(&self, path: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> Error {
        Error::invalid(self.field(path), value, allowed)
    }

    /// The raw value of `key`, if present.
    pub fn get(&self, key: &str) -> Option<&'a Value> {
        self.map.get(key)
    }

    /// Reject keys not in `allowed`.
    pub fn check_keys(&self, allowed: &[&str]) -> Result<()> {
        for (k, v) in self.map {
            if !allowed.contains(&k.as_str()) {
                let allowed = if allowed.is_empty() {
                    "unknown key (this function takes none)".to_string()
                } else {
                    format!("unknown key (allowed: {})", allowed.join(", "))
                };
                return Err(self.error(k, snippet(v), allowed));
            }
        }
        Ok(())
    }

    fn required(&self, key: &str, what: &str) -> Result<&'a Value> {
        self.map
            .get(key)
            .ok_or_else(|| self.error(key, "(missing)", format!("required: {what}")))
    }

    /// `v` (at `path`) as an f64: a finite JSON number, or in an `expected` section also
    /// `"NaN"`, `"inf"`, `"-inf"`.
    pub fn number_at(&self, path: &str, v: &Value) -> Result<f64> {
        match v {
            Value::Number(n) => match n.as_f64() {
                Some(x) if x.is_finite() => Ok(x),
                _ => Err(self.error(path, n, "must be a finite number")),
            },
            Value::String(s) if self.non_finite => {
                crate::io::json_f64::non_finite_from_name(s).ok_or_else(|| {
                    self.error(
                        path,
                        snippet(v),
                        "expected a number or one of \"NaN\", \"inf\", \"-inf\"",
                    )
                })
            }
            Value::Null if self.non_finite => Err(self.error(
                path,
                "null",
                "expected a number or one of \"NaN\", \"inf\", \"-inf\" (null is what JSON writers put \
                 for a non-finite number; the value is lost: record the case again)",
            )),
            other => Err(self.error(
                path,
                snippet(other),
                format!("expected a number, got {}", type_name(other)),
            )),
        }
    }

    /// `v` (at `path`) as a list of exactly `n` finite numbers (`n = None`: any length).
    pub fn numbers_at(&self, path: &str, v: &Value, n: Option<usize>) -> Result<Vec<f64>> {
        let Value::Array(a) = v else {
            let what = n.map_or("a list of numbers".to_string(), |n| format!("{n} numbers"));
            return Err(self.error(path, snippet(v), format!("expected {what}, got {}", type_name(v))));
        };
        if let Some(n) = n {
            if a.len() != n {
                return Err(self.error(path, snippet(v), format!("expected {n} numbers, got {}", a.len())));
            }
        }
        a.iter()
            .enumerate()
            .map(|(i, x)| self.number_at(&format!("{path}[{i}]"), x))
            .collect()
    }

    /// `v` (at `path`) as rows of numbers: `rows` of them (`None`: any count, but at least
    /// `min_rows`), each `width` long (`None`: all as long as the first).
    pub fn rows_at(
        &self,
        path: &str,
        v: &Value,
        rows: Option<usize>,
        width: Option<usize>,
    ) -> Result<Vec<Vec<f64>>> {
        let shape = match (rows, width) {
            (Some(r), Some(w)) => format!("{r} rows of {w} numbers"),
            (None, Some(w)) => format!("a list of rows of {w} numbers"),
            _ => "a list of rows of numbers".to_string(),
        };
        let Value::Array(a) = v else {
            return Err(self.error(
                path,
                snippet(v),
                format!("expected {shape}, got {}", type_name(v)),
            ));
        };
        if let Some(r) = rows {
            if a.len() != r {
                return Err(self.error(
                    path,
                    snippet(v),
                    format!("expected {shape}, got {} rows", a.len()),
                ));
            }
        }
        let mut out = Vec::with_capacity(a.len());
        let mut width = width;
        for (i, row) in a.iter().enumerate() {
            let p = format!("{path}[{i}]");
            let r = self.numbers_at(&p, row, width)?;
            width.get_or_insert(r.len());
            out.push(r);
        }
        Ok(out)
    }

    /// `key` as a finite f64.
    pub fn real(&self, key: &str) -> Result<f64> {
        self.number_at(key, self.required(key, "a number")?)
    }

    /// `key` as a finite f64, `default` when absent.
    pub fn real_or(&self, key: &str, default: f64) -> Result<f64> {
        self.get(key).map_or(Ok(default), |v| self.number_at(key, v))
    }

    /// `key` as exactly `N` finite numbers.
    pub fn array<const N: usize>(&self, key: &str) -> Result<[f64; N]> {
        let v = self.required(key, &format!("{N} numbers"))?;
        let list = self.numbers_at(key, v, Some(N))?;
        let mut out = [0.0; N];
        out.copy_from_slice(&list);
        Ok(out)
    }

    /// `key` as a list of finite numbers of any length.
    pub fn reals(&self, key: &str) -> Result<Vec<f64>> {
        self.numbers_at(key, self.required(key, "a list of numbers")?, None)
    }

    /// `key` as a 3-vector.
    pub fn vec3(&self, key: &str) -> Result<Vec3> {
        self.array::<3>(key).map(Vec3::from)
    }

    /// `key` as a 3-vector, `default` when absent.
    pub fn vec3_or(&self, key: &str, default: Vec3) -> Result<Vec3> {
        match self.get(key) {
            None => Ok(default),
            Some(_) => self.vec3(key),
        }
    }

    /// `key` as a 3×3 matrix given as rows (`m[i][j]` is row i, column j).
    pub fn mat3(&self, key: &str) -> Result<Mat3> {
        let v = self.required(key, "3 rows of 3 numbers")?;
        let r = self.rows_at(key, v, Some(3), Some(3))?;
        Ok(Mat3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        ))
    }

    /// `key` as a list of 3-vectors (`[K][3]`, any K ≥ 1).
    pub fn points3(&self, key: &str) -> Result<Vec<Vec3>> {
        let v = self.required(key, "a list of [x, y, z] points")?;
        let rows = self.rows_at(key, v, None, Some(3))?;
        if rows.is_empty() {
            return Err(self.error(key, "[]", "expected at least one [x, y, z] point"));
        }
        Ok(rows.into_iter().map(|r| Vec3::new(r[0], r[1], r[2])).collect())
    }

    /// `key` as rows of numbers (`[T][width]`; `width = None`: equal widths, any).
    pub fn rows(&self, key: &str, width: Option<usize>) -> Result<Vec<Vec<f64>>> {
        let v = self.required(key, "a list of rows of numbers")?;
        self.rows_at(key, v, None, width)
    }

    /// `key` as a boolean, `default` when absent.
    pub fn bool_or(&self, key: &str, default: bool) -> Result<bool> {
        match self.get(key) {
            None => Ok(default),
            Some(Value::Bool(b)) => Ok(*b),
            Some(other) => Err(self.error(
                key,
                snippet(other),
                format!("expected true or false, got {}", type_name(other)),
            )),
        }
    }

    /// `key` as one of the named `options` (a JSON string), `default` when absent.
    pub fn choice<T: Copy>(&self, key: &str, options: &[(&str, T)], default: T) -> Result<T> {
        let names = || {
            options
                .iter()
                .map(|(n, _)| format!("\"{n}\""))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match self.get(key) {
            None => Ok(default),
            Some(Value::String(s)) => options
                .iter()
                .find(|(n, _)| n == s)
                .map(|(_, t)| *t)
                .ok_or_else(|| self.error(key, format!("\"{s}\""), format!("must be one of {}", names()))),
            Some(other) => Err(self.error(
                key,
                snippet(other),
                format!("expected one of {} (a string), got {}", names(), type_name(other)),
            )),
        }
    }
}

/// The rigid-body parameter sets a `rigid_body_*` case can name (`params.set`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodySet {
    /// `crazyflie_param`, corrected (J0·1e-6, damping 1e-8): the default.
    Crazyflie,
    /// The earlier Crazyflie set (J0·1e-5, damping 1e-7).
    CrazyflieUncorrected,
    /// `eth_vtol_param`.
    EthVtol,
}

impl BodySet {
    const OPTIONS: [(&'static str, BodySet); 3] = [
        ("crazyflie", BodySet::Crazyflie),
        ("crazyflie_uncorrected", BodySet::CrazyflieUncorrected),
        ("eth_vtol", BodySet::EthVtol),
    ];

    /// The rigid body of the set.
    pub fn body(self) -> Body {
        match self {
            BodySet::Crazyflie => CrazyflieParams::crazyflie().body,
            BodySet::CrazyflieUncorrected => CrazyflieParams::crazyflie_uncorrected().body,
            BodySet::EthVtol => VtolParams::eth_vtol().body,
        }
    }

    /// `Cw` and `air_density` read by `rigid_body_quaternion`: those of `eth_vtol_param`; the
    /// Crazyflie dictionaries have neither key, so the ETH values (1.15, 1.2) are used (they only
    /// matter with a non-zero `rotation_damping_surface`).
    pub fn drag(self) -> (f64, f64) {
        let p = VtolParams::eth_vtol();
        (p.cw, p.air_density)
    }
}

/// The typed input of one `rigid_body_simple` case.
#[derive(Debug, Clone, PartialEq)]
pub struct SimpleCase {
    /// Rigid-body parameters of `params.set`.
    pub body: Body,
    /// Options (`params.gravity`).
    pub options: SimpleOptions,
    /// `input.torque_B`, `input.force_B`.
    pub wrench: Wrench,
    /// `input.x_W`, `v_B`, `R_W`, `omega_B`, `t`.
    pub state: RigidBodyState,
    /// `input.dt`.
    pub dt: f64,
}

/// The typed input of one `rigid_body_quaternion` case.
#[derive(Debug, Clone, PartialEq)]
pub struct QuaternionCase {
    /// Rigid-body parameters of `params.set`.
    pub body: Body,
    /// Options (`params.gravity`, `Cw` and ρ of the set, `params.rotation_damping_surface`).
    pub options: QuaternionOptions,
    /// `input.torque_B`, `input.force_B`.
    pub wrench: Wrench,
    /// `input.x_W`, `v_B`, `q_W`, `omega_B`, `t`.
    pub state: QuaternionState,
    /// `input.dt`.
    pub dt: f64,
}

/// The typed input of a case of a supported function.
#[derive(Debug, Clone, PartialEq)]
pub enum CaseInput {
    /// `crazyflie_model`.
    CrazyflieModel {
        /// Thrust polynomial of `params.coefficients`.
        thrust: ThrustCoefficients,
        /// `input.pwm`.
        pwm: [f64; 4],
    },
    /// `vtol_model`.
    VtolModel {
        /// Parameters of `params.set`.
        params: Box<VtolParams>,
        /// `input.v_B`.
        v_b: Vec3,
        /// `input.actions` = [f_r, f_l, δ_r, δ_l].
        actions: [f64; 4],
    },
    /// `mc_model`.
    McModel {
        /// Parameters of `params.set`.
        params: Box<McParams>,
        /// `input.v_B`.
        v_b: Vec3,
        /// `input.actions_pwm`.
        actions_pwm: [f64; 4],
    },
    /// `add_wind`.
    AddWind {
        /// `input.v_B`.
        v_b: Vec3,
        /// `input.R_W`.
        r_w: Mat3,
        /// `input.wind_W`.
        wind_w: Vec3,
    },
    /// `rigid_body_simple`.
    RigidBodySimple(Box<SimpleCase>),
    /// `rigid_body_quaternion`.
    RigidBodyQuaternion(Box<QuaternionCase>),
    /// `calculate_progress`.
    CalculateProgress {
        /// `input.waypoints`, checked: ≥ 2 points, no two equal consecutive ones.
        waypoints: Vec<Vec3>,
        /// `input.x_W`.
        x_w: Vec3,
    },
    /// `env_rollout` (see [`crate::parity::cases::rollout`]).
    EnvRollout(Box<crate::parity::cases::rollout::RolloutCase>),
    /// `crazyflie_pid_rollout` (see [`crate::parity::cases::pid_rollout`]).
    CrazyfliePidRollout(Box<crate::parity::cases::pid_rollout::PidRolloutCase>),
}

/// A case after typed extraction.
#[derive(Debug, Clone, PartialEq)]
pub enum Prepared {
    /// A supported function with its typed input and, if present, its expected outputs.
    Ready {
        /// The function.
        function: Function,
        /// Its typed input.
        input: CaseInput,
        /// The typed `expected`, if the case has one.
        expected: Option<Outputs>,
    },
    /// `fn` names no known function.
    UnknownFunction(String),
    /// A known function this module cannot evaluate yet (`env_rollout`).
    Unsupported(Function),
}

/// Extract everything of `case`: function, params, input, `expected` and `unchecked_outputs`.
pub fn prepare(case: &Case) -> Result<Prepared> {
    let Some(function) = Function::from_name(&case.fn_name) else {
        return Ok(Prepared::UnknownFunction(case.fn_name.clone()));
    };
    for (i, name) in case.unchecked().iter().enumerate() {
        if !function.outputs().iter().any(|(n, _)| n == name) {
            return Err(Error::invalid(
                format!("case '{}': unchecked_outputs[{i}]", case.id),
                format!("\"{name}\""),
                format!(
                    "not an output of {function} (outputs: {})",
                    output_names(function)
                ),
            ));
        }
    }
    if !function.is_supported() {
        return Ok(Prepared::Unsupported(function));
    }
    let input = parse_input(case, function)?;
    let expected = case
        .expected
        .as_ref()
        .map(|m| parse_expected(&case.id, function, m))
        .transpose()?;
    Ok(Prepared::Ready {
        function,
        input,
        expected,
    })
}

/// Extract the typed `params` and `input` of `case` for `function`.
pub fn parse_input(case: &Case, function: Function) -> Result<CaseInput> {
    let empty = Map::new();
    let params = Fields::new(&case.id, "params", case.params.as_ref().unwrap_or(&empty));
    let input = Fields::new(&case.id, "input", &case.input);
    match function {
        Function::CrazyflieModel => {
            params.check_keys(&["coefficients"])?;
            input.check_keys(&["pwm"])?;
            let c = params.choice(
                "coefficients",
                &[
                    ("corrected", Coefficients::Corrected),
                    ("uncorrected", Coefficients::Uncorrected),
                ],
                Coefficients::Corrected,
            )?;
            Ok(CaseInput::CrazyflieModel {
                thrust: CrazyflieParams::with_coefficients(c).thrust,
                pwm: input.array::<4>("pwm")?,
            })
        }
        Function::VtolModel => {
            params.check_keys(&["set"])?;
            input.check_keys(&["v_B", "actions"])?;
            let make = params.choice(
                "set",
                &[
                    ("eth_vtol", VtolParams::eth_vtol as fn() -> VtolParams),
                    ("brett_vtol3", VtolParams::brett_vtol3),
                ],
                VtolParams::eth_vtol,
            )?;
            Ok(CaseInput::VtolModel {
                params: Box::new(make()),
                v_b: input.vec3("v_B")?,
                actions: input.array::<4>("actions")?,
            })
        }
        Function::McModel => {
            params.check_keys(&["set"])?;
            input.check_keys(&["v_B", "actions_pwm"])?;
            let make = params.choice(
                "set",
                &[("brett_simple_mc", McParams::brett_simple_mc as fn() -> McParams)],
                McParams::brett_simple_mc,
            )?;
            Ok(CaseInput::McModel {
                params: Box::new(make()),
                v_b: input.vec3("v_B")?,
                actions_pwm: input.array::<4>("actions_pwm")?,
            })
        }
        Function::AddWind => {
            params.check_keys(&[])?;
            input.check_keys(&["v_B", "R_W", "wind_W"])?;
            Ok(CaseInput::AddWind {
                v_b: input.vec3("v_B")?,
                r_w: input.mat3("R_W")?,
                wind_w: input.vec3("wind_W")?,
            })
        }
        Function::RigidBodySimple => {
            params.check_keys(&["set", "gravity"])?;
            input.check_keys(&["torque_B", "force_B", "x_W", "v_B", "R_W", "omega_B", "t", "dt"])?;
            let set = params.choice("set", &BodySet::OPTIONS, BodySet::Crazyflie)?;
            let options = SimpleOptions {
                gravity_w: params.vec3_or("gravity", GRAVITY_W)?,
                ..SimpleOptions::default()
            };
            Ok(CaseInput::RigidBodySimple(Box::new(SimpleCase {
                body: set.body(),
                options,
                wrench: wrench(&input)?,
                state: RigidBodyState {
                    x_w: input.vec3("x_W")?,
                    v_b: input.vec3("v_B")?,
                    r_w: input.mat3("R_W")?,
                    omega_b: input.vec3("omega_B")?,
                    t: input.real("t")?,
                },
                dt: input.real("dt")?,
            })))
        }
        Function::RigidBodyQuaternion => {
            params.check_keys(&["set", "gravity", "rotation_damping_surface"])?;
            input.check_keys(&["torque_B", "force_B", "x_W", "v_B", "q_W", "omega_B", "t", "dt"])?;
            let set = params.choice("set", &BodySet::OPTIONS, BodySet::Crazyflie)?;
            let (cw, air_density) = set.drag();
            // The original hard-codes (0, 0, −9.81) here; `gravity` is accepted as for
            // rigid_body_simple (the Julia harness refuses any other value).
            let options = QuaternionOptions {
                gravity_w: params.vec3_or("gravity", GRAVITY_W)?,
                cw,
                air_density,
                rotation_damping_surface: params.vec3_or("rotation_damping_surface", Vec3::zeros())?,
                ..QuaternionOptions::default()
            };
            Ok(CaseInput::RigidBodyQuaternion(Box::new(QuaternionCase {
                body: set.body(),
                options,
                wrench: wrench(&input)?,
                state: QuaternionState {
                    x_w: input.vec3("x_W")?,
                    v_b: input.vec3("v_B")?,
                    q_w: Quaternion::from_array(input.array::<4>("q_W")?),
                    omega_b: input.vec3("omega_B")?,
                    t: input.real("t")?,
                },
                dt: input.real("dt")?,
            })))
        }
        Function::CalculateProgress => {
            params.check_keys(&[])?;
            input.check_keys(&["waypoints", "x_W"])?;
            let waypoints = input.points3("waypoints")?;
            crate::sim::path::check_waypoints(&input.field("waypoints"), &waypoints)?;
            Ok(CaseInput::CalculateProgress {
                waypoints,
                x_w: input.vec3("x_W")?,
            })
        }
        Function::EnvRollout => Ok(CaseInput::EnvRollout(Box::new(
            crate::parity::cases::rollout::parse(&params, &input)?,
        ))),
        Function::CrazyfliePidRollout => Ok(CaseInput::CrazyfliePidRollout(Box::new(
            crate::parity::cases::pid_rollout::parse(&case.id, &params, &input)?,
        ))),
    }
}

fn wrench(input: &Fields<'_>) -> Result<Wrench> {
    Ok(Wrench {
        torque_b: input.vec3("torque_B")?,
        force_b: input.vec3("force_B")?,
    })
}

fn output_names(f: Function) -> String {
    f.outputs().iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// Extract the typed `expected` of case `case_id` for `function`: every key must be an output of
/// the function and have its kind (see [`Function::outputs`]). Missing outputs are not an error
/// here; [`crate::parity::cases::compare::compare`] reports them.
pub fn parse_expected(case_id: &str, function: Function, map: &Map<String, Value>) -> Result<Outputs> {
    let fields = Fields::expected(case_id, map);
    let mut out = Outputs::new();
    for (key, v) in map {
        let Some(&(name, kind)) = function.outputs().iter().find(|(n, _)| n == key) else {
            return Err(fields.error(
                key,
                snippet(v),
                format!(
                    "not an output of {function} (outputs: {})",
                    output_names(function)
                ),
            ));
        };
        let value = match kind {
            Kind::Real => Output::Real(fields.number_at(name, v)?),
            Kind::Int => Output::Int(integer(&fields, name, v)?),
            Kind::Vector(n) => Output::Vector(fields.numbers_at(name, v, Some(n))?),
            Kind::List => Output::Vector(fields.numbers_at(name, v, None)?),
            Kind::Matrix(r, c) => Output::Matrix(fields.rows_at(name, v, Some(r), Some(c))?),
            Kind::Rows => Output::Matrix(fields.rows_at(name, v, None, None)?),
            Kind::Bools => Output::Bools(bools(&fields, name, v)?),
        };
        out.push(name, value);
    }
    out.sort_by_schema(function);
    Ok(out)
}

fn integer(fields: &Fields<'_>, path: &str, v: &Value) -> Result<i64> {
    if let Some(i) = v.as_i64() {
        return Ok(i);
    }
    let x = fields.number_at(path, v)?;
    if x.fract() == 0.0 && x.abs() < 9.0e15 {
        Ok(x as i64)
    } else {
        Err(fields.error(path, snippet(v), "expected an integer"))
    }
}

fn bools(fields: &Fields<'_>, path: &str, v: &Value) -> Result<Vec<bool>> {
    let Value::Array(a) = v else {
        return Err(fields.error(
            path,
            snippet(v),
            format!("expected a list of booleans, got {}", type_name(v)),
        ));
    };
    a.iter()
        .enumerate()
        .map(|(i, x)| match x {
            Value::Bool(b) => Ok(*b),
            other => Err(fields.error(
                &format!("{path}[{i}]"),
                snippet(other),
                format!("expected true or false, got {}", type_name(other)),
            )),
        })
        .collect()
}
