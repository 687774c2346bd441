//! N environments stepped together, `flyonic._native.VecEnv` (wrapped by
//! `flyonic.vector.VectorEnv`): the Rust `VecEnv`, stepped with the GIL released, writing into
//! numpy arrays it owns; `info` entries are numpy arrays with Gymnasium's `_name` masks.

use crate::env::{
    action_check, check_shape, copy_into, course_arrays, env_config, f64_array, reason_name, spec_dict,
    state_error, ActionCheck,
};
use crate::errors::to_py;
use flyonic::env::{
    make_env, AutoReset, EnvConfig, EnvKind, PlanarTailsitter, Quadrotor, StepInfo, VecEnv, VecEnvironment,
    Vehicle, MIN_ENVS_PER_THREAD,
};
use flyonic::Error;
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;

/// The most envs one vector env holds (about 1–3 GB of env state): a larger count is refused
/// before anything is allocated; a count the memory cannot hold is a `MemoryError`.
const MAX_ENVS: usize = 1 << 20;
/// The most waypoints over all envs of one vector env (a few GB of course buffers).
const MAX_COURSE_POINTS: usize = 1 << 26;

/// The Rust vector env of any vehicle.
enum AnyVec {
    Quadrotor(VecEnv<Quadrotor>),
    Tailsitter(VecEnv<PlanarTailsitter>),
    Tailsitter3d(VecEnv<flyonic::env::Tailsitter>),
}

/// `$body` with `$v` bound to the `VecEnv` inside an [`AnyVec`].
macro_rules! on_vec {
    ($e:expr, $v:ident => $body:expr) => {
        match $e {
            AnyVec::Quadrotor($v) => $body,
            AnyVec::Tailsitter($v) => $body,
            AnyVec::Tailsitter3d($v) => $body,
        }
    };
}

fn build<V: Vehicle>(
    cfg: &EnvConfig,
    n: usize,
    threads: usize,
    mode: AutoReset,
) -> flyonic::Result<VecEnv<V>> {
    let mut v = VecEnv::<V>::new(cfg, n, 0, threads)?;
    v.set_autoreset(mode);
    Ok(v)
}

/// The Rust vector env and the buffers its steps write.
#[pyclass(module = "flyonic._native", name = "VecEnv")]
pub struct NativeVecEnv {
    /// In a mutex only so that the class is `Sync`; `&mut self` methods use `get_mut`.
    env: Mutex<AnyVec>,
    cfg: EnvConfig,
    n: usize,
    od: usize,
    ad: usize,
    threads: usize,
    same_step: bool,
    step_info: bool,
    /// Whether `reset` has been called: stepping before it is refused, as for the single env.
    started: bool,
    check: ActionCheck,
    actions: Vec<f64>,
    dones: Vec<bool>,
    truncated: Vec<bool>,
    infos: Vec<StepInfo>,
    final_obs: Vec<f64>,
    final_infos: Vec<StepInfo>,
    obs: Py<PyArray2<f64>>,
    rewards: Py<PyArray1<f64>>,
    terminated_out: Py<PyArray1<bool>>,
    truncated_out: Py<PyArray1<bool>>,
    all_true: Py<PyArray1<bool>>,
}

#[pymethods]
impl NativeVecEnv {
    /// `num_envs` envs of `kind` with `config` (as `Env`), on up to `threads` threads (at most one
    /// per 64 envs). `autoreset` is "next_step" or "same_step".
    #[new]
    #[pyo3(signature = (kind, num_envs, threads=1, config=None, origin="config", autoreset="next_step", strict_actions=true, step_info=true, normalize_actions=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        kind: &str,
        num_envs: usize,
        threads: usize,
        config: Option<&Bound<'_, PyAny>>,
        origin: &str,
        autoreset: &str,
        strict_actions: bool,
        step_info: bool,
        normalize_actions: bool,
    ) -> PyResult<Self> {
        let mode = match autoreset {
            "next_step" => AutoReset::NextStep,
            "same_step" => AutoReset::SameStep,
            other => {
                return Err(to_py(Error::invalid(
                    "autoreset_mode",
                    format!("\"{other}\""),
                    "must be \"next_step\" or \"same_step\" (gymnasium.vector.AutoresetMode.NEXT_STEP / SAME_STEP)",
                )))
            }
        };
        if num_envs == 0 || num_envs > MAX_ENVS {
            return Err(to_py(Error::invalid(
                "num_envs",
                num_envs,
                format!("must be in 1..={MAX_ENVS}"),
            )));
        }
        if threads == 0 {
            return Err(to_py(Error::invalid("threads", 0, "must be >= 1")));
        }
        let cfg = env_config(kind, config, origin)?;
        let points = num_envs.saturating_mul(cfg.num_waypoints + 1);
        if points > MAX_COURSE_POINTS {
            return Err(to_py(Error::invalid(
                "num_envs",
                num_envs,
                format!(
                    "num_envs × (num_waypoints + 1) = {points} course points; at most {MAX_COURSE_POINTS} fit one vector env"
                ),
            )));
        }
        let one = make_env(&cfg).map_err(to_py)?;
        let check = action_check(one.as_ref(), strict_actions, normalize_actions);
        let (od, ad) = (one.spec().obs_dim(), check.space.dim());
        let threads = threads.min(num_envs / MIN_ENVS_PER_THREAD).max(1);
        let env = match cfg.env {
            EnvKind::Quadrotor3d | EnvKind::Office => {
                build(&cfg, num_envs, threads, mode).map(AnyVec::Quadrotor)
            }
            EnvKind::Vtol2d => build(&cfg, num_envs, threads, mode).map(AnyVec::Tailsitter),
            EnvKind::Vtol3d => build(&cfg, num_envs, threads, mode).map(AnyVec::Tailsitter3d),
        }
        .map_err(to_py)?;
        let n = num_envs;
        Ok(NativeVecEnv {
            env: Mutex::new(env),
            cfg,
            n,
            od,
            ad,
            threads,
            same_step: mode == AutoReset::SameStep,
            step_info,
            started: false,
            check,
            actions: buffer(n * ad, 0.0, n)?,
            dones: buffer(n, false, n)?,
            truncated: buffer(n, false, n)?,
            infos: buffer(n, empty_info(), n)?,
            final_obs: buffer(n * od, 0.0, n)?,
            final_infos: buffer(n, empty_info(), n)?,
            obs: PyArray1::from_vec(py, buffer(n * od, 0.0, n)?)
                .reshape([n, od])?
                .unbind(),
            rewards: PyArray1::from_vec(py, buffer(n, 0.0, n)?).unbind(),
            terminated_out: PyArray1::from_vec(py, buffer(n, false, n)?).unbind(),
            truncated_out: PyArray1::from_vec(py, buffer(n, false, n)?).unbind(),
            all_true: PyArray1::from_vec(py, buffer(n, true, n)?).unbind(),
        })
    }

    /// Number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.n
    }

    /// Threads that step them.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// Sizes, names, bounds and config of one env.
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        spec_dict(py, make_env(&self.cfg).map_err(to_py)?.as_ref(), &self.check)
    }

    /// Every env's RNG stream and episode in progress as JSON text (`VecEnvironment::save_state`;
    /// `None` before the first reset), for pickling and copying.
    fn get_state(&self) -> Option<String> {
        if !self.started {
            return None;
        }
        let env = self.env.lock().unwrap_or_else(|e| e.into_inner());
        on_vec!(&*env, v => v.save_state()).map(|s| s.to_string())
    }

    /// Restore `get_state` of a vector env built with the same arguments (a `ValueError` naming
    /// what does not fit otherwise; the envs unchanged).
    fn set_state(&mut self, state: &str) -> PyResult<()> {
        let v: serde_json::Value = serde_json::from_str(state)
            .map_err(|e| to_py(Error::invalid("state", "the given text", e.to_string())))?;
        let env = self.env.get_mut().unwrap_or_else(|e| e.into_inner());
        on_vec!(env, e => e.load_state(&v)).map_err(state_error)?;
        self.dones.fill(false);
        self.started = true;
        Ok(())
    }

    /// The current position `x_W` of env `i` (3 values).
    fn position<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.inspect(i, |e| PyArray1::from_slice(py, e.body().x_w.as_slice()))
    }

    /// The waypoints of env `i`'s episode, (N + 1) × 3, and which of them have been reached.
    fn course<'py>(&self, py: Python<'py>, i: usize) -> PyResult<(Bound<'py, PyArray2<f64>>, Vec<bool>)> {
        self.inspect(i, |e| course_arrays(py, e))?
    }

    /// Reset every env (with `seed`: env i first restarts at `env_rng(seed, i)`). Returns the
    /// observation buffer and `info`.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyDict>)> {
        let obs = self.obs.bind(py).clone();
        {
            let mut rw = obs.readwrite();
            let o = rw
                .as_slice_mut()
                .map_err(|e| to_py(Error::Other(e.to_string())))?;
            let env = self.env.get_mut().unwrap_or_else(|e| e.into_inner());
            py.detach(|| {
                on_vec!(env, v => {
                    if let Some(s) = seed {
                        v.reseed(s);
                    }
                    v.reset_all(o)
                })
            });
        }
        self.dones.fill(false);
        self.started = true;
        let info = self.info(py)?;
        Ok((obs, info))
    }

    /// Step every env: `(obs, rewards, terminated, truncated, info)`, the first four the buffers
    /// this object owns (overwritten by the next call); before the first `reset` a `RuntimeError`,
    /// as for the single env. `actions` must have shape
    /// (num_envs, action_dim), finite entries and (strict) lie in the action space.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        if !self.started {
            return Err(to_py(flyonic::env::waypoint_env::not_reset_error()));
        }
        let a = f64_array(actions, "actions")?;
        check_shape(&a, &[self.n, self.ad], "actions", self.check.names)?;
        copy_into(&a, &mut self.actions);
        self.check.apply(&mut self.actions, true)?;
        let (obs, rewards) = (self.obs.bind(py).clone(), self.rewards.bind(py).clone());
        {
            let (mut o, mut r) = (obs.readwrite(), rewards.readwrite());
            let o = o.as_slice_mut().map_err(|e| to_py(Error::Other(e.to_string())))?;
            let r = r.as_slice_mut().map_err(|e| to_py(Error::Other(e.to_string())))?;
            let env = self.env.get_mut().unwrap_or_else(|e| e.into_inner());
            let (actions, dones, truncated) = (&self.actions, &mut self.dones, &mut self.truncated);
            py.detach(|| on_vec!(env, v => v.step(actions, o, r, dones, truncated)));
        }
        let (term, trunc) = (
            self.terminated_out.bind(py).clone(),
            self.truncated_out.bind(py).clone(),
        );
        {
            let (mut t, mut u) = (term.readwrite(), trunc.readwrite());
            let t = t.as_slice_mut().map_err(|e| to_py(Error::Other(e.to_string())))?;
            let u = u.as_slice_mut().map_err(|e| to_py(Error::Other(e.to_string())))?;
            for i in 0..self.n {
                t[i] = self.dones[i] && !self.truncated[i];
                u[i] = self.truncated[i];
            }
        }
        let info = self.info(py)?;
        Ok((obs, rewards, term, trunc, info))
    }
}

impl NativeVecEnv {
    /// `f` of env `i` (an `IndexError` unless `i < num_envs`).
    fn inspect<R>(&self, i: usize, f: impl FnOnce(&dyn flyonic::env::Environment) -> R) -> PyResult<R> {
        let env = self.env.lock().unwrap_or_else(|e| e.into_inner());
        on_vec!(&*env, v => v.inspect(i, f)).ok_or_else(|| {
            pyo3::exceptions::PyIndexError::new_err(format!(
                "invalid env index {i}: must be in 0..{}",
                self.n
            ))
        })
    }

    /// The `info` of the last reset or step: per-env `StepInfo` arrays (with `step_info`) and,
    /// for envs whose episode ended, `summary` (and with same-step autoreset `final_obs` and
    /// `final_info`), each with its Gymnasium mask `_name`.
    fn info<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let any_ended = self.dones.iter().any(|&e| e);
        if !self.step_info && !any_ended {
            return Ok(d);
        }
        let env = self.env.get_mut().unwrap_or_else(|e| e.into_inner());
        let (infos, final_obs, final_infos) = (&mut self.infos, &mut self.final_obs, &mut self.final_infos);
        on_vec!(env, v => v.write_infos(infos, &self.dones, final_obs, final_infos));
        if self.step_info {
            info_arrays(py, &d, &self.infos, self.all_true.bind(py))?;
        }
        if any_ended {
            let mask = PyArray1::from_slice(py, &self.dones);
            let summary = PyDict::new(py);
            summary_arrays(py, &summary, &self.final_infos, &self.dones)?;
            d.set_item(intern!(py, "summary"), summary)?;
            d.set_item(intern!(py, "_summary"), &mask)?;
            if self.same_step {
                let fo = PyArray2::<f64>::zeros(py, [self.n, self.od], false);
                {
                    let mut w = fo.readwrite();
                    let w = w.as_slice_mut().map_err(|e| to_py(Error::Other(e.to_string())))?;
                    for (i, _) in self.dones.iter().enumerate().filter(|(_, &e)| e) {
                        let row = i * self.od..(i + 1) * self.od;
                        w[row.clone()].copy_from_slice(&self.final_obs[row]);
                    }
                }
                let fi = PyDict::new(py);
                info_arrays(py, &fi, &self.final_infos, &mask)?;
                d.set_item(intern!(py, "final_obs"), fo)?;
                d.set_item(intern!(py, "_final_obs"), &mask)?;
                d.set_item(intern!(py, "final_info"), fi)?;
                d.set_item(intern!(py, "_final_info"), &mask)?;
            }
        }
        Ok(d)
    }
}

/// `vec![fill; len]` for a buffer of a vector env of `n` envs: a `MemoryError` naming `num_envs`
/// where the memory cannot hold it.
fn buffer<T: Clone>(len: usize, fill: T, n: usize) -> PyResult<Vec<T>> {
    flyonic::error::try_vec(len, fill, "num_envs", n).map_err(to_py)
}

fn empty_info() -> StepInfo {
    StepInfo {
        t: 0.0,
        steps: 0,
        reached: 0,
        n_targets: 0,
        reached_in_step: false,
        progress: 0.0,
        path_length: 0.0,
        speed: 0.0,
        off_path: 0.0,
        episode_return: 0.0,
        completion_time: None,
        end: None,
    }
}

/// Add `name` (an array of `f(info)` per env) and its mask `_name` to `d`.
fn column<'py, T: numpy::Element>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    name: &Bound<'py, pyo3::types::PyString>,
    infos: &[StepInfo],
    mask: &Bound<'py, PyArray1<bool>>,
    f: impl Fn(&StepInfo) -> T,
) -> PyResult<()> {
    let values: Vec<T> = infos.iter().map(f).collect();
    d.set_item(name, PyArray1::from_vec(py, values))?;
    d.set_item(format!("_{}", name.to_str()?), mask)?;
    Ok(())
}

/// The `StepInfo` fields of every env as arrays (`completion_time` NaN until every target is
/// reached).
fn info_arrays<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    infos: &[StepInfo],
    mask: &Bound<'py, PyArray1<bool>>,
) -> PyResult<()> {
    column(py, d, intern!(py, "t"), infos, mask, |i| i.t)?;
    column(py, d, intern!(py, "steps"), infos, mask, |i| i.steps as i64)?;
    column(py, d, intern!(py, "reached"), infos, mask, |i| i.reached as i64)?;
    column(py, d, intern!(py, "n_targets"), infos, mask, |i| {
        i.n_targets as i64
    })?;
    column(py, d, intern!(py, "reached_in_step"), infos, mask, |i| {
        i.reached_in_step
    })?;
    column(py, d, intern!(py, "progress"), infos, mask, |i| i.progress)?;
    column(py, d, intern!(py, "path_length"), infos, mask, |i| i.path_length)?;
    column(py, d, intern!(py, "speed"), infos, mask, |i| i.speed)?;
    column(py, d, intern!(py, "off_path"), infos, mask, |i| i.off_path)?;
    column(py, d, intern!(py, "episode_return"), infos, mask, |i| {
        i.episode_return
    })?;
    column(py, d, intern!(py, "completion_time"), infos, mask, |i| {
        i.completion_time.unwrap_or(f64::NAN)
    })?;
    reasons(py, d, infos, |_| true, mask)
}

/// `end_reason` (a string array, "" where `pick` is false or the episode has not ended) and its
/// mask `_end_reason`.
fn reasons<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    infos: &[StepInfo],
    pick: impl Fn(usize) -> bool,
    mask: &Bound<'py, PyArray1<bool>>,
) -> PyResult<()> {
    let np = py.import(intern!(py, "numpy"))?;
    let out = np.call_method1(intern!(py, "full"), (infos.len(), "", "<U14"))?;
    for (i, f) in infos.iter().enumerate() {
        if let Some(r) = reason_name(f.end).filter(|_| pick(i)) {
            out.set_item(i, r)?;
        }
    }
    d.set_item(intern!(py, "end_reason"), out)?;
    d.set_item(intern!(py, "_end_reason"), mask)?;
    Ok(())
}

/// The episode summaries (as the single env's `info["summary"]`) of the envs flagged in `ended`;
/// `end_reason` is a string array ("" where none ended).
fn summary_arrays<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    finals: &[StepInfo],
    ended: &[bool],
) -> PyResult<()> {
    let mask = PyArray1::from_slice(py, ended);
    column(py, d, intern!(py, "episode_return"), finals, &mask, |i| {
        i.episode_return
    })?;
    column(py, d, intern!(py, "length"), finals, &mask, |i| i.steps as i64)?;
    column(py, d, intern!(py, "success"), finals, &mask, |i| {
        i.completion_time.is_some()
    })?;
    column(py, d, intern!(py, "t_end"), finals, &mask, |i| i.t)?;
    column(py, d, intern!(py, "path_length"), finals, &mask, |i| {
        i.path_length
    })?;
    column(py, d, intern!(py, "truncated"), finals, &mask, |i| {
        i.end == Some(flyonic::env::EndReason::TimeLimit)
    })?;
    reasons(py, d, finals, |i| ended[i], &mask)
}

/// Add this file's classes and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeVecEnv>()?;
    Ok(())
}
