//! `flyonic._native.evaluate`: the paper's evaluation protocol (`flyonic::eval::protocol`) for
//! a trained policy or any Python callable. A `NativePolicy` goes through `run_episodes`, exactly as
//! `flyonic eval` does; a callable goes through `run_actor_episodes`, called once per vector step
//! with the observations of all envs.

use crate::config::{toml_source, TomlSource};
use crate::controller::NativePid;
use crate::env::ActionCheck;
use crate::errors::{no_panic, to_py};
use crate::policy::NativePolicy;
use flyonic::config::TrainConfig;
use flyonic::control::fly_episodes;
use flyonic::env::EnvChoice;
use flyonic::eval::protocol::{
    check_episodes, check_policy_fits, env_table_for_kind, read_env_table, run_actor_episodes, run_episodes,
    EvalMetrics, MAX_EPISODES,
};
use flyonic::policy::streams::{stream, STREAM_EVAL};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The `[env]` table that `env` names: `None` for the policy's own, a kind name (the trained phase
/// and observation layout kept, as `flyonic eval --env KIND`), a dict, TOML text or a path to an env
/// TOML file. A table without the `env` key is of kind `default_kind` (as `flyonic.make(kind,
/// config)` takes the kind apart from the config).
fn env_table(
    env: Option<&Bound<'_, PyAny>>,
    trained: Option<&toml::Table>,
    default_kind: &str,
) -> PyResult<toml::Table> {
    let Some(env) = env else {
        return trained.cloned().ok_or_else(|| {
            PyTypeError::new_err(
                "env: required when evaluating a callable (a kind such as \"quadrotor3d\", an env config dict, TOML text or a TOML file)",
            )
        });
    };
    if let Ok(kind) = env.extract::<String>() {
        let p = std::path::Path::new(&kind);
        if !(kind.contains('=') || kind.contains('\n') || kind.ends_with(".toml") || p.is_file()) {
            let empty = toml::Table::new();
            return Ok(env_table_for_kind(trained.unwrap_or(&empty), &kind));
        }
    }
    let mut table: toml::Table = match toml_source(env, "env")? {
        TomlSource::Text { text, origin } => toml::from_str(&text)
            .map_err(|e| PyValueError::new_err(format!("env ({}): {e}", origin.display())))?,
        TomlSource::File(path) => read_env_table(&path).map_err(to_py)?,
    };
    table
        .entry("env")
        .or_insert_with(|| toml::Value::String(default_kind.into()));
    Ok(table)
}

/// Call the user's policy on an `(n, obs_dim)` batch and copy its `(n, action_dim)` answer into
/// `actions`, checked and mapped by `check` as the env's `step` checks them.
fn call_actor(
    py: Python<'_>,
    f: &Py<PyAny>,
    obs: &[f64],
    od: usize,
    check: &ActionCheck,
    actions: &mut [f64],
) -> PyResult<()> {
    let n = obs.len() / od;
    let na = actions.len() / n;
    let o = PyArray1::from_slice(py, obs).reshape([n, od])?;
    let out = f.call1(py, (o,))?;
    let arr = py
        .import("numpy")?
        .call_method1("ascontiguousarray", (out, "float64"))
        .map_err(|e| PyValueError::new_err(format!("the policy callable's actions are not numbers: {e}")))?;
    let arr: PyReadonlyArrayDyn<'_, f64> = arr.extract()?;
    if arr.shape() != [n, na] {
        return Err(PyValueError::new_err(format!(
            "the policy callable returned actions of shape {:?}; it gets observations of shape ({n}, {od}) and must return ({n}, {na})",
            arr.shape()
        )));
    }
    actions.copy_from_slice(arr.as_slice()?);
    check.apply(actions, true)
}

/// A metric as `flyonic eval --json` writes it: `None` (null) where it is not finite.
fn num(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Fly the test episodes; see `flyonic.evaluate` (evaluation.py) for the arguments.
#[pyfunction]
#[pyo3(signature = (actor, env=None, episodes=None, seed=None, deterministic=false, threads=None, num_envs=None, strict_actions=true, normalize_actions=false))]
#[allow(clippy::too_many_arguments)]
fn evaluate<'py>(
    py: Python<'py>,
    actor: &Bound<'py, PyAny>,
    env: Option<&Bound<'py, PyAny>>,
    episodes: Option<&Bound<'py, PyAny>>,
    seed: Option<u64>,
    deterministic: bool,
    threads: Option<usize>,
    num_envs: Option<usize>,
    strict_actions: bool,
    normalize_actions: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let mut policy = actor.cast::<NativePolicy>().ok().map(|p| p.borrow_mut());
    let pid = actor.cast::<NativePid>().ok().map(|p| p.borrow().preset);
    if policy.is_none() && pid.is_none() && !actor.is_callable() {
        return Err(PyTypeError::new_err(
            "policy: pass a flyonic.Policy, a flyonic.PidController or a callable mapping an (n, obs_dim) \
             float64 array to (n, action_dim) actions",
        ));
    }
    // A controller or callable gets the faithful protocol's layout, as `flyonic eval --controller`.
    let faithful;
    let cfg: &TrainConfig = match &policy {
        Some(p) => &p.loaded.config,
        None => {
            faithful = TrainConfig::default();
            &faithful
        }
    };
    // A policy's default: its run's evaluation env (`[eval] env` over `[env]`), as `flyonic eval`.
    let own = policy.as_ref().map(|p| p.loaded.config.eval_env_table());
    let default_kind = cfg
        .env
        .get("env")
        .and_then(|v| v.as_str())
        .unwrap_or("quadrotor3d");
    let table = env_table(env, own.as_ref(), default_kind)?;
    let k = match episodes.map(|e| e.extract::<usize>()) {
        Some(Ok(k)) => k,
        // Negative or beyond usize.
        Some(Err(_)) => {
            return Err(to_py(flyonic::Error::invalid(
                "episodes",
                episodes.map(|e| e.to_string()).unwrap_or_default(),
                format!("must be 1 to {MAX_EPISODES}"),
            )))
        }
        None => cfg.eval.episodes,
    };
    check_episodes("episodes", k).map_err(to_py)?;
    let n = num_envs.unwrap_or(cfg.ppo.num_envs);
    if !(1..=4096).contains(&n) {
        return Err(PyValueError::new_err(format!(
            "invalid num_envs = {n}: must be 1 to 4096"
        )));
    }
    let threads = threads.unwrap_or(cfg.threads);
    if !(1..=256).contains(&threads) {
        return Err(PyValueError::new_err(format!(
            "invalid threads = {threads}: must be 1 to 256"
        )));
    }
    let seed = seed.unwrap_or(cfg.eval.seed);
    let choice = EnvChoice::parse(&table).map_err(to_py)?;
    let mut venv = choice.make_vec_env(n, seed, threads).map_err(to_py)?;
    if let Some(preset) = pid {
        // As `flyonic eval --controller NAME`: one fresh controller per env, stepping with its dt.
        let EnvChoice::Flight(flight) = &choice else {
            return Err(PyValueError::new_err(
                "the PID controller flies quadrotor3d or office",
            ));
        };
        let controller = preset.controller_for(flight).map_err(to_py)?;
        let eps = py.detach(|| no_panic(|| fly_episodes(&controller, venv.as_mut(), k).map_err(to_py)))?;
        return report(py, &choice, n, seed, &eps);
    }
    let mut rng = stream(seed, STREAM_EVAL);
    let eps = match policy.as_mut() {
        Some(p) => {
            let p = &mut **p;
            check_policy_fits(&p.loaded, &p.path, &choice, venv.obs_dim(), venv.action_dim())
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            let pol = &mut p.loaded.policy;
            py.detach(|| {
                no_panic(|| run_episodes(pol, venv.as_mut(), k, deterministic, &mut rng).map_err(to_py))
            })?
        }
        None => {
            let f: Py<PyAny> = actor.clone().unbind();
            let od = venv.obs_dim();
            let (space, names) = choice.effective_action_space().map_err(to_py)?;
            let check = ActionCheck::new(space, names, strict_actions, normalize_actions);
            let mut raised: Option<PyErr> = None;
            let res = py.detach(|| {
                no_panic(|| {
                    Ok(run_actor_episodes(venv.as_mut(), k, |obs, _, actions| {
                        Python::attach(|py| call_actor(py, &f, obs, od, &check, actions)).map_err(|e| {
                            raised = Some(e);
                            flyonic::Error::Other("the policy callable failed".into())
                        })
                    }))
                })
            })?;
            if let Some(e) = raised {
                return Err(e);
            }
            res.map_err(to_py)?
        }
    };
    report(py, &choice, n, seed, &eps)
}

/// The dict of `flyonic eval --json` for the episodes `eps` of `n` envs on `seed`: the metrics and,
/// for the flight envs, the optimality gap (`{"mean", "min", "reference", "gap", "reference_kind"}`, docs/planning.md).
fn report<'py>(
    py: Python<'py>,
    choice: &EnvChoice,
    n: usize,
    seed: u64,
    eps: &[flyonic::env::EpisodeSummary],
) -> PyResult<Bound<'py, PyDict>> {
    let d = metrics_dict(py, &EvalMetrics::from_episodes(eps))?;
    if let Some(ends) = flyonic::eval::protocol::end_reason_counts(eps) {
        d.set_item("end_reasons", ends)?;
    }
    let gap = py.detach(|| {
        no_panic(|| flyonic::eval::protocol::optimality_gap(choice, None, n, seed, eps).map_err(to_py))
    })?;
    if let Some(g) = gap {
        let list = |v: &[Option<f64>]| v.iter().map(|x| x.and_then(num)).collect::<Vec<_>>();
        let o = PyDict::new(py);
        o.set_item("mean", num(g.mean))?;
        o.set_item("min", num(g.min))?;
        o.set_item("reference", list(&g.references))?;
        o.set_item("gap", list(&g.gaps))?;
        o.set_item("reference_kind", g.source.name())?;
        d.set_item("optimality_gap", o)?;
    }
    Ok(d)
}

/// The metrics as a dict with the keys and values of `flyonic eval --json` (non-finite values as `None`).
pub fn metrics_dict<'py>(py: Python<'py>, m: &EvalMetrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("episodes", m.episodes)?;
    d.set_item("success_rate", num(m.success_rate))?;
    d.set_item("avg_velocity", num(m.avg_velocity))?;
    d.set_item("avg_completion_time", num(m.avg_completion_time))?;
    d.set_item("best_completion_time", num(m.best_completion_time))?;
    d.set_item("mean_return", num(m.mean_return))?;
    Ok(d)
}

/// Add this file's classes and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(evaluate, m)?)
}
