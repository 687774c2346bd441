//! `flyonic_env_*` (one environment) and `flyonic_vec_env_*` (N environments with auto-reset).

use crate::{create, deref, deref_mut, free, guard, slice, slice_mut, text, Failure, Outcome, Want};
use flyonic::config::TrainConfig;
use flyonic::env::{
    env_rng, make_env, make_vec_env, EndReason, EnvConfig, EnvSpec, Environment, VecEnvironment,
};
use flyonic::Error;
use rand_chacha::ChaCha8Rng;
use std::ffi::{c_char, c_int};

/// Length of the array [`flyonic_env_info`] writes.
pub const FLYONIC_INFO_LEN: usize = 11;
/// The most envs of one vector env (about 1–2 GB of env state): refused before allocating.
const MAX_ENVS: usize = 1 << 20;

/// One environment and the RNG its courses are drawn from.
pub struct Env {
    env: Box<dyn Environment + Send>,
    rng: ChaCha8Rng,
    spec: EnvSpec,
}

/// N environments, what rebuilds them for a reseeding reset, and their flag buffers.
pub struct VecEnv {
    env: Box<dyn VecEnvironment + Send>,
    cfg: EnvConfig,
    threads: usize,
    spec: EnvSpec,
    dones: Vec<bool>,
    truncated: Vec<bool>,
    /// [`flyonic_vec_env_reset`] has run: stepping before it is refused, as the single env does.
    started: bool,
}

/// The env config of a TOML text: the keys of an `[env]` table (`env` names the environment), or
/// a whole run config, which gives the env `flyonic eval` flies its policy on
/// (`TrainConfig::env_table_of`: `eval.env` and the last curriculum phase's overrides over `[env]`).
fn config(config_toml: *const c_char) -> Result<EnvConfig, Failure> {
    // SAFETY: the caller passes a NUL-terminated string or NULL (the header says so).
    let text = unsafe { text(config_toml, "config_toml") }?;
    let parse = |message: String| Error::Parse {
        path: "config_toml".into(),
        message,
    };
    let table: toml::Table = toml::from_str(text).map_err(|e| parse(e.to_string()))?;
    let table = TrainConfig::env_table_of(table, "config_toml")?;
    let inner = toml::to_string(&table).map_err(|e| parse(e.to_string()))?;
    Ok(EnvConfig::from_toml_str(&inner, "config_toml")?)
}

/// The seed behind a `const uint64_t*` (NULL: none).
///
/// # Safety
/// `seed` is NULL or points to a readable `u64`.
unsafe fn seed(seed: *const u64) -> Option<u64> {
    seed.as_ref().copied()
}

/// Write the action bounds of `spec` (the effective ones, or with `declared` the original's).
///
/// # Safety
/// `low` and `high` are NULL or point to `len` writable doubles.
unsafe fn action_space(
    spec: &EnvSpec,
    declared: c_int,
    low: *mut f64,
    high: *mut f64,
    len: usize,
) -> Outcome {
    let space = if declared != 0 {
        &spec.action_space
    } else {
        &spec.effective_action_space
    };
    let want = Want(spec.action_dim(), "action_dim");
    slice_mut(low, len, "low", want)?.copy_from_slice(&space.low);
    slice_mut(high, len, "high", want)?.copy_from_slice(&space.high);
    Ok(())
}

/// Create one environment from `config_toml` (the keys of the `[env]` table; `env` names it).
/// Call [`flyonic_env_reset`] before stepping.
///
/// # Safety
/// `config_toml` is NULL or a NUL-terminated string; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn flyonic_env_create(config_toml: *const c_char, out: *mut *mut Env) -> c_int {
    create(out, || {
        let env = make_env(&config(config_toml)?)?;
        let spec = env.spec();
        Ok(Env {
            env,
            rng: env_rng(0, 0),
            spec,
        })
    })
}

/// Free an environment (NULL: nothing).
///
/// # Safety
/// `env` is NULL or a handle of [`flyonic_env_create`], not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn flyonic_env_free(env: *mut Env) -> c_int {
    free(env)
}

/// Observation and action length.
///
/// # Safety
/// Every pointer is NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn flyonic_env_sizes(
    env: *const Env,
    obs_dim: *mut usize,
    action_dim: *mut usize,
) -> c_int {
    guard(|| {
        let env = deref(env, "env")?;
        *deref_mut(obs_dim, "obs_dim")? = env.spec.obs_dim();
        *deref_mut(action_dim, "action_dim")? = env.spec.action_dim();
        Ok(())
    })
}

/// Action bounds: with `declared == 0` the range that has an effect (3D `[0, 65535/22000]`, 2D
/// `[0.1, 1.2]`), else the original's declared space (3D `[0, 1]`, 2D `[0, 2]`).
///
/// # Safety
/// `env` is NULL or a handle; `low`/`high` NULL or `len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn flyonic_env_action_space(
    env: *const Env,
    declared: c_int,
    low: *mut f64,
    high: *mut f64,
    len: usize,
) -> c_int {
    guard(|| action_space(&deref(env, "env")?.spec, declared, low, high, len))
}

/// Start an episode and write its first observation. With `seed` (not NULL) the course RNG
/// restarts at `env_rng(*seed, 0)` first, as `flyonic fly --seed` does; with NULL the next course
/// of the current stream is drawn (the first one of seed 0 for a new env).
///
/// # Safety
/// `env` is NULL or a handle; `seed` NULL or readable; `obs` NULL or `obs_len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn flyonic_env_reset(
    env: *mut Env,
    seed: *const u64,
    obs: *mut f64,
    obs_len: usize,
) -> c_int {
    guard(|| {
        let e = deref_mut(env, "env")?;
        let obs = slice_mut(obs, obs_len, "obs", Want(e.spec.obs_dim(), "obs_dim"))?;
        if let Some(s) = self::seed(seed) {
            e.rng = env_rng(s, 0);
        }
        obs.copy_from_slice(e.env.reset(&mut e.rng)?);
        Ok(())
    })
}

/// One step with a raw policy output (finite; the env clamps it to the effective range). Writes
/// the observation, the reward and the two flags (1 or 0). Stepping before the first reset or
/// after the episode ended is an error ([`crate::FLYONIC_ERR_OTHER`]).
///
/// # Safety
/// `env` is NULL or a handle; every buffer NULL or valid for its length (one value for the
/// reward and the flags).
#[no_mangle]
pub unsafe extern "C" fn flyonic_env_step(
    env: *mut Env,
    action: *const f64,
    action_len: usize,
    obs: *mut f64,
    obs_len: usize,
    reward: *mut f64,
    terminated: *mut u8,
    truncated: *mut u8,
) -> c_int {
    guard(|| {
        let e = deref_mut(env, "env")?;
        let action = slice(
            action,
            action_len,
            "action",
            Want(e.spec.action_dim(), "action_dim"),
        )?;
        let obs = slice_mut(obs, obs_len, "obs", Want(e.spec.obs_dim(), "obs_dim"))?;
        let (reward, terminated, truncated) = (
            deref_mut(reward, "reward")?,
            deref_mut(terminated, "terminated")?,
            deref_mut(truncated, "truncated")?,
        );
        let s = e.env.step(action)?;
        obs.copy_from_slice(s.obs);
        *reward = s.reward;
        *terminated = u8::from(s.terminated);
        *truncated = u8::from(s.truncated);
        Ok(())
    })
}

/// The code of an end reason in [`flyonic_env_info`] (`FLYONIC_END_*` in the header).
fn end_code(r: Option<EndReason>) -> f64 {
    match r {
        None => -1.0,
        Some(EndReason::BodyRate) => 0.0,
        Some(EndReason::Speed) => 1.0,
        Some(EndReason::Crashed) => 2.0,
        Some(EndReason::TimeLimit) => 3.0,
        Some(EndReason::OffPath) => 4.0,
        Some(EndReason::Success) => 5.0,
        Some(EndReason::InvalidAction) => 6.0,
        Some(EndReason::NonFinite) => 7.0,
    }
}

/// The episode's `info` as [`FLYONIC_INFO_LEN`] doubles, indexed by `FLYONIC_INFO_*`: t, steps,
/// targets reached (start point included), N, progress, path length, speed, distance to the path,
/// return so far, completion time (NaN until every target is reached), end reason (-1 while running).
///
/// # Safety
/// `env` is NULL or a handle; `info` NULL or `len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn flyonic_env_info(env: *const Env, info: *mut f64, len: usize) -> c_int {
    guard(|| {
        let e = deref(env, "env")?;
        let out = slice_mut(info, len, "info", Want(FLYONIC_INFO_LEN, "FLYONIC_INFO_LEN"))?;
        let i = e.env.info();
        out.copy_from_slice(&[
            i.t,
            i.steps as f64,
            i.reached as f64,
            i.n_targets as f64,
            i.progress,
            i.path_length,
            i.speed,
            i.off_path,
            i.episode_return,
            i.completion_time.unwrap_or(f64::NAN),
            end_code(i.end),
        ]);
        Ok(())
    })
}

/// Create `num_envs` environments (1 ..= 2^20) of `config_toml`, stepped on up to `threads`
/// threads (at most one per 64 envs; the results do not depend on it). More envs than this
/// process can hold is [`crate::FLYONIC_ERR_MEMORY`]. Env i draws its courses
/// from `env_rng(seed, i)`, seed 0 until [`flyonic_vec_env_reset`] is given one.
///
/// # Safety
/// `config_toml` is NULL or a NUL-terminated string; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn flyonic_vec_env_create(
    config_toml: *const c_char,
    num_envs: usize,
    threads: usize,
    out: *mut *mut VecEnv,
) -> c_int {
    create(out, || {
        if num_envs == 0 || num_envs > MAX_ENVS {
            return Err(Error::invalid("num_envs", num_envs, format!("must be in 1..={MAX_ENVS}")).into());
        }
        if threads == 0 {
            return Err(Error::invalid("threads", 0, "must be >= 1").into());
        }
        let cfg = config(config_toml)?;
        let spec = make_env(&cfg)?.spec();
        Ok(VecEnv {
            env: make_vec_env(&cfg, num_envs, 0, threads)?,
            cfg,
            threads,
            spec,
            dones: flyonic::error::try_vec(num_envs, false, "num_envs", num_envs)?,
            truncated: flyonic::error::try_vec(num_envs, false, "num_envs", num_envs)?,
            started: false,
        })
    })
}

/// Free a vector environment (NULL: nothing).
///
/// # Safety
/// `env` is NULL or a handle of [`flyonic_vec_env_create`], not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn flyonic_vec_env_free(env: *mut VecEnv) -> c_int {
    free(env)
}

/// Number of envs, observation and action length.
///
/// # Safety
/// Every pointer is NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn flyonic_vec_env_sizes(
    env: *const VecEnv,
    num_envs: *mut usize,
    obs_dim: *mut usize,
    action_dim: *mut usize,
) -> c_int {
    guard(|| {
        let v = deref(env, "env")?;
        *deref_mut(num_envs, "num_envs")? = v.dones.len();
        *deref_mut(obs_dim, "obs_dim")? = v.spec.obs_dim();
        *deref_mut(action_dim, "action_dim")? = v.spec.action_dim();
        Ok(())
    })
}

/// Action bounds of one env (as [`flyonic_env_action_space`]).
///
/// # Safety
/// `env` is NULL or a handle; `low`/`high` NULL or `len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn flyonic_vec_env_action_space(
    env: *const VecEnv,
    declared: c_int,
    low: *mut f64,
    high: *mut f64,
    len: usize,
) -> c_int {
    guard(|| action_space(&deref(env, "env")?.spec, declared, low, high, len))
}

/// Reset every env and write the `num_envs × obs_dim` observations (row-major). With `seed` (not
/// NULL) env i restarts at `env_rng(*seed, i)` first; with NULL each env draws its stream's next course.
///
/// # Safety
/// `env` is NULL or a handle; `seed` NULL or readable; `obs` NULL or `obs_len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn flyonic_vec_env_reset(
    env: *mut VecEnv,
    seed: *const u64,
    obs: *mut f64,
    obs_len: usize,
) -> c_int {
    guard(|| {
        let v = deref_mut(env, "env")?;
        let n = v.dones.len();
        let obs = slice_mut(
            obs,
            obs_len,
            "obs",
            Want(n * v.spec.obs_dim(), "num_envs * obs_dim"),
        )?;
        if let Some(s) = self::seed(seed) {
            v.env = make_vec_env(&v.cfg, n, s, v.threads)?;
        }
        v.env.reset_all(obs);
        v.started = true;
        Ok(())
    })
}

/// Step every env (`actions`: `num_envs × action_dim`, row-major) and write observations, rewards
/// and flags (`num_envs` each, 1 or 0). An env whose episode ends is reset in the same step: its
/// row of `obs` is the first observation of its next episode. A non-finite action ends that env's
/// episode (end reason `invalid_action`) instead of being an error. Stepping before the first
/// [`flyonic_vec_env_reset`] is [`FLYONIC_ERR_OTHER`](crate::FLYONIC_ERR_OTHER), as for one env.
///
/// # Safety
/// `env` is NULL or a handle; every buffer NULL or valid for its length (`num_envs` for
/// `rewards`, `terminated` and `truncated`).
#[no_mangle]
pub unsafe extern "C" fn flyonic_vec_env_step(
    env: *mut VecEnv,
    actions: *const f64,
    actions_len: usize,
    obs: *mut f64,
    obs_len: usize,
    rewards: *mut f64,
    terminated: *mut u8,
    truncated: *mut u8,
    num_envs: usize,
) -> c_int {
    guard(|| {
        let v = deref_mut(env, "env")?;
        let n = v.dones.len();
        let (od, ad) = (v.spec.obs_dim(), v.spec.action_dim());
        let actions = slice(
            actions,
            actions_len,
            "actions",
            Want(n * ad, "num_envs * action_dim"),
        )?;
        let obs = slice_mut(obs, obs_len, "obs", Want(n * od, "num_envs * obs_dim"))?;
        let each = Want(n, "num_envs of the vector env");
        let rewards = slice_mut(rewards, num_envs, "rewards", each)?;
        let terminated = slice_mut(terminated, num_envs, "terminated", each)?;
        let truncated = slice_mut(truncated, num_envs, "truncated", each)?;
        if !v.started {
            return Err(flyonic::env::waypoint_env::not_reset_error().into());
        }
        v.env.step(actions, obs, rewards, &mut v.dones, &mut v.truncated);
        for i in 0..n {
            terminated[i] = u8::from(v.dones[i] && !v.truncated[i]);
            truncated[i] = u8::from(v.truncated[i]);
        }
        Ok(())
    })
}
