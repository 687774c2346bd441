//! `flyonic_policy_*`: a trained policy (a `flyonic train` checkpoint) that maps observations to actions.

use crate::{create, deref, deref_mut, free, guard, slice, slice_mut, text, Want};
use flyonic::checkpoint::load_policy;
use flyonic::policy::streams::{stream, STREAM_EVAL};
use rand_chacha::ChaCha8Rng;
use std::ffi::{c_char, c_int};
use std::path::Path;

/// A policy and the RNG of its action noise.
pub struct Policy {
    policy: flyonic::policy::Policy,
    rng: ChaCha8Rng,
}

/// Load the checkpoint at `path` (as `flyonic eval`/`flyonic fly --controller PATH`). Stochastic
/// actions draw their noise from stream 3 of `seed`, the stream `flyonic fly --seed` uses.
///
/// # Safety
/// `path` is NULL or a NUL-terminated string; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn flyonic_policy_load(path: *const c_char, seed: u64, out: *mut *mut Policy) -> c_int {
    create(out, || {
        let path = text(path, "path")?;
        Ok(Policy {
            policy: load_policy(Path::new(path))?.policy,
            rng: stream(seed, STREAM_EVAL),
        })
    })
}

/// Free a policy (NULL: nothing).
///
/// # Safety
/// `policy` is NULL or a handle of [`flyonic_policy_load`], not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn flyonic_policy_free(policy: *mut Policy) -> c_int {
    free(policy)
}

/// Observation and action length.
///
/// # Safety
/// Every pointer is NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn flyonic_policy_sizes(
    policy: *const Policy,
    obs_dim: *mut usize,
    action_dim: *mut usize,
) -> c_int {
    guard(|| {
        let p = deref(policy, "policy")?;
        *deref_mut(obs_dim, "obs_dim")? = p.policy.obs_dim();
        *deref_mut(action_dim, "action_dim")? = p.policy.action_dim();
        Ok(())
    })
}

/// Restart the action noise at stream 3 of `seed` (as [`flyonic_policy_load`]).
///
/// # Safety
/// `policy` is NULL or a handle.
#[no_mangle]
pub unsafe extern "C" fn flyonic_policy_seed(policy: *mut Policy, seed: u64) -> c_int {
    guard(|| {
        deref_mut(policy, "policy")?.rng = stream(seed, STREAM_EVAL);
        Ok(())
    })
}

/// Actions for `n` observations (row-major, `obs_len = n × obs_dim`, every value finite), written
/// to `actions` (`actions_len = n × action_dim`): the mean action with `deterministic != 0` (as
/// `flyonic eval --deterministic`), else a sample of the policy's Gaussian, squashed as in
/// training. The lengths and the finiteness are the library's checks (`Policy::batch_lengths`,
/// `Policy::check_observations`), the ones Python's `Policy.act` makes.
///
/// # Safety
/// `policy` is NULL or a handle; the buffers NULL or valid for their lengths.
#[no_mangle]
pub unsafe extern "C" fn flyonic_policy_act(
    policy: *mut Policy,
    obs: *const f64,
    obs_len: usize,
    n: usize,
    deterministic: c_int,
    actions: *mut f64,
    actions_len: usize,
) -> c_int {
    guard(|| {
        let p = deref_mut(policy, "policy")?;
        let (obs_want, actions_want) = p.policy.batch_lengths(n)?;
        let obs = slice(obs, obs_len, "obs", Want(obs_want, "n * obs_dim"))?;
        let actions = slice_mut(
            actions,
            actions_len,
            "actions",
            Want(actions_want, "n * action_dim"),
        )?;
        p.policy.check_observations(obs)?;
        p.policy.act(obs, n, deterministic != 0, &mut p.rng, actions);
        Ok(())
    })
}
