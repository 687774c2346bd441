//! One environment, `flyonic._native.Env` (wrapped by `flyonic.envs.FlyonicEnv`), and what the
//! vector env shares with it: configs from Python values, action checks and `info` dicts.

use crate::errors::to_py;
use flyonic::config::TrainConfig;
use flyonic::env::perturb::config::Scales;
use flyonic::env::{env_rng, make_env, BoxSpace, EndReason, EnvConfig, Environment, StepInfo};
use flyonic::Error;
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyReadonlyArray2, PyUntypedArray};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use rand_chacha::ChaCha8Rng;
use std::sync::Mutex;

/// The most levels of dicts, lists and `tolist()` results a config from Python may nest. Real
/// configs nest 3 or 4 (TOML text itself is refused by the parser past about 80), and a dict or
/// list that contains itself, or an object whose `tolist()` returns itself, reaches this limit
/// instead of recursing until the stack overflows.
const MAX_DEPTH: usize = 32;

/// A Python value of a config as TOML (`field` names it in errors; `depth` is how many dicts and
/// lists enclose it). Numpy scalars and arrays go through `tolist()`. `None` is `Ok(None)`: a
/// dict entry holding it is left out (TOML has no null; an absent key takes its default).
pub(crate) fn to_toml(v: &Bound<'_, PyAny>, field: &str, depth: usize) -> PyResult<Option<toml::Value>> {
    use toml::Value as T;
    if v.is_none() {
        return Ok(None);
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Some(T::Boolean(b.is_true())));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v
            .extract()
            .map_err(|_| to_py(Error::invalid(field, v.to_string(), "must fit a 64-bit integer")))?;
        return Ok(Some(T::Integer(i)));
    }
    if let Ok(f) = v.cast::<PyFloat>() {
        return Ok(Some(T::Float(f.value())));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Some(T::String(s.to_str()?.to_owned())));
    }
    let is_list = v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>();
    let has_tolist = v.hasattr(intern!(v.py(), "tolist"))?;
    if depth >= MAX_DEPTH && (is_list || has_tolist || v.is_instance_of::<PyDict>()) {
        return Err(to_py(Error::invalid(
            if field.is_empty() { "config" } else { field },
            format!("a {} nested deeper than {MAX_DEPTH} levels", v.get_type().name()?),
            "configs nest at most that many levels of dicts and lists (does a dict or list contain itself?)",
        )));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(Some(T::Table(dict_table(d, field, depth)?)));
    }
    if is_list {
        let items = v
            .try_iter()?
            .enumerate()
            .map(|(i, x)| {
                let sub = format!("{field}[{i}]");
                to_toml(&x?, &sub, depth + 1)?
                    .ok_or_else(|| to_py(Error::invalid(sub, "None", "lists cannot hold None")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(Some(T::Array(items)));
    }
    if has_tolist {
        return to_toml(&v.call_method0(intern!(v.py(), "tolist"))?, field, depth + 1);
    }
    Err(to_py(Error::invalid(
        field,
        v.get_type().name()?.to_string(),
        "must be a bool, number, string, list or dict",
    )))
}

/// A dict of a config as a TOML table (see [`to_toml`]; `None` entries left out): a whole config
/// with `field = ""` and `depth = 0`.
pub(crate) fn dict_table(d: &Bound<'_, PyDict>, field: &str, depth: usize) -> PyResult<toml::Table> {
    let mut table = toml::Table::new();
    for (k, x) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| to_py(Error::invalid(field, k.to_string(), "table keys must be strings")))?;
        let sub = if field.is_empty() {
            key.clone()
        } else {
            format!("{field}.{key}")
        };
        if let Some(value) = to_toml(&x, &sub, depth + 1)? {
            table.insert(key, value);
        }
    }
    Ok(table)
}

/// The env config of `kind` from `config`: `None` (the defaults), a TOML text (`origin` names it
/// in errors) or a dict, with the keys of the `[env]` table; a whole run config (with an `[env]`
/// table) gives the env `flyonic eval` flies its policy on (`TrainConfig::env_table_of`: `eval.env`
/// and the last curriculum phase's overrides over `[env]`). A missing `env` key is `kind`; another
/// one is an error.
pub(crate) fn env_config(kind: &str, config: Option<&Bound<'_, PyAny>>, origin: &str) -> PyResult<EnvConfig> {
    let mut table = match config {
        None => toml::Table::new(),
        Some(c) => match c.cast::<PyString>() {
            Ok(text) => toml::from_str::<toml::Table>(text.to_str()?).map_err(|e| {
                to_py(Error::Parse {
                    path: origin.into(),
                    message: e.to_string(),
                })
            })?,
            Err(_) => match c.cast::<PyDict>() {
                Ok(d) => dict_table(d, "", 0)?,
                Err(_) => return Err(to_py(Error::invalid("config", c.to_string(), "must be a dict"))),
            },
        },
    };
    // A whole run config's `[env]` table may leave the kind out too.
    if let Some(toml::Value::Table(env)) = table.get_mut("env") {
        env.entry("env")
            .or_insert_with(|| toml::Value::String(kind.into()));
    }
    let mut table = TrainConfig::env_table_of(table, origin).map_err(to_py)?;
    match table.get("env") {
        None => {
            table.insert("env".into(), toml::Value::String(kind.into()));
        }
        Some(toml::Value::String(k)) if k == kind => {}
        Some(other) => {
            return Err(to_py(Error::invalid(
                "env",
                other.to_string(),
                format!("this is a \"{kind}\" environment: leave the key out or make that environment"),
            )))
        }
    }
    let text = toml::to_string(&table).map_err(|e| to_py(Error::Other(format!("config: {e}"))))?;
    EnvConfig::from_toml_str(&text, origin).map_err(to_py)
}

/// `x` as an f64 numpy array: float64 arrays as they are, other real (bool, integer, float)
/// arrays and sequences converted; anything else (complex, strings, objects) is a `ValueError`
/// naming `field`.
pub(crate) fn f64_array<'py>(x: &Bound<'py, PyAny>, field: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = x.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let py = x.py();
    let np = py.import(intern!(py, "numpy"))?;
    let arr = np.call_method1(intern!(py, "asarray"), (x,)).map_err(|e| {
        to_py(Error::invalid(
            field,
            e.value(py).to_string(),
            "must be an array of numbers",
        ))
    })?;
    let untyped = arr.cast::<PyUntypedArray>()?;
    let dtype = untyped.dtype();
    if !matches!(dtype.kind(), b'b' | b'i' | b'u' | b'f') {
        return Err(to_py(Error::invalid(
            field,
            format!("dtype {}", dtype.str()?),
            "must be an array of real numbers (float64; bool, integer and other float arrays are converted)",
        )));
    }
    let converted = arr.call_method1(intern!(py, "astype"), (intern!(py, "float64"),))?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
}

/// Check that `x` has shape `shape`; the error names `field` and the action entries.
pub(crate) fn check_shape(
    x: &Bound<'_, PyArrayDyn<f64>>,
    shape: &[usize],
    field: &str,
    names: &[&str],
) -> PyResult<()> {
    if x.shape() == shape {
        return Ok(());
    }
    let fmt = |s: &[usize]| {
        let inner: Vec<String> = s.iter().map(|d| d.to_string()).collect();
        if s.len() == 1 {
            format!("({},)", inner[0])
        } else {
            format!("({})", inner.join(", "))
        }
    };
    Err(to_py(Error::invalid(
        field,
        format!("an array of shape {}", fmt(x.shape())),
        format!("must have shape {} ({})", fmt(shape), names.join(", ")),
    )))
}

/// The action bounds of an env, how strictly they are enforced and whether actions come
/// normalised: the one place where actions from Python (env, vector env, evaluated callables) are
/// checked, with the library's rule (`BoxSpace::admit`, `BoxSpace::from_unit`).
#[derive(Debug, Clone)]
pub(crate) struct ActionCheck {
    /// The range that has an effect (what the env receives).
    pub space: BoxSpace,
    /// What the caller's actions must lie in: `space`, or `[-1, 1]` with `normalized`.
    pub bounds: BoxSpace,
    pub names: &'static [&'static str],
    /// Reject finite actions outside `bounds` (else they go to the env unchanged, which clamps
    /// them as the Rust API does; normalised ones are mapped and clipped to `space`).
    pub strict: bool,
    /// Actions are in `[-1, 1]`, mapped linearly onto `space` (−1 → low, +1 → high).
    pub normalized: bool,
}

impl ActionCheck {
    /// The checks of actions for `space` (entries `names`).
    pub fn new(space: BoxSpace, names: &'static [&'static str], strict: bool, normalized: bool) -> Self {
        let d = space.dim();
        let bounds = if normalized {
            BoxSpace {
                low: vec![-1.0; d],
                high: vec![1.0; d],
            }
        } else {
            space.clone()
        };
        ActionCheck {
            space,
            bounds,
            names,
            strict,
            normalized,
        }
    }

    /// Check one action or a row-major batch of them in place (`batched` puts the row index into
    /// the field name) and turn them into what the env receives. Non-finite entries are errors, and
    /// with `strict` entries outside `bounds` in their own precision (float32 roundings of a bound
    /// are the bound); normalised actions are then mapped onto `space`.
    pub fn apply(&self, actions: &mut [f64], batched: bool) -> PyResult<()> {
        for (row, action) in actions.chunks_exact_mut(self.space.dim()).enumerate() {
            for (j, a) in action.iter_mut().enumerate() {
                let admitted = match (a.is_finite(), self.strict) {
                    (false, _) => None,
                    (true, true) => self.bounds.admit(j, *a),
                    (true, false) => Some(*a),
                };
                if let Some(v) = admitted {
                    *a = if self.normalized {
                        self.space.from_unit(j, v)
                    } else {
                        v
                    };
                    continue;
                }
                let field = if batched {
                    format!("actions[{row}][{j}] ({})", self.names[j])
                } else {
                    format!("action[{j}] ({})", self.names[j])
                };
                let (lo, hi) = (self.bounds.low[j], self.bounds.high[j]);
                let allowed = match (a.is_finite(), self.normalized) {
                    (false, _) => "must be a finite number".into(),
                    (true, false) => format!(
                        "must lie in the action space [{lo}, {hi}] (the range that has an effect; clip to it)"
                    ),
                    (true, true) => format!(
                        "must lie in the normalised action space [-1, 1] (mapped onto [{}, {}]; clip to it)",
                        self.space.low[j], self.space.high[j]
                    ),
                };
                return Err(to_py(Error::invalid(field, *a, allowed)));
            }
        }
        Ok(())
    }
}

/// Copy `x` (already checked to hold `dst.len()` values) into `dst`, in row-major order.
pub(crate) fn copy_into(x: &Bound<'_, PyArrayDyn<f64>>, dst: &mut [f64]) {
    let x = x.readonly();
    match x.as_slice() {
        Ok(s) => dst.copy_from_slice(s),
        Err(_) => {
            for (d, s) in dst.iter_mut().zip(x.as_array().iter()) {
                *d = *s;
            }
        }
    }
}

/// The name of an end reason, or `None`.
pub(crate) fn reason_name(r: Option<EndReason>) -> Option<&'static str> {
    r.map(EndReason::name)
}

/// A step's `info` as a dict: every [`StepInfo`] field (`completion_time` and `end_reason` are
/// `None` until they hold), and once the episode has ended a `"summary"` of it.
pub(crate) fn info_dict<'py>(py: Python<'py>, i: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "t"), i.t)?;
    d.set_item(intern!(py, "steps"), i.steps)?;
    d.set_item(intern!(py, "reached"), i.reached)?;
    d.set_item(intern!(py, "n_targets"), i.n_targets)?;
    d.set_item(intern!(py, "reached_in_step"), i.reached_in_step)?;
    d.set_item(intern!(py, "progress"), i.progress)?;
    d.set_item(intern!(py, "path_length"), i.path_length)?;
    d.set_item(intern!(py, "speed"), i.speed)?;
    d.set_item(intern!(py, "off_path"), i.off_path)?;
    d.set_item(intern!(py, "episode_return"), i.episode_return)?;
    d.set_item(intern!(py, "completion_time"), i.completion_time)?;
    d.set_item(intern!(py, "end_reason"), reason_name(i.end))?;
    if i.end.is_some() {
        d.set_item(intern!(py, "summary"), summary_dict(py, i)?)?;
    }
    Ok(d)
}

/// `info["drawn"]`: the episode's parameter scales (docs/environments.md, Domain randomisation),
/// only when the env config randomises any.
fn add_drawn<'py>(py: Python<'py>, info: &Bound<'py, PyDict>, drawn: Option<Scales>) -> PyResult<()> {
    let Some(s) = drawn else { return Ok(()) };
    let d = PyDict::new(py);
    for (name, v) in s.named() {
        d.set_item(name, v)?;
    }
    info.set_item(intern!(py, "drawn"), d)
}

/// What the Rust vector env reports for a finished episode (`flyonic::env::EpisodeSummary`),
/// from the episode's last `info`.
pub(crate) fn summary_dict<'py>(py: Python<'py>, i: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "episode_return"), i.episode_return)?;
    d.set_item(intern!(py, "length"), i.steps)?;
    d.set_item(intern!(py, "success"), i.completion_time.is_some())?;
    d.set_item(intern!(py, "t_end"), i.t)?;
    d.set_item(intern!(py, "path_length"), i.path_length)?;
    d.set_item(intern!(py, "truncated"), i.end == Some(EndReason::TimeLimit))?;
    d.set_item(intern!(py, "end_reason"), reason_name(i.end))?;
    Ok(d)
}

/// Sizes, names and bounds of an env, for the Python spaces: `action_low`/`action_high` are what
/// `check` admits (the effective range, or `[-1, 1]` with normalised actions).
pub(crate) fn spec_dict<'py>(
    py: Python<'py>,
    env: &dyn Environment,
    check: &ActionCheck,
) -> PyResult<Bound<'py, PyDict>> {
    let s = env.spec();
    let d = PyDict::new(py);
    d.set_item("kind", s.kind.name())?;
    d.set_item("observation_names", s.observation_names.to_vec())?;
    d.set_item("action_names", s.action_names.to_vec())?;
    d.set_item(
        "observation_low",
        PyArray1::from_slice(py, &s.observation_space.low),
    )?;
    d.set_item(
        "observation_high",
        PyArray1::from_slice(py, &s.observation_space.high),
    )?;
    d.set_item("action_low", PyArray1::from_slice(py, &check.bounds.low))?;
    d.set_item("action_high", PyArray1::from_slice(py, &check.bounds.high))?;
    d.set_item("normalized_actions", check.normalized)?;
    d.set_item("strict_actions", check.strict)?;
    d.set_item(
        "declared_action_low",
        PyArray1::from_slice(py, &s.action_space.low),
    )?;
    d.set_item(
        "declared_action_high",
        PyArray1::from_slice(py, &s.action_space.high),
    )?;
    let cfg = env.config();
    d.set_item("dt", cfg.dt)?;
    d.set_item("r_tol", cfg.r_tol)?;
    d.set_item(
        "phase",
        match cfg.phase {
            flyonic::env::Phase::Slow => "slow",
            flyonic::env::Phase::Fast => "fast",
        },
    )?;
    d.set_item("config_toml", cfg.to_toml_string().map_err(to_py)?)?;
    Ok(d)
}

/// A state for `set_state` that does not parse or fit: a `ValueError` naming `state`.
pub(crate) fn state_error(e: Error) -> PyErr {
    match e {
        Error::Other(m) => to_py(Error::invalid("state", "the given state", m)),
        e => to_py(e),
    }
}

/// The checks of one env's actions.
pub(crate) fn action_check(env: &dyn Environment, strict: bool, normalized: bool) -> ActionCheck {
    let s = env.spec();
    ActionCheck::new(s.effective_action_space, s.action_names, strict, normalized)
}

/// One flyonic environment. Courses are drawn from `env_rng(seed, stream)`
/// (`ChaCha8Rng::seed_from_u64(seed)` on stream `stream`), as `flyonic fly --seed` (stream 0)
/// and the vector env (env i: stream i) do.
#[pyclass(module = "flyonic._native", name = "Env")]
pub struct NativeEnv {
    /// In a mutex only so that the class is `Sync`; `&mut self` methods use `get_mut`.
    env: Mutex<Box<dyn Environment + Send>>,
    rng: ChaCha8Rng,
    check: ActionCheck,
    action: Vec<f64>,
}

impl NativeEnv {
    fn env(&self) -> std::sync::MutexGuard<'_, Box<dyn Environment + Send>> {
        self.env.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl NativeEnv {
    /// `kind` ("quadrotor3d", "vtol2d", "office") with `config` (see `env_config`);
    /// `normalize_actions`: actions in `[-1, 1]`, mapped onto the action space.
    #[new]
    #[pyo3(signature = (kind, config=None, origin="config", strict_actions=true, normalize_actions=false))]
    fn new(
        kind: &str,
        config: Option<&Bound<'_, PyAny>>,
        origin: &str,
        strict_actions: bool,
        normalize_actions: bool,
    ) -> PyResult<Self> {
        let cfg = env_config(kind, config, origin)?;
        let env = make_env(&cfg).map_err(to_py)?;
        let check = action_check(env.as_ref(), strict_actions, normalize_actions);
        let action = vec![0.0; check.space.dim()];
        Ok(NativeEnv {
            env: Mutex::new(env),
            rng: env_rng(0, 0),
            check,
            action,
        })
    }

    /// Sizes, names, bounds and config of the env.
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        spec_dict(py, self.env().as_ref(), &self.check)
    }

    /// The course RNG and the episode in progress as JSON text (`Environment::save_state`), for
    /// pickling and copying.
    fn get_state(&self) -> PyResult<String> {
        let state = serde_json::json!({"rng": self.rng, "episode": self.env().save_state()});
        serde_json::to_string(&state).map_err(|e| to_py(Error::Other(e.to_string())))
    }

    /// Restore `get_state` of an env built with the same arguments (a `ValueError` naming what
    /// does not fit otherwise; the env unchanged).
    fn set_state(&mut self, state: &str) -> PyResult<()> {
        let bad = |e: String| to_py(Error::invalid("state", "the given text", e));
        let mut v: serde_json::Value = serde_json::from_str(state).map_err(|e| bad(e.to_string()))?;
        let rng: ChaCha8Rng =
            serde_json::from_value(v["rng"].take()).map_err(|e| bad(format!("rng: {e}")))?;
        let env = self.env.get_mut().unwrap_or_else(|e| e.into_inner());
        env.load_state(&v["episode"]).map_err(state_error)?;
        self.rng = rng;
        Ok(())
    }

    /// Start an episode: with `seed`, restart the course RNG at `env_rng(seed, stream)` first;
    /// with `waypoints` (an (N + 1) × 3 array, the last point the dummy one) fly those instead of
    /// drawing. Returns `(obs, info)`.
    #[pyo3(signature = (seed=None, stream=0, waypoints=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        stream: u64,
        waypoints: Option<PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        if let Some(s) = seed {
            self.rng = env_rng(s, stream as usize);
        }
        let env = self.env.get_mut().unwrap_or_else(|e| e.into_inner());
        let obs = match waypoints {
            Some(w) => {
                let w = w.as_array();
                if w.ncols() != 3 {
                    return Err(to_py(Error::invalid(
                        "waypoints",
                        format!("an array of shape ({}, {})", w.nrows(), w.ncols()),
                        "must have shape (N + 1, 3): one (x, y, z) row per point, the last one the dummy point",
                    )));
                }
                let points: Vec<flyonic::Vec3> = w
                    .rows()
                    .into_iter()
                    .map(|r| flyonic::Vec3::new(r[0], r[1], r[2]))
                    .collect();
                env.reset_with_waypoints(&points).map_err(to_py)?
            }
            None => env.reset(&mut self.rng).map_err(to_py)?,
        };
        let obs = PyArray1::from_slice(py, obs);
        let info = info_dict(py, &env.info())?;
        add_drawn(py, &info, env.drawn())?;
        Ok((obs, info))
    }

    /// One step: `(obs, reward, terminated, truncated, info)`. The action must have shape
    /// (action_dim,), real entries, all finite, and (strict) inside the action space.
    fn step<'py>(&mut self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let a = f64_array(action, "action")?;
        check_shape(&a, &[self.action.len()], "action", self.check.names)?;
        copy_into(&a, &mut self.action);
        self.check.apply(&mut self.action, false)?;
        let env = self.env.get_mut().unwrap_or_else(|e| e.into_inner());
        let drawn = env.drawn();
        let s = env.step(&self.action).map_err(to_py)?;
        let obs = PyArray1::from_slice(py, s.obs);
        let info = info_dict(py, &s.info)?;
        add_drawn(py, &info, drawn)?;
        (obs, s.reward, s.terminated, s.truncated, info).into_pyobject(py)
    }

    /// The current position `x_W` (3 values).
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.env().body().x_w.as_slice())
    }

    /// The waypoints of the episode, (N + 1) × 3 (the last one is the dummy point), and which of
    /// them have been reached.
    fn course<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray2<f64>>, Vec<bool>)> {
        course_arrays(py, self.env().as_ref())
    }
}

/// The waypoints of `env`'s episode, (N + 1) × 3 (the last one is the dummy point), and which of
/// them have been reached.
pub(crate) fn course_arrays<'py>(
    py: Python<'py>,
    env: &dyn Environment,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Vec<bool>)> {
    let c = env.course();
    let rows: Vec<Vec<f64>> = c.points().iter().map(|p| vec![p.x, p.y, p.z]).collect();
    let points = if rows.is_empty() {
        PyArray2::zeros(py, [0, 3], false)
    } else {
        PyArray2::from_vec2(py, &rows)?
    };
    Ok((points, c.reached().to_vec()))
}

/// The text of the config file `path`, read as the CLI reads one (`flyonic::io::read_config_text`:
/// a regular file of at most `flyonic::io::MAX_CONFIG_BYTES`, else an `OSError` saying so).
#[pyfunction]
fn read_config_text(py: Python<'_>, path: std::path::PathBuf) -> PyResult<String> {
    py.detach(|| flyonic::io::read_config_text(&path)).map_err(to_py)
}

/// Add this file's classes and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeEnv>()?;
    m.add_function(wrap_pyfunction!(read_config_text, m)?)?;
    Ok(())
}
