//! Acting: from a batch of observations to the actions sent to the environments.
//!
//! `x = normalise(obs)` (identity unless observation normalisation is on) → actor forward →
//! `(μ, logσ)` → `u = μ + σ ⊙ z`, `z ~ N(0, I)` (or `u = μ` when deterministic) → `a = squash(u)`.
//! The log-probability stored for PPO is that of the unsquashed `u`; for a squash that is a
//! bijection (tanh) the Jacobian term is the same for the old and the new policy and cancels in
//! the PPO ratio, and for clipping the env-side clip is outside the policy (CleanRL's choice).
//! Random draws go env by env, action dimension fastest (Julia's column-major `na × N` order).

use crate::policy::actor_critic::ActorCritic;
use crate::policy::gaussian::{log_prob, standard_normals};
use crate::policy::mlp::MlpWorkspace;
use crate::policy::obs_norm::RunningMeanStd;
use crate::{Error, Result};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// What happens between the Gaussian sample `u` and the env action `a`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum ActionSquash {
    /// `a = u` (faithful: the original sends raw samples).
    None,
    /// `a = clamp(u, low, high)` per dimension.
    Clip {
        /// Lower bounds.
        low: Vec<f64>,
        /// Upper bounds.
        high: Vec<f64>,
    },
    /// `a = low + (tanh(u) + 1)/2 · (high − low)` per dimension.
    Tanh {
        /// Lower bounds.
        low: Vec<f64>,
        /// Upper bounds.
        high: Vec<f64>,
    },
}

impl ActionSquash {
    /// Check the bounds against the action length.
    pub fn validate(&self, action_dim: usize) -> Result<()> {
        match self {
            ActionSquash::None => Ok(()),
            ActionSquash::Clip { low, high } | ActionSquash::Tanh { low, high } => {
                if low.len() != action_dim || high.len() != action_dim {
                    return Err(Error::invalid(
                        "policy.action_low/action_high",
                        format!("{} / {} values", low.len(), high.len()),
                        format!("need exactly {action_dim} each (the env's action length)"),
                    ));
                }
                for (d, (l, h)) in low.iter().zip(high).enumerate() {
                    if !(l.is_finite() && h.is_finite() && l < h) {
                        return Err(Error::invalid(
                            format!("policy.action_low/action_high[{d}]"),
                            format!("[{l}, {h}]"),
                            "need finite low < high",
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    /// Map `n` rows of samples `u` to env actions.
    pub fn apply(&self, u: &[f32], action_dim: usize, out: &mut [f64]) {
        match self {
            ActionSquash::None => out.iter_mut().zip(u).for_each(|(a, &u)| *a = u as f64),
            ActionSquash::Clip { low, high } => {
                for (i, (a, &u)) in out.iter_mut().zip(u).enumerate() {
                    let d = i % action_dim;
                    *a = (u as f64).clamp(low[d], high[d]);
                }
            }
            ActionSquash::Tanh { low, high } => {
                for (i, (a, &u)) in out.iter_mut().zip(u).enumerate() {
                    let d = i % action_dim;
                    *a = low[d] + ((u as f64).tanh() + 1.0) * 0.5 * (high[d] - low[d]);
                }
            }
        }
    }
}

/// Preallocated buffers for acting on up to `max_batch` envs at once.
#[derive(Clone, Debug)]
pub struct Acting {
    ws: MlpWorkspace<f32>,
    x: Vec<f32>,
    raw: Vec<f32>,
    logp: Vec<f32>,
    normals: Vec<f64>,
    obs_dim: usize,
    action_dim: usize,
}

impl Acting {
    /// Buffers for `net` and batches of up to `max_batch` rows.
    pub fn new(net: &ActorCritic<f32>, max_batch: usize) -> Self {
        let (od, na) = (net.obs_dim(), net.action_dim());
        Acting {
            ws: MlpWorkspace::new(net.actor(), max_batch),
            x: vec![0.0; max_batch * od],
            raw: vec![0.0; max_batch * na],
            logp: vec![0.0; max_batch],
            normals: vec![0.0; max_batch * na],
            obs_dim: od,
            action_dim: na,
        }
    }

    /// Act on `n` observations (row-major in `obs`); write `n × action_dim` env actions.
    /// Stochastic unless `deterministic` (then `u = μ` and no random number is drawn).
    #[allow(clippy::too_many_arguments)]
    pub fn act<R: Rng + ?Sized>(
        &mut self,
        net: &ActorCritic<f32>,
        obs_norm: Option<&RunningMeanStd>,
        squash: &ActionSquash,
        obs: &[f64],
        n: usize,
        deterministic: bool,
        rng: &mut R,
        env_actions: &mut [f64],
    ) {
        if n > self.ws.max_batch() {
            *self = Acting::new(net, n);
        }
        let (od, na) = (self.obs_dim, self.action_dim);
        match obs_norm {
            Some(s) => s.normalize(&obs[..n * od], n, &mut self.x),
            None => self.x[..n * od]
                .iter_mut()
                .zip(obs)
                .for_each(|(x, &o)| *x = o as f32),
        }
        net.actor().forward(&net.params, &self.x, n, &mut self.ws);
        let out = self.ws.output(n);
        if !deterministic {
            standard_normals(rng, &mut self.normals[..n * na]);
        }
        for i in 0..n {
            let (mu, ls) = net.dist_row(out, i);
            let u = &mut self.raw[i * na..(i + 1) * na];
            for d in 0..na {
                u[d] = if deterministic {
                    mu[d]
                } else {
                    mu[d] + ls[d].exp() * self.normals[i * na + d] as f32
                };
            }
            self.logp[i] = log_prob(mu, ls, u);
        }
        squash.apply(&self.raw[..n * na], na, &mut env_actions[..n * na]);
    }

    /// The network inputs of the last call (normalised observations), `n × obs_dim`.
    pub fn net_inputs(&self, n: usize) -> &[f32] {
        &self.x[..n * self.obs_dim]
    }

    /// The unsquashed samples `u` of the last call, `n × action_dim`.
    pub fn raw_actions(&self, n: usize) -> &[f32] {
        &self.raw[..n * self.action_dim]
    }

    /// `log π(u)` of the last call.
    pub fn log_probs(&self, n: usize) -> &[f32] {
        &self.logp[..n]
    }
}

/// Rows of one forward pass of [`Policy::act`]: a larger batch goes through in pieces of this many
/// rows (the last piece up to twice as many), so that the buffers stay a few MB whatever the batch
/// (a caller's million observations need no GB of workspace). Even, because the noise is drawn in
/// pairs, and far above the 16 rows of the small-batch kernel: every row's action is the same bits
/// as in one pass over the whole batch.
pub const ACT_CHUNK: usize = 1024;

/// A trained policy ready to fly: networks, observation statistics, squash and buffers.
#[derive(Clone, Debug)]
pub struct Policy {
    /// The networks (only the actor is used to act).
    pub net: ActorCritic<f32>,
    /// Frozen observation statistics, if the policy was trained with normalisation.
    pub obs_norm: Option<RunningMeanStd>,
    /// Sample → env action map.
    pub squash: ActionSquash,
    acting: Acting,
}

impl Policy {
    /// Wrap networks for acting.
    pub fn new(net: ActorCritic<f32>, obs_norm: Option<RunningMeanStd>, squash: ActionSquash) -> Self {
        let acting = Acting::new(&net, 8);
        Policy {
            net,
            obs_norm,
            squash,
            acting,
        }
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.net.obs_dim()
    }

    /// Action length.
    pub fn action_dim(&self) -> usize {
        self.net.action_dim()
    }

    /// Actions for `n` observations (row-major); `deterministic` uses the mean `μ`, otherwise
    /// the Gaussian is sampled with `rng` (the original evaluates stochastically). Batches of
    /// more than `2 · ACT_CHUNK` rows go through in pieces of [`ACT_CHUNK`] rows.
    pub fn act<R: Rng + ?Sized>(
        &mut self,
        obs: &[f64],
        n: usize,
        deterministic: bool,
        rng: &mut R,
        actions: &mut [f64],
    ) {
        let (od, na) = (self.obs_dim(), self.action_dim());
        let mut start = 0;
        while start < n {
            let rows = if n - start > 2 * ACT_CHUNK {
                ACT_CHUNK
            } else {
                n - start
            };
            self.acting.act(
                &self.net,
                self.obs_norm.as_ref(),
                &self.squash,
                &obs[start * od..(start + rows) * od],
                rows,
                deterministic,
                rng,
                &mut actions[start * na..(start + rows) * na],
            );
            start += rows;
        }
    }

    /// The lengths of the observation and action buffers of `n` rows for [`Policy::act`],
    /// `n × obs_dim` and `n × action_dim`; `n = 0` and lengths no buffer can have (past
    /// `isize::MAX` bytes) are errors naming `n`.
    pub fn batch_lengths(&self, n: usize) -> Result<(usize, usize)> {
        let (od, na) = (self.obs_dim(), self.action_dim());
        if n == 0 {
            return Err(Error::invalid(
                "n",
                0,
                "must be >= 1 (the number of observations)",
            ));
        }
        let max = isize::MAX as usize / std::mem::size_of::<f64>();
        match (n.checked_mul(od), n.checked_mul(na)) {
            (Some(o), Some(a)) if o <= max && a <= max => Ok((o, a)),
            _ => Err(Error::invalid(
                "n",
                n,
                format!("n × obs_dim ({od}) and n × action_dim ({na}) must be buffer lengths (at most {max} doubles)"),
            )),
        }
    }

    /// Check the observations of [`Policy::act`]: every entry finite (a NaN would give NaN
    /// actions); the error names the first other one, `observations[row, col]`.
    pub fn check_observations(&self, obs: &[f64]) -> Result<()> {
        crate::error::ensure_all_finite("observations", obs, self.obs_dim())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::{Activation, ActorCriticSpec, LogStdMode};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn squashes() {
        let c = ActionSquash::Clip {
            low: vec![0.0, -1.0],
            high: vec![1.0, 1.0],
        };
        let mut a = [0.0; 4];
        c.apply(&[2.0, -3.0, 0.5, 0.25], 2, &mut a);
        assert_eq!(a, [1.0, -1.0, 0.5, 0.25]);
        let t = ActionSquash::Tanh {
            low: vec![0.0],
            high: vec![3.0],
        };
        t.apply(&[0.0, 100.0], 1, &mut a[..2]);
        assert_eq!(&a[..2], &[1.5, 3.0]);
        assert!(ActionSquash::Clip {
            low: vec![0.0],
            high: vec![0.0]
        }
        .validate(1)
        .is_err());
        assert!(c.validate(3).unwrap_err().to_string().contains("need exactly 3"));
    }

    #[test]
    fn deterministic_acting_returns_the_mean_and_its_log_prob() {
        let spec = ActorCriticSpec {
            obs_dim: 3,
            action_dim: 2,
            hidden: vec![8],
            activation: Activation::Tanh,
            log_std: LogStdMode::StateDependent,
            log_std_init: 0.0,
            critic_extra: 0,
        };
        let net = ActorCritic::<f32>::new(&spec, &mut ChaCha8Rng::seed_from_u64(5)).unwrap();
        let mut p = Policy::new(net.clone(), None, ActionSquash::None);
        let obs = [0.1, -0.2, 0.3, 1.0, 0.5, -0.5];
        let mut a = [0.0; 4];
        p.act(&obs, 2, true, &mut ChaCha8Rng::seed_from_u64(0), &mut a);
        // Compare with a direct forward pass: u = μ, log π(μ) = −Σ logσ − n_a ½ ln 2π.
        let mut ws = MlpWorkspace::new(net.actor(), 2);
        let x: Vec<f32> = obs.iter().map(|&o| o as f32).collect();
        net.actor().forward(&net.params, &x, 2, &mut ws);
        for i in 0..2 {
            let (mu, ls) = net.dist_row(ws.output(2), i);
            assert_eq!(a[2 * i] as f32, mu[0]);
            assert_eq!(a[2 * i + 1] as f32, mu[1]);
            let expected = -(ls[0] + ls[1]) as f64 - 2.0 * crate::policy::gaussian::HALF_LN_2PI;
            assert!((p.acting.log_probs(2)[i] as f64 - expected).abs() < 1e-5);
        }
        // Stochastic acting with the same seed is repeatable and differs from the mean.
        let (mut b, mut c) = ([0.0; 4], [0.0; 4]);
        p.act(&obs, 2, false, &mut ChaCha8Rng::seed_from_u64(9), &mut b);
        p.act(&obs, 2, false, &mut ChaCha8Rng::seed_from_u64(9), &mut c);
        assert_eq!(b, c);
        assert_ne!(a, b);
    }

    /// A policy of the shipped size (21 → 256 → 256 → 4, state-dependent log σ, tanh squash).
    fn shipped_size_policy() -> Policy {
        let spec = ActorCriticSpec {
            obs_dim: 21,
            action_dim: 3,
            hidden: vec![256, 256],
            activation: Activation::Tanh,
            log_std: LogStdMode::StateDependent,
            log_std_init: 0.0,
            critic_extra: 0,
        };
        let net = ActorCritic::<f32>::new(&spec, &mut ChaCha8Rng::seed_from_u64(2)).unwrap();
        let squash = ActionSquash::Tanh {
            low: vec![0.0, -1.0, 0.5],
            high: vec![1.0, 1.0, 2.0],
        };
        Policy::new(net, None, squash)
    }

    #[test]
    fn a_large_batch_acts_in_pieces_with_the_bits_of_one_pass() {
        let mut p = shipped_size_policy();
        // Odd action count (3) and a batch that leaves a short remainder: the pieces must keep
        // the noise pairs and the GEMM path of one pass over every row.
        let n = 5 * ACT_CHUNK + 7;
        let obs: Vec<f64> = (0..n * 21).map(|i| ((i as f64) * 0.013).sin()).collect();
        for deterministic in [true, false] {
            let mut pieces = vec![0.0; n * 3];
            p.act(
                &obs,
                n,
                deterministic,
                &mut ChaCha8Rng::seed_from_u64(4),
                &mut pieces,
            );
            let mut whole = vec![0.0; n * 3];
            let mut one_pass = Acting::new(&p.net, n);
            one_pass.act(
                &p.net,
                None,
                &p.squash,
                &obs,
                n,
                deterministic,
                &mut ChaCha8Rng::seed_from_u64(4),
                &mut whole,
            );
            assert!(pieces.iter().zip(&whole).all(|(a, b)| a.to_bits() == b.to_bits()));
        }
        // The buffers stay bounded by the piece size.
        assert!(p.acting.ws.max_batch() <= 2 * ACT_CHUNK);
    }

    #[test]
    fn batch_lengths_and_observations_are_checked() {
        let p = shipped_size_policy();
        assert_eq!(p.batch_lengths(5).unwrap(), (105, 15));
        for n in [0, usize::MAX, usize::MAX / 21 + 1, isize::MAX as usize / 8] {
            let e = p.batch_lengths(n).unwrap_err().to_string();
            assert!(e.starts_with(&format!("invalid n = {n}")), "{e}");
        }
        let mut obs = vec![0.0; 42];
        p.check_observations(&obs).unwrap();
        obs[21 + 4] = f64::NAN;
        let e = p.check_observations(&obs).unwrap_err().to_string();
        assert_eq!(e, "invalid observations[1, 4] = NaN: must be finite");
    }
}
