//! A curriculum of several phases in one training config (docs/training.md, "A curriculum in one
//! run"): `[[curriculum.phase]]` entries, each with its environment and reward overrides, optional
//! PPO overrides and an advance rule; `flyonic train` runs them in order in one output directory.
//!
//! ```toml
//! [[curriculum.phase]]
//! name = "slow"
//! steps = 500_000                  # advance after this many vector steps of the phase
//!
//! [[curriculum.phase]]
//! name = "fast"
//! env = { phase = "fast" }         # merged over the run's [env] table
//! restart = true                   # start like a new run with `seed` warm-started from phase 1
//! seed = 2
//! ```
//!
//! A phase's effective config ([`TrainConfig::phase_config`]) is the run's config with the phase's
//! `env` table merged over the run's `[env]` (a table that names `env` stands alone instead) and
//! over the evaluation env of `eval.env` if there is one, its `ppo.lr` / `entropy_weight` / `gamma` /
//! `gae_lambda` and,
//! for a `restart` phase, its seed. At a phase boundary the
//! weights, ADAM's state and the observation statistics carry on. Without `restart` the
//! environments are rebuilt for the new phase and every env keeps its random stream and its
//! episode in flight (which goes on under the new settings), and so do the rollout in progress
//! and the action-sampling and minibatch-shuffling streams. With `restart = true` the phase starts
//! as a new run with its `seed` would: fresh episodes from new env streams, new action-sampling
//! and shuffling streams, the rollout in progress dropped, so its first update comes after
//! `ppo.rollout_steps + 1` vector steps of the phase.

use crate::config::TrainConfig;
use crate::env::choice::EnvChoice;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// `[curriculum]`: the phases, run in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curriculum {
    /// The `[[curriculum.phase]]` entries (at least one).
    pub phase: Vec<PhaseConfig>,
}

/// One `[[curriculum.phase]]` entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseConfig {
    /// Name in `train.csv`, `eval.csv`, the plots and messages (required; 1–32 characters out of
    /// letters, digits, `_`, `-`, `.`, `+`; unique in the curriculum).
    pub name: String,
    /// Environment overrides merged over the run's `[env]` table key by key (a `waypoints` table
    /// naming a `generator` replaces the source, as in an env file); a table naming `env` is the
    /// whole environment instead. Default: none (the run's `[env]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env: Option<toml::Table>,
    /// PPO settings of this phase. Default: the run's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ppo: Option<PhasePpo>,
    /// Advance after this many vector steps of the phase (≥ 1). Exactly one of `steps` and
    /// `success` is required, except that the last phase may have neither (it then runs until
    /// `train.total_steps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
    /// Advance once the periodic evaluation's success rate is ≥ this, in (0, 1], for
    /// `evaluations` evaluations of the phase in a row (needs `eval.every > 0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub success: Option<f64>,
    /// With `success`: how many evaluations in a row (≥ 1; default: 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluations: Option<u32>,
    /// With `success`: advance anyway after this many vector steps of the phase (≥ 1; default:
    /// none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<u64>,
    /// Start the phase as a new run with `seed` (module docs; default: false, the envs and
    /// streams carry on). Not on the first phase.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub restart: bool,
    /// With `restart`: the seed of the new streams (default: the run's `seed` + the phase's index).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// At the phase's start, set logσ of every action to this, in [−20, 2] (a cut of the action
    /// noise, as `train.init_log_std` does for a warm start; needs `policy.log_std =
    /// "state_independent"`). ADAM's moments of logσ carry on. Not on the first phase.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_log_std: Option<f64>,
}

/// The PPO settings a phase may change: all are scalars of the update, so the buffers, the
/// networks and the optimiser state are unaffected.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhasePpo {
    /// `ppo.lr` during the phase (the schedule of `ppo.lr_schedule` applies to it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lr: Option<f64>,
    /// `ppo.entropy_weight` during the phase.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub entropy_weight: Option<f64>,
    /// `ppo.gamma` during the phase (the update that straddles the boundary uses the new value
    /// for its whole rollout).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// `ppo.gae_lambda` during the phase (as `gamma`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gae_lambda: Option<f64>,
    /// With `ppo.lr_schedule = "linear_per_phase"`: anneal the phase's `lr` over this many vector
    /// steps from its start instead of over its own steps (≥ 1; a phase transcribed from a run
    /// that was stopped before the end of its schedule).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lr_steps: Option<u64>,
}

/// When a phase ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Advance {
    /// After this many vector steps of the phase.
    Steps(u64),
    /// When `evaluations` evaluations of the phase in a row reach a success rate ≥ `rate`, or
    /// after `max_steps` vector steps of the phase.
    Success {
        /// Threshold on the success rate, in (0, 1].
        rate: f64,
        /// Evaluations in a row, ≥ 1.
        evaluations: u32,
        /// Vector steps after which the phase ends anyway.
        max_steps: Option<u64>,
    },
    /// Never (the last phase without a rule: until `train.total_steps`).
    Never,
}

impl PhaseConfig {
    /// The phase's advance rule (valid after [`TrainConfig::validate`]).
    pub fn advance(&self) -> Advance {
        match (self.steps, self.success) {
            (Some(n), _) => Advance::Steps(n),
            (None, Some(rate)) => Advance::Success {
                rate,
                evaluations: self.evaluations.unwrap_or(1),
                max_steps: self.max_steps,
            },
            (None, None) => Advance::Never,
        }
    }
}

/// `patch` over `base` as the module docs say: a patch naming `env` stands alone, any other is
/// merged key by key.
fn overlay(base: &toml::Table, patch: Option<&toml::Table>) -> toml::Table {
    match patch {
        None => base.clone(),
        Some(p) if p.contains_key("env") => p.clone(),
        Some(p) => {
            let mut v = toml::Value::Table(base.clone());
            crate::env::config::merge(&mut v, toml::Value::Table(p.clone()));
            match v {
                toml::Value::Table(t) => t,
                _ => unreachable!("merging a table into a table gives a table"),
            }
        }
    }
}

/// An env table for flying a trained policy: the table without `reference_starts`, a training
/// device (docs/environments.md, Reference starts), so that every flight starts at the real start.
pub fn without_training_devices(mut table: toml::Table) -> toml::Table {
    table.remove("reference_starts");
    table
}

/// An error of an env table, placed under `field` (`curriculum.phase[1].env`, `eval.env`).
fn in_field(e: Error, field: &str) -> Error {
    match e {
        Error::Invalid {
            field: f,
            value,
            allowed,
        } => Error::Invalid {
            field: format!("{field}.{}", f.strip_prefix("env.").unwrap_or(&f)),
            value,
            allowed,
        },
        Error::Parse { message, .. } => Error::Parse {
            path: field.into(),
            message,
        },
        other => other,
    }
}

fn name_ok(s: &str) -> bool {
    (1..=32).contains(&s.len()) && s.chars().all(|c| c.is_ascii_alphanumeric() || "_-.+".contains(c))
}

impl TrainConfig {
    /// The curriculum's phases (empty without a curriculum).
    pub fn phases(&self) -> &[PhaseConfig] {
        self.curriculum.as_ref().map_or(&[], |c| &c.phase)
    }

    /// The effective config of phase `k` (module docs); without a curriculum, the config itself.
    pub fn phase_config(&self, k: usize) -> TrainConfig {
        let mut c = self.clone();
        let Some(p) = self.phases().get(k) else {
            return c;
        };
        c.env = overlay(&self.env, p.env.as_ref());
        // The phase's overrides apply to the evaluation env too: over `eval.env` (itself over the
        // run's [env]) when they are keys, while a whole env table of the phase takes `eval.env`'s
        // keys over it. The result is a whole table.
        c.eval.env = self.eval.env.as_ref().map(|e| match &p.env {
            Some(pe) if !pe.contains_key("env") => overlay(&overlay(&self.env, Some(e)), Some(pe)),
            _ => overlay(&c.env, Some(e)),
        });
        if let Some(o) = p.ppo {
            c.ppo.lr = o.lr.unwrap_or(c.ppo.lr);
            c.ppo.entropy_weight = o.entropy_weight.unwrap_or(c.ppo.entropy_weight);
            c.ppo.gamma = o.gamma.unwrap_or(c.ppo.gamma);
            c.ppo.gae_lambda = o.gae_lambda.unwrap_or(c.ppo.gae_lambda);
        }
        // The streams in use come from the last restart up to this phase.
        for (i, q) in self.phases().iter().enumerate().take(k + 1) {
            if q.restart {
                c.seed = q.seed.unwrap_or(self.seed.wrapping_add(i as u64));
            }
        }
        c
    }

    /// The steps `[t₀, t₁)` over which `ppo.lr_schedule = "linear_per_phase"` anneals at vector
    /// step `t`, when every phase but the last advances by `steps`: `t₀` is the start of the phase
    /// that holds `t`, `t₁` its end (the last phase's: `train.total_steps`) or `t₀ + ppo.lr_steps`
    /// of the phase. `[0, train.total_steps)` without a curriculum or with a phase that advances
    /// on its success rate.
    pub fn phase_window(&self, t: u64) -> (u64, u64) {
        let total = self.train.total_steps;
        let mut t0 = 0u64;
        for p in self.phases() {
            let end = match p.advance() {
                Advance::Steps(n) if t >= t0.saturating_add(n) => {
                    t0 = t0.saturating_add(n);
                    continue;
                }
                Advance::Steps(n) => t0.saturating_add(n),
                Advance::Never => total.max(t0),
                Advance::Success { .. } => return (0, total),
            };
            let lr_steps = p.ppo.and_then(|o| o.lr_steps);
            return (t0, lr_steps.map_or(end, |n| t0.saturating_add(n)));
        }
        (t0, total.max(t0))
    }

    /// The env of the last phase of the run: the observation layout its policy
    /// reads (`lookahead_targets`, `velocity_frame`; every env of a run has the same).
    pub fn trained_env(&self) -> Result<EnvChoice> {
        let last = self.phases().len().saturating_sub(1);
        EnvChoice::parse(&self.phase_config(last).env)
    }

    /// The environment table of the periodic evaluation: `eval.env` over `[env]` (module docs),
    /// without `reference_starts`: an evaluation flies from the course's real start.
    pub fn eval_env_table(&self) -> toml::Table {
        without_training_devices(overlay(&self.env, self.eval.env.as_ref()))
    }

    /// The env `flyonic eval` and `flyonic fly` fly this run's final policy on: the last phase's
    /// evaluation env ([`TrainConfig::eval_env_table`] of [`TrainConfig::phase_config`]), whose
    /// config the final checkpoint carries.
    pub fn flown_env_table(&self) -> toml::Table {
        self.phase_config(self.phases().len().saturating_sub(1))
            .eval_env_table()
    }

    /// The env table of a config given to a binding (Python, the C ABI): `table` itself when it
    /// holds the keys of an `[env]` table, or for a whole run config (one with an `[env]` table,
    /// parsed and validated as `flyonic train` does; `origin` names it in errors) its
    /// [`TrainConfig::flown_env_table`], the env the CLI evaluates that run's policy on.
    pub fn env_table_of(table: toml::Table, origin: &str) -> Result<toml::Table> {
        if !matches!(table.get("env"), Some(toml::Value::Table(_))) {
            return Ok(table);
        }
        let text = toml::to_string(&table).map_err(|e| Error::Other(format!("{origin}: {e}")))?;
        Ok(TrainConfig::from_toml_str(&text, std::path::Path::new(origin))?.flown_env_table())
    }

    /// The evaluation's environment, with errors named under `eval.env`.
    pub fn eval_env(&self) -> Result<EnvChoice> {
        EnvChoice::parse(&self.eval_env_table()).map_err(|e| {
            if self.eval.env.is_some() {
                in_field(e, "eval.env")
            } else {
                e
            }
        })
    }

    /// Check the curriculum (module docs) and `eval.env`: every rule, name and override, and
    /// that every phase's training and evaluation environments parse. Nothing is built.
    pub(crate) fn validate_curriculum(&self) -> Result<()> {
        if let Some(t) = &self.eval.env {
            if t.is_empty() {
                return Err(Error::invalid(
                    "eval.env",
                    "{}",
                    "give the keys to change, or leave eval.env out (default: the training env)",
                ));
            }
        }
        let Some(c) = &self.curriculum else {
            return match self.eval.env {
                Some(_) => self.eval_env().map(drop),
                None => Ok(()),
            };
        };
        if c.phase.is_empty() {
            return Err(Error::invalid(
                "curriculum.phase",
                "[]",
                "needs at least one [[curriculum.phase]] entry (or leave [curriculum] out)",
            ));
        }
        let last = c.phase.len() - 1;
        for (k, p) in c.phase.iter().enumerate() {
            let f = |key: &str| format!("curriculum.phase[{k}].{key}");
            if !name_ok(&p.name) {
                return Err(Error::invalid(
                    f("name"),
                    format!("{:?}", p.name),
                    "1–32 characters out of letters, digits, _ - . +",
                ));
            }
            if let Some(j) = c.phase[..k].iter().position(|q| q.name == p.name) {
                return Err(Error::invalid(
                    f("name"),
                    format!("{:?}", p.name),
                    format!("must differ from the name of curriculum.phase[{j}]"),
                ));
            }
            match (p.steps, p.success) {
                (Some(_), Some(_)) => {
                    return Err(Error::invalid(
                        f("steps"),
                        "given with success",
                        "a phase advances by `steps` or by `success`, not both",
                    ))
                }
                (None, None) if k < last => {
                    return Err(Error::invalid(
                        f("steps"),
                        "missing",
                        "every phase but the last needs an advance rule: steps = N or success = x",
                    ))
                }
                (Some(0), _) => return Err(Error::invalid(f("steps"), 0, "must be ≥ 1 vector step")),
                _ => {}
            }
            if p.success.is_none() {
                for (key, given) in [
                    ("evaluations", p.evaluations.is_some()),
                    ("max_steps", p.max_steps.is_some()),
                ] {
                    if given {
                        return Err(Error::invalid(f(key), "given", "only used with success = x"));
                    }
                }
            }
            if let Some(x) = p.success {
                if !(x.is_finite() && x > 0.0 && x <= 1.0) {
                    return Err(Error::invalid(f("success"), x, "must be in (0, 1]"));
                }
                if self.eval.validation_seed.is_none() {
                    return Err(Error::invalid(
                        f("success"),
                        x,
                        format!(
                            "reads the periodic evaluation, which flies the reported test courses (eval.seed = {}): \
                             set eval.validation_seed to a seed of its own, a validation set",
                            self.eval.seed
                        ),
                    ));
                }
                if self.eval.every == 0 {
                    return Err(Error::invalid(
                        "eval.every",
                        0,
                        format!("curriculum.phase[{k}] advances on the success rate of the periodic evaluation: set eval.every > 0"),
                    ));
                }
            }
            if p.evaluations == Some(0) {
                return Err(Error::invalid(f("evaluations"), 0, "must be ≥ 1"));
            }
            if p.max_steps == Some(0) {
                return Err(Error::invalid(f("max_steps"), 0, "must be ≥ 1 vector step"));
            }
            if k == 0 && (p.restart || p.seed.is_some()) {
                return Err(Error::invalid(
                    f(if p.restart { "restart" } else { "seed" }),
                    "given",
                    "the first phase starts the run: set the run's seed at the top of the file",
                ));
            }
            if self.ppo.lr_schedule == crate::config::LrSchedule::LinearPerPhase
                && k < last
                && p.steps.is_none()
            {
                return Err(Error::invalid(
                    f("success"),
                    "given",
                    "ppo.lr_schedule = \"linear_per_phase\" anneals each phase over its steps: every phase \
                     but the last needs steps = N",
                ));
            }
            if let Some(v) = p.init_log_std {
                if !(v.is_finite() && (-20.0..=2.0).contains(&v)) {
                    return Err(Error::invalid(f("init_log_std"), v, "must be in [-20, 2]"));
                }
                if k == 0 || self.policy.log_std != crate::policy::LogStdMode::StateIndependent {
                    return Err(Error::invalid(
                        f("init_log_std"),
                        v,
                        "needs a phase after the first and policy.log_std = \"state_independent\" \
                         (the first phase starts from policy.log_std_init)",
                    ));
                }
            }
            if p.seed.is_some() && !p.restart {
                return Err(Error::invalid(
                    f("seed"),
                    "given",
                    "only used with restart = true (without it the streams carry on)",
                ));
            }
            if let Some(o) = p.ppo {
                if let Some(lr) = o.lr {
                    crate::config::in_range(&f("ppo.lr"), lr, 1e-12, 10.0)?;
                }
                if let Some(w) = o.entropy_weight {
                    crate::config::in_range(&f("ppo.entropy_weight"), w, 0.0, 1e6)?;
                }
                if let Some(n) = o.lr_steps {
                    if n == 0 || self.ppo.lr_schedule != crate::config::LrSchedule::LinearPerPhase {
                        return Err(Error::invalid(
                            f("ppo.lr_steps"),
                            n,
                            "≥ 1, with ppo.lr_schedule = \"linear_per_phase\"",
                        ));
                    }
                }
                for (key, v) in [("ppo.gamma", o.gamma), ("ppo.gae_lambda", o.gae_lambda)] {
                    if let Some(v) = v {
                        crate::config::in_range(&f(key), v, 0.0, 1.0)?;
                    }
                }
            }
            let pc = self.phase_config(k);
            EnvChoice::parse(&pc.env).map_err(|e| in_field(e, &f("env")))?;
            pc.eval_env()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn parse(s: &str) -> Result<TrainConfig> {
        TrainConfig::from_toml_str(s, Path::new("c.toml"))
    }

    const TWO: &str = r#"
[env]
env = "quadrotor3d"
[eval]
every = 100
validation_seed = 7
[[curriculum.phase]]
name = "slow"
steps = 1000
[[curriculum.phase]]
name = "fast"
env = { phase = "fast", fast = { v_min = 5.0 } }
ppo = { lr = 3e-5 }
success = 0.95
evaluations = 2
max_steps = 5000
restart = true
"#;

    #[test]
    fn phases_parse_merge_over_the_env_table_and_round_trip() {
        let c = parse(TWO).unwrap();
        let ps = c.phases();
        assert_eq!(ps.len(), 2);
        assert_eq!(ps[0].advance(), Advance::Steps(1000));
        assert_eq!(
            ps[1].advance(),
            Advance::Success {
                rate: 0.95,
                evaluations: 2,
                max_steps: Some(5000)
            }
        );
        let p0 = c.phase_config(0);
        assert_eq!((p0.env.clone(), p0.seed, p0.ppo.lr), (c.env.clone(), 1, 1e-4));
        let p1 = c.phase_config(1);
        // The fast table merged key by key: v_min replaced, v_max kept from the faithful fast phase.
        let Ok(EnvChoice::Flight(e)) = EnvChoice::parse(&p1.env) else {
            panic!("a flight env")
        };
        assert_eq!(e.phase, crate::env::Phase::Fast);
        assert_eq!((e.fast.v_min, e.fast.v_max), (5.0, 50.0));
        // restart without a seed: the run's seed + the phase index.
        assert_eq!((p1.seed, p1.ppo.lr, p1.ppo.entropy_weight), (2, 3e-5, 0.01));
        // The effective config is itself a valid config, and every config round-trips.
        parse(&p1.to_toml_string().unwrap()).unwrap();
        assert_eq!(parse(&c.to_toml_string().unwrap()).unwrap(), c);
        // A config without a curriculum writes no [curriculum] and no eval.env (files stay as before).
        let plain = TrainConfig::default().to_toml_string().unwrap();
        assert!(
            !plain.contains("curriculum") && !plain.contains("[eval.env]"),
            "{plain}"
        );
    }

    #[test]
    fn an_env_table_naming_env_stands_alone() {
        let base: toml::Table =
            toml::from_str("env = \"office\"\nphase = \"fast\"\nwaypoints = { generator = \"horizontal\" }")
                .unwrap();
        let patch: toml::Table = toml::from_str("env = \"office\"").unwrap();
        assert_eq!(overlay(&base, Some(&patch)), patch);
        let r: toml::Table = toml::from_str("r_tol = 0.3").unwrap();
        let merged = overlay(&base, Some(&r));
        assert_eq!(merged.get("phase"), base.get("phase"));
        assert_eq!(merged.get("r_tol").and_then(|v| v.as_float()), Some(0.3));
    }

    #[test]
    fn invalid_curricula_are_clear_errors() {
        let cases: &[(&str, &str, &[&str])] = &[
            (
                "steps = 1000",
                "[curriculum]\nphase = []",
                &["curriculum.phase", "at least one"],
            ),
            ("steps = 1000", "steps = 0", &["curriculum.phase[1].steps", "≥ 1"]),
            (
                "steps = 1000",
                "success = 1.5",
                &["curriculum.phase[1].success", "(0, 1]"],
            ),
            (
                "steps = 1000",
                "success = 0.0",
                &["curriculum.phase[1].success", "(0, 1]"],
            ),
            (
                "steps = 1000",
                "success = 0.9\nevaluations = 0",
                &["phase[1].evaluations", "≥ 1"],
            ),
            (
                "steps = 1000",
                "success = 0.9\nmax_steps = 0",
                &["phase[1].max_steps"],
            ),
            (
                "steps = 1000",
                "steps = 5\nsuccess = 0.9",
                &["phase[1].steps", "not both"],
            ),
            (
                "steps = 1000",
                "steps = 5\nevaluations = 2",
                &["phase[1].evaluations", "success"],
            ),
            ("steps = 1000", "stepz = 5", &["stepz", "c.toml"]),
            ("steps = 1000", "ppo = { clip_range = 0.1 }", &["clip_range"]),
            (
                "steps = 1000",
                "ppo = { gamma = 1.5 }",
                &["curriculum.phase[1].ppo.gamma", "1.5"],
            ),
            (
                "steps = 1000",
                "ppo = { gae_lambda = -0.5 }",
                &["curriculum.phase[1].ppo.gae_lambda"],
            ),
            (
                "steps = 1000",
                "ppo = { lr = -1.0 }",
                &["curriculum.phase[1].ppo.lr"],
            ),
            ("steps = 1000", "seed = 3", &["phase[1].seed", "restart"]),
            (
                "steps = 1000",
                "env = { r_tol = -1.0 }",
                &["curriculum.phase[1].env.r_tol"],
            ),
            (
                "steps = 1000",
                "env = { bogus = 1 }",
                &["curriculum.phase[1].env", "bogus"],
            ),
            ("", "steps = 5", &["curriculum.phase[0].steps", "advance rule"]),
            (
                "steps = 1000\nrestart = true",
                "",
                &["curriculum.phase[0].restart", "first phase"],
            ),
        ];
        for (first, second, want) in cases {
            let text = if second.starts_with("[curriculum]") {
                format!("[env]\nenv = \"quadrotor3d\"\n{second}\n")
            } else {
                format!(
                    "[env]\nenv = \"quadrotor3d\"\n[eval]\nvalidation_seed = 7\n[[curriculum.phase]]\nname = \"a\"\n{first}\n\
                     [[curriculum.phase]]\nname = \"b\"\n{second}\n"
                )
            };
            let e = parse(&text).unwrap_err().to_string();
            assert!(want.iter().all(|w| e.contains(w)), "{text}\n→ {e}");
        }
        let same = "[env]\nenv = \"quadrotor3d\"\n[[curriculum.phase]]\nname = \"a\"\nsteps = 5\n\
                    [[curriculum.phase]]\nname = \"a\"\n";
        let e = parse(same).unwrap_err().to_string();
        assert!(
            e.contains("curriculum.phase[1].name") && e.contains("phase[0]"),
            "{e}"
        );
        let bad = "[env]\nenv = \"quadrotor3d\"\n[[curriculum.phase]]\nname = \"a,b\"\n";
        assert!(parse(bad).unwrap_err().to_string().contains("phase[0].name"));
        let no_eval = "[env]\nenv = \"quadrotor3d\"\n[eval]\nevery = 0\nvalidation_seed = 7\n[[curriculum.phase]]\nname = \"a\"\nsuccess = 0.5\n";
        let e = parse(no_eval).unwrap_err().to_string();
        assert!(e.contains("eval.every") && e.contains("phase[0]"), "{e}");
        // A success rule may not read the reported test courses.
        let e = parse(&no_eval.replace("every = 0\nvalidation_seed = 7\n", ""))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("phase[0].success") && e.contains("eval.validation_seed"),
            "{e}"
        );
        let e = parse(&no_eval.replace("every = 0\nvalidation_seed = 7", "validation_seed = 1000003"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("eval.validation_seed") && e.contains("must differ"),
            "{e}"
        );
        let e = parse("[env]\nenv = \"quadrotor3d\"\n[eval]\nenv = { r_tol = 0.0 }\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("eval.env.r_tol"), "{e}");
    }
}
