//! The memory a training config asks for (`train.max_memory_gib`), estimated from its sizes before
//! anything is allocated, and the check that refuses a config over the limit naming the part that
//! dominates.

use crate::config::TrainConfig;
use crate::policy::LogStdMode;
use crate::{Error, Result};

/// Bytes in a GiB.
const GIB: f64 = (1u64 << 30) as f64;

/// Default of `train.max_memory_gib`.
pub const DEFAULT_MAX_MEMORY_GIB: f64 = 8.0;

/// The memory a config asks for, estimated from its sizes before anything is allocated (bytes).
/// The environments themselves are not counted (they are small next to these).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemoryEstimate {
    /// Network parameters (actor and critic).
    pub params: u64,
    /// The parameter-sized f32 vectors: weights, ADAM's `m` and `v`, one gradient per
    /// `ppo.grad_shards` shard, the evaluation's copy of the policy and a checkpoint's
    /// serialised weights and moments, `(7 + grad_shards)·4·params`.
    pub network_bytes: f64,
    /// The rollout, with `S₁ = (T + 1)·N` slots and `S = T·N` transitions: network inputs,
    /// actions and log-probs (f32) and values (f64) per slot, rewards, advantages, returns (f64),
    /// the done flag and the shuffle index (u32) per transition:
    /// `S₁·(4·(obs + c + act + 1) + 8) + 29·S`, with `c = obs + 3m + 1` the row of a privileged
    /// critic (`policy.critic_course = m`), else 0.
    pub rollout_bytes: f64,
    /// Activations and their gradients (f32) of both networks for one minibatch (the shards
    /// together) and for acting on `N` envs, with the minibatch's copied inputs:
    /// `(B + N)·4·(2·(H + head) + 2·(H + 1) + obs + c + act + 4)`, `H` the summed hidden widths,
    /// `head` the actor's output width, `c` as above.
    pub workspace_bytes: f64,
}

impl MemoryEstimate {
    /// All parts together, in GiB.
    pub fn total_gib(&self) -> f64 {
        (self.network_bytes + self.rollout_bytes + self.workspace_bytes) / GIB
    }
}

impl TrainConfig {
    /// The memory this config needs with an environment of these sizes (see [`MemoryEstimate`]).
    pub fn memory_estimate(&self, obs_dim: usize, action_dim: usize) -> MemoryEstimate {
        let spec = self.network_spec(obs_dim, action_dim);
        // An overflowing count is larger than any limit: refused by check_memory.
        let params = spec.param_count().unwrap_or(u64::MAX);
        let o = &self.ppo;
        let (od, na) = (obs_dim as f64, action_dim as f64);
        let (n, t) = (o.num_envs as f64, o.rollout_steps as f64);
        let head = match self.policy.log_std {
            LogStdMode::StateDependent => 2.0 * na,
            LogStdMode::StateIndependent => na,
        };
        let h = self.policy.hidden.iter().map(|&w| w as f64).sum::<f64>();
        let minibatch = (t * n / o.minibatches as f64).ceil();
        // A privileged critic's input rows (observation and course values), stored per slot and
        // copied per minibatch row; none without one.
        let cd = match self.critic_extra() {
            0 => 0.0,
            e => od + e as f64,
        };
        MemoryEstimate {
            params,
            network_bytes: (7.0 + o.grad_shards as f64) * 4.0 * params as f64,
            rollout_bytes: (t + 1.0) * n * (4.0 * (od + cd + na + 1.0) + 8.0) + 29.0 * t * n,
            workspace_bytes: (minibatch + n)
                * 4.0
                * (2.0 * (h + head) + 2.0 * (h + 1.0) + od + cd + na + 4.0),
        }
    }

    /// Refuse the config when its [`MemoryEstimate`] exceeds `train.max_memory_gib`; the error
    /// names the part that dominates and its fields. `sizes_known = false` marks the estimate as
    /// a lower bound (before the environment is built).
    pub(crate) fn check_memory(&self, obs_dim: usize, action_dim: usize, sizes_known: bool) -> Result<()> {
        let m = self.memory_estimate(obs_dim, action_dim);
        let limit = self.train.max_memory_gib;
        if m.total_gib() <= limit {
            return Ok(());
        }
        let o = &self.ppo;
        let (field, value) = if m.network_bytes >= m.rollout_bytes.max(m.workspace_bytes) {
            ("policy.hidden", format!("{:?}", self.policy.hidden))
        } else if m.rollout_bytes >= m.workspace_bytes {
            (
                "ppo.num_envs × ppo.rollout_steps",
                format!("{} × {}", o.num_envs, o.rollout_steps),
            )
        } else {
            (
                "ppo.num_envs × ppo.rollout_steps / ppo.minibatches",
                format!("{} × {} / {}", o.num_envs, o.rollout_steps, o.minibatches),
            )
        };
        Err(Error::invalid(
            field,
            value,
            format!(
                "the run would need {}{:.1} GiB (networks {:.2} GiB for {} parameters, rollout {:.2} GiB, \
                 minibatch buffers {:.2} GiB), above train.max_memory_gib = {limit} GiB: choose smaller \
                 sizes, or raise train.max_memory_gib if the machine has the memory",
                if sizes_known { "about " } else { "at least " },
                m.total_gib(),
                m.network_bytes / GIB,
                m.params,
                m.rollout_bytes / GIB,
                m.workspace_bytes / GIB,
            ),
        ))
    }
}
