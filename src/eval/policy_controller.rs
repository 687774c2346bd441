//! A trained policy as an [`env::Controller`](crate::env::Controller), for `flyonic fly
//! --controller POLICY`.

use crate::checkpoint::{load_policy, LoadedPolicy};
use crate::env::Controller;
use crate::policy::streams::{stream, STREAM_EVAL};
use crate::policy::Policy;
use crate::Result;
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// Acts with a trained policy on one environment: stochastic like the original (noise from
/// stream 3 of `seed`) unless `deterministic` (the mean action).
pub struct PolicyController {
    policy: Policy,
    rng: ChaCha8Rng,
    deterministic: bool,
    name: String,
}

impl PolicyController {
    /// Load `path`; also returns what the policy was trained for (its config names the env).
    pub fn load(path: &Path, seed: u64, deterministic: bool) -> Result<(Self, LoadedPolicy)> {
        let loaded = load_policy(path)?;
        let name = format!(
            "policy {} ({} step {}{})",
            path.display(),
            loaded.env_kind,
            loaded.step,
            if deterministic { ", deterministic" } else { "" }
        );
        let c = PolicyController {
            policy: loaded.policy.clone(),
            rng: stream(seed, STREAM_EVAL),
            deterministic,
            name,
        };
        Ok((c, loaded))
    }
}

impl Controller for PolicyController {
    fn act(&mut self, obs: &[f64], action: &mut [f64]) {
        self.policy.act(obs, 1, self.deterministic, &mut self.rng, action);
    }

    fn name(&self) -> String {
        self.name.clone()
    }
}
