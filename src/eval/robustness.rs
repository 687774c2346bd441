//! The robustness report of `flyonic eval POLICY --robustness SPEC` (docs/training.md, Robustness
//! report): one model parameter is set to each value of a sweep in turn, everything else as in the
//! evaluation env, and the policy flies the same seeded test courses at every value (a fixed value
//! draws nothing from the env stream, so the courses do not depend on it).
//!
//! `SPEC` is `NAME=LO:HI:COUNT` (COUNT values evenly from LO to HI) or `NAME=V1,V2,…`, with NAME a
//! `[randomize]` parameter (`mass`, `inertia`, `thrust`, `arm`, `rotor_torque`, `rotation_damping`,
//! `gravity`: scales of the nominal value), `motor_time_constant` (τ in s; 0 = no motor model) or
//! `action_delay` (whole steps; 0 = no delay).

use crate::env::perturb::config::PARAMETERS;
use crate::env::EnvChoice;
use crate::eval::protocol::{run_episodes, EvalMetrics};
use crate::policy::streams::{stream, STREAM_EVAL};
use crate::policy::Policy;
use crate::{Error, Result};
use std::fmt::Write as _;

/// The most values one sweep may have.
pub const MAX_VALUES: usize = 1000;

/// What a sweep varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Swept {
    /// A `[randomize]` parameter, fixed at each value (a scale of the nominal value).
    Scale(&'static str),
    /// The `[motor]` time constant \[s\] (0: the motor model off).
    MotorTimeConstant,
    /// The `[delay]` steps (0: no delay).
    ActionDelay,
}

impl Swept {
    /// The name in a spec and in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Swept::Scale(n) => n,
            Swept::MotorTimeConstant => "motor_time_constant",
            Swept::ActionDelay => "action_delay",
        }
    }

    pub fn axis_label(self) -> String {
        match self {
            Swept::Scale(n) => format!("{n} scale"),
            Swept::MotorTimeConstant => "motor time constant [s]".into(),
            Swept::ActionDelay => "action delay [steps]".into(),
        }
    }
}

/// A parsed `--robustness` spec.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// The parameter.
    pub parameter: Swept,
    /// Its values, in order.
    pub values: Vec<f64>,
}

fn spec_error(spec: &str, why: impl Into<String>) -> Error {
    Error::invalid("--robustness", spec, why)
}

impl SweepSpec {
    /// Parse `NAME=LO:HI:COUNT` or `NAME=V1,V2,…` (module docs). Errors name `--robustness`.
    pub fn parse(spec: &str) -> Result<Self> {
        let names = || {
            let mut all: Vec<&str> = PARAMETERS.to_vec();
            all.extend(["motor_time_constant", "action_delay"]);
            all.join(", ")
        };
        let (name, rest) = spec
            .split_once('=')
            .ok_or_else(|| spec_error(spec, "must be NAME=LO:HI:COUNT or NAME=V1,V2,…"))?;
        let parameter = match name.trim() {
            "motor_time_constant" => Swept::MotorTimeConstant,
            "action_delay" => Swept::ActionDelay,
            n => match PARAMETERS.iter().find(|p| **p == n) {
                Some(p) => Swept::Scale(p),
                None => return Err(spec_error(spec, format!("NAME must be one of {}", names()))),
            },
        };
        let number = |s: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| spec_error(spec, format!("`{}` is not a finite number", s.trim())))
        };
        let values = if rest.contains(':') {
            let parts: Vec<&str> = rest.split(':').collect();
            let [lo, hi, count] = parts[..] else {
                return Err(spec_error(spec, "a range is LO:HI:COUNT"));
            };
            let (lo, hi) = (number(lo)?, number(hi)?);
            let count: usize = count
                .trim()
                .parse()
                .ok()
                .filter(|c| (1..=MAX_VALUES).contains(c))
                .ok_or_else(|| {
                    spec_error(spec, format!("COUNT must be a whole number, 1 to {MAX_VALUES}"))
                })?;
            if lo > hi {
                return Err(spec_error(spec, "needs LO <= HI"));
            }
            if count == 1 {
                vec![lo]
            } else {
                (0..count)
                    .map(|i| lo + (hi - lo) * i as f64 / (count - 1) as f64)
                    .collect()
            }
        } else {
            let v = rest.split(',').map(number).collect::<Result<Vec<f64>>>()?;
            if v.len() > MAX_VALUES {
                return Err(spec_error(spec, format!("at most {MAX_VALUES} values")));
            }
            v
        };
        for v in &values {
            let ok = match parameter {
                Swept::ActionDelay => *v >= 0.0 && v.fract() == 0.0,
                _ => *v >= 0.0,
            };
            if !ok {
                let what = if parameter == Swept::ActionDelay {
                    "action_delay values must be whole numbers of steps >= 0"
                } else {
                    "values must be >= 0"
                };
                return Err(spec_error(spec, format!("{what} (got {v})")));
            }
        }
        Ok(SweepSpec { parameter, values })
    }

    /// The `[env]` table `base` with the swept parameter set to `value` (the env config then
    /// validates the value).
    pub fn table_for(&self, base: &toml::Table, value: f64) -> toml::Table {
        let mut t = base.clone();
        let sub = |t: &mut toml::Table, key: &str| -> toml::Table {
            match t.remove(key) {
                Some(toml::Value::Table(s)) => s,
                _ => toml::Table::new(),
            }
        };
        match self.parameter {
            Swept::Scale(name) => {
                let mut r = sub(&mut t, "randomize");
                r.insert(name.into(), toml::Value::Float(value));
                t.insert("randomize".into(), toml::Value::Table(r));
            }
            Swept::MotorTimeConstant => {
                let mut m = sub(&mut t, "motor");
                if value > 0.0 {
                    m.insert("time_constant".into(), toml::Value::Float(value));
                    t.insert("motor".into(), toml::Value::Table(m));
                }
            }
            Swept::ActionDelay => {
                t.remove("delay");
                if value > 0.0 {
                    let mut d = toml::Table::new();
                    d.insert("steps".into(), toml::Value::Integer(value as i64));
                    t.insert("delay".into(), toml::Value::Table(d));
                }
            }
        }
        t
    }
}

/// How each value of a sweep is evaluated (as `flyonic eval` evaluates once).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepOptions {
    /// Test episodes per value.
    pub episodes: usize,
    /// Seed of the test courses and of the action sampling (fresh at every value).
    pub seed: u64,
    /// Envs of the vector env.
    pub num_envs: usize,
    /// Threads of the vector env.
    pub threads: usize,
    /// Fly the mean action.
    pub deterministic: bool,
}

/// One value of a sweep and the evaluation there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepRow {
    /// The parameter's value.
    pub value: f64,
    /// The metrics (docs/training.md, Evaluation protocol).
    pub metrics: EvalMetrics,
}

/// Evaluate `policy` at every value of `spec` on the env table `base`.
pub fn sweep(
    policy: &mut Policy,
    base: &toml::Table,
    spec: &SweepSpec,
    opt: &SweepOptions,
) -> Result<Vec<SweepRow>> {
    let choices = spec
        .values
        .iter()
        .map(|&v| EnvChoice::parse(&spec.table_for(base, v)))
        .collect::<Result<Vec<_>>>()?;
    let mut rows = Vec::with_capacity(choices.len());
    for (choice, &value) in choices.iter().zip(&spec.values) {
        let mut env = choice.make_vec_env(opt.num_envs, opt.seed, opt.threads)?;
        let mut rng = stream(opt.seed, STREAM_EVAL);
        let eps = run_episodes(policy, env.as_mut(), opt.episodes, opt.deterministic, &mut rng)?;
        rows.push(SweepRow {
            value,
            metrics: EvalMetrics::from_episodes(&eps),
        });
    }
    Ok(rows)
}

/// The rows as CSV: `parameter,value,episodes,success_rate,avg_completion_time,avg_velocity,
/// best_completion_time,mean_return` (NaN where nothing succeeded).
pub fn to_csv(parameter: Swept, rows: &[SweepRow]) -> String {
    let mut s = String::from(
        "parameter,value,episodes,success_rate,avg_completion_time,avg_velocity,best_completion_time,mean_return\n",
    );
    for r in rows {
        let m = &r.metrics;
        // A value of an evenly spaced range is lo + k·step: 0.8500000000000001 for 0.85. Twelve
        // significant digits print the value the sweep asked for.
        let value = format!("{:.11e}", r.value).parse().unwrap_or(r.value);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{}",
            parameter.name(),
            crate::io::number_text::num(value),
            m.episodes,
            m.success_rate,
            m.avg_completion_time,
            m.avg_velocity,
            m.best_completion_time,
            m.mean_return
        );
    }
    s
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn specs_parse_to_their_values() {
        let s = SweepSpec::parse("mass=0.8:1.2:5").unwrap();
        assert_eq!(s.parameter, Swept::Scale("mass"));
        // 0.8 + 0.4·i/4.
        assert_eq!(
            s.values,
            vec![0.8, 0.9, 0.8 + 0.4 * 2.0 / 4.0, 0.8 + 0.4 * 3.0 / 4.0, 1.2]
        );
        let s = SweepSpec::parse("action_delay=0,1,2").unwrap();
        assert_eq!((s.parameter, s.values), (Swept::ActionDelay, vec![0.0, 1.0, 2.0]));
        assert_eq!(SweepSpec::parse("gravity=1:1:1").unwrap().values, vec![1.0]);
        for (bad, needle) in [
            ("mass", "NAME=LO:HI:COUNT"),
            ("wingspan=1,2", "NAME must be one of mass"),
            ("mass=1.2:0.8:3", "LO <= HI"),
            ("mass=0.8:1.2:0", "COUNT"),
            ("mass=0.8:1.2", "LO:HI:COUNT"),
            ("mass=a,b", "`a` is not a finite number"),
            ("action_delay=0.5", "whole numbers"),
            ("thrust=-1,1", ">= 0"),
        ] {
            let e = SweepSpec::parse(bad).unwrap_err().to_string();
            assert!(e.contains("--robustness") && e.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn tables_set_the_one_parameter() {
        let base: toml::Table = toml::from_str(
            "env = \"quadrotor3d\"\n[randomize]\nmass = { uniform = [0.9, 1.1] }\n[motor]\nacts_on = \"pwm\"\n",
        )
        .unwrap();
        let t = SweepSpec::parse("mass=1.2,1.3").unwrap().table_for(&base, 1.3);
        assert_eq!(t["randomize"]["mass"].as_float(), Some(1.3));
        let m = SweepSpec::parse("motor_time_constant=0,0.05").unwrap();
        assert_eq!(
            m.table_for(&base, 0.05)["motor"]["time_constant"].as_float(),
            Some(0.05)
        );
        assert_eq!(m.table_for(&base, 0.05)["motor"]["acts_on"].as_str(), Some("pwm"));
        assert!(!m.table_for(&base, 0.0).contains_key("motor"));
        let d = SweepSpec::parse("action_delay=0,2").unwrap();
        assert_eq!(d.table_for(&base, 2.0)["delay"]["steps"].as_integer(), Some(2));
        assert!(!d.table_for(&base, 0.0).contains_key("delay"));
        // Each table is a valid env config.
        for t in [d.table_for(&base, 2.0), m.table_for(&base, 0.05)] {
            EnvChoice::parse(&t).unwrap();
        }
    }

    /// Two rows of a mass sweep: every flight succeeds at 0.8, none at 1.2.
    pub(crate) fn two_mass_rows() -> [SweepRow; 2] {
        let m = |rate: f64, t: f64| EvalMetrics {
            episodes: 10,
            success_rate: rate,
            avg_velocity: 4.0 / t,
            avg_completion_time: t,
            best_completion_time: t,
            mean_return: 1.0,
            mean_length: 100.0,
        };
        [
            SweepRow {
                value: 0.8,
                metrics: m(1.0, 2.0),
            },
            SweepRow {
                value: 1.2,
                metrics: m(0.0, f64::NAN),
            },
        ]
    }

    #[test]
    fn the_csv_holds_every_value() {
        let rows = two_mass_rows();
        let csv = to_csv(Swept::Scale("mass"), &rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[1], "mass,0.8,10,1,2,2,2,1");
        assert_eq!(lines[2], "mass,1.2,10,0,NaN,NaN,NaN,1");
        // The second value of 0.8:1.2:9 is 0.8 + 0.4/8 = 0.8500000000000001 in f64; it prints as 0.85.
        let spec = SweepSpec::parse("mass=0.8:1.2:9").unwrap();
        let [mut second, _] = two_mass_rows();
        second.value = spec.values[1];
        assert_ne!(spec.values[1], 0.85);
        assert!(to_csv(Swept::Scale("mass"), &[second]).contains("\nmass,0.85,"));
    }
}
