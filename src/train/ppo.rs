//! The PPO update (docs/training.md; RLZoo 0.5.12 `_update!`), in the order it runs.
//!
//! 1. `V(s)` for all `T + 1` slots with the current critic; GAE and returns (no advantage
//!    normalisation unless asked).
//! 2. For each of `epochs` passes: shuffle `0..T·N` with the trainer's shuffle RNG and cut it
//!    into `minibatches` equal minibatches (validation refuses a `minibatches` that does not
//!    divide `T·N`, so no row is left out).
//! 3. For each minibatch of `B` rows, with `r = exp(log π(u|s) − log π_old(u|s))`:
//!    ```text
//!    L_actor  = −mean( min(r·A, clamp(r, 1 − ε, 1 + ε)·A) )
//!    L_critic = mean( (R − V(s))² )                       [or the clipped-value variant]
//!    H        = mean( RLZoo term (n_a(ln 2π + 1) + Σ logσ)/2 )   [or the exact entropy]
//!    L        = w_a·L_actor + w_c·L_critic − w_e·H
//!    ```
//!    one backward pass, global-norm clipping of the whole gradient to `max_grad_norm`, one ADAM
//!    step on all parameters. With `[imitation]` the gradient of its behaviour-cloning term
//!    ([`crate::train::imitation`]) is added to the summed minibatch gradient before the clipping.
//!
//! Derivatives used by [`loss_and_grad`]: for the unclipped branch (`r·A ≤ clamp(r)·A`, which
//! includes every `r` inside the clip range) `∂L_actor/∂log π = −A·r/B`, otherwise 0;
//! `∂L_critic/∂V = 2(V − R)/B`; `∂H_rlzoo/∂logσ_d = 1/(2B)` (exact: `1/B`); and through the
//! Gaussian `∂log π/∂μ_d = z_d/σ_d`, `∂log π/∂logσ_d = z_d² − 1`.
//!
//! Diagnostics (CleanRL's): approx KL `mean((r − 1) − ln r)`, clip fraction `mean(|r − 1| > ε)`,
//! exact entropy, explained variance `1 − Var(R − V)/Var(R)` of the rollout before the update,
//! and the gradient norm before clipping.
//!
//! Parallelism: a minibatch is split into `grad_shards` equal row ranges whose gradients are
//! computed independently (on up to `threads` threads) and then summed in shard order, so the
//! result is bit-identical for any thread count.

use crate::config::{EntropyFormula, TrainConfig};
use crate::policy::gaussian::HALF_LN_2PI;
use crate::policy::{clip_global_norm, ActorCritic, Adam, MlpWorkspace, Real};
use crate::train::imitation::Demonstration;
use crate::train::rollout_buffer::RolloutBuffer;
use crate::{Error, Result};
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Loss hyper-parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LossParams {
    /// Clip ε.
    pub clip_range: f64,
    /// `w_a`.
    pub actor_weight: f64,
    /// `w_c`.
    pub critic_weight: f64,
    /// `w_e`.
    pub entropy_weight: f64,
    /// Which entropy enters the loss.
    pub entropy: EntropyFormula,
    /// Clipped value loss `max((V − R)², (V_old + clamp(V − V_old, ±c) − R)²)` when set.
    pub value_clip: Option<f64>,
}

impl LossParams {
    /// From the config.
    pub fn from_config(cfg: &TrainConfig) -> Self {
        let p = &cfg.ppo;
        LossParams {
            clip_range: p.clip_range,
            actor_weight: p.actor_weight,
            critic_weight: p.critic_weight,
            entropy_weight: p.entropy_weight,
            entropy: p.entropy,
            value_clip: p.value_clip,
        }
    }
}

/// Rows of a minibatch (or one shard of it), each field row-major and contiguous.
#[derive(Clone, Copy, Debug)]
pub struct Batch<'a, T> {
    /// Network inputs `len × obs_dim`.
    pub obs: &'a [T],
    /// The critic's inputs `len × (obs_dim + critic_extra)`: `obs` itself when the critic sees
    /// only the observation (`critic_extra = 0`).
    pub critic_obs: &'a [T],
    /// Unsquashed actions `len × action_dim`.
    pub actions: &'a [T],
    /// `log π_old`.
    pub old_log_probs: &'a [T],
    /// Advantages (already normalised if asked).
    pub advantages: &'a [T],
    /// Returns `R`.
    pub returns: &'a [T],
    /// `V_old` (used by value clipping).
    pub old_values: &'a [T],
    /// Rows.
    pub len: usize,
}

/// Loss terms summed over rows, each already divided by the minibatch size (so shard sums add up
/// to minibatch means).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LossSums {
    /// Total loss `L`.
    pub loss: f64,
    /// `L_actor`.
    pub policy_loss: f64,
    /// `L_critic` (unweighted).
    pub value_loss: f64,
    /// Exact entropy.
    pub entropy: f64,
    /// Approximate KL `(r − 1) − ln r`.
    pub approx_kl: f64,
    /// Fraction of rows with `|r − 1| > ε`.
    pub clip_frac: f64,
}

impl std::ops::AddAssign for LossSums {
    fn add_assign(&mut self, o: LossSums) {
        self.loss += o.loss;
        self.policy_loss += o.policy_loss;
        self.value_loss += o.value_loss;
        self.entropy += o.entropy;
        self.approx_kl += o.approx_kl;
        self.clip_frac += o.clip_frac;
    }
}

/// Activations and gradients for [`loss_and_grad`] on up to `max_rows` rows.
#[derive(Clone, Debug)]
pub struct LossWorkspace<T> {
    actor: MlpWorkspace<T>,
    critic: MlpWorkspace<T>,
}

impl<T: Real> LossWorkspace<T> {
    /// Buffers for `net` and up to `max_rows` rows.
    pub fn new(net: &ActorCritic<T>, max_rows: usize) -> Self {
        LossWorkspace {
            actor: MlpWorkspace::new(net.actor(), max_rows),
            critic: MlpWorkspace::new(net.critic(), max_rows),
        }
    }
}

/// The PPO loss of `batch` (its share of a minibatch of `norm` rows) and its gradient, **added**
/// into `grads` (same layout as `net.params`). See the module docs for the formulas.
pub fn loss_and_grad<T: Real>(
    net: &ActorCritic<T>,
    batch: &Batch<T>,
    norm: usize,
    hp: &LossParams,
    ws: &mut LossWorkspace<T>,
    grads: &mut [T],
) -> LossSums {
    let (n, na) = (batch.len, net.action_dim());
    let inv_b = 1.0 / norm as f64;
    let eps = hp.clip_range;
    let ent_grad = match hp.entropy {
        EntropyFormula::Rlzoo => 0.5,
        EntropyFormula::Exact => 1.0,
    };
    let mut s = LossSums::default();

    // Actor.
    net.actor().forward(&net.params, batch.obs, n, &mut ws.actor);
    let log_std_off = net.log_std_offset();
    {
        let (out, dout) = ws.actor.output_and_grad_mut(n);
        let width = out.len() / n.max(1);
        for i in 0..n {
            let (mu, ls) = net.dist_row(out, i);
            let a = &batch.actions[i * na..(i + 1) * na];
            let mut logp = 0.0;
            let mut sum_ls = 0.0;
            for d in 0..na {
                let z = (a[d].f64() - mu[d].f64()) / ls[d].f64().exp();
                logp += -0.5 * z * z - ls[d].f64() - HALF_LN_2PI;
                sum_ls += ls[d].f64();
            }
            let ratio = (logp - batch.old_log_probs[i].f64()).exp();
            let adv = batch.advantages[i].f64();
            let s1 = ratio * adv;
            let s2 = ratio.clamp(1.0 - eps, 1.0 + eps) * adv;
            s.policy_loss -= s1.min(s2) * inv_b;
            let ent_term = match hp.entropy {
                EntropyFormula::Rlzoo => (na as f64 * (2.0 * HALF_LN_2PI + 1.0) + sum_ls) / 2.0,
                EntropyFormula::Exact => sum_ls + na as f64 * (0.5 + HALF_LN_2PI),
            };
            s.loss -= hp.entropy_weight * ent_term * inv_b;
            s.entropy += (sum_ls + na as f64 * (0.5 + HALF_LN_2PI)) * inv_b;
            s.approx_kl += ((ratio - 1.0) - (logp - batch.old_log_probs[i].f64())) * inv_b;
            if (ratio - 1.0).abs() > eps {
                s.clip_frac += inv_b;
            }
            // ∂L/∂log π for this row.
            let g = if s1 <= s2 {
                -adv * ratio * hp.actor_weight * inv_b
            } else {
                0.0
            };
            let g_ls_ent = -hp.entropy_weight * ent_grad * inv_b;
            let row = &mut dout[i * width..(i + 1) * width];
            for d in 0..na {
                let inv_sigma = (-ls[d].f64()).exp();
                let z = (a[d].f64() - mu[d].f64()) * inv_sigma;
                row[d] = T::of(g * z * inv_sigma);
                let g_ls = g * (z * z - 1.0) + g_ls_ent;
                match log_std_off {
                    None => row[na + d] = T::of(g_ls),
                    Some(o) => grads[o + d] = grads[o + d] + T::of(g_ls),
                }
            }
        }
    }
    s.loss += hp.actor_weight * s.policy_loss;
    net.actor()
        .backward(&net.params, batch.obs, n, &mut ws.actor, grads);

    // Critic.
    net.critic()
        .forward(&net.params, batch.critic_obs, n, &mut ws.critic);
    {
        let (out, dout) = ws.critic.output_and_grad_mut(n);
        for i in 0..n {
            let v = out[i].f64();
            let r = batch.returns[i].f64();
            let (lv, dv) = match hp.value_clip {
                None => ((v - r).powi(2), 2.0 * (v - r)),
                Some(c) => {
                    let vo = batch.old_values[i].f64();
                    let vc = vo + (v - vo).clamp(-c, c);
                    let (l1, l2) = ((v - r).powi(2), (vc - r).powi(2));
                    if l1 >= l2 {
                        (l1, 2.0 * (v - r))
                    } else if (v - vo).abs() < c {
                        // Inside the clip range V_c = V_old + (V − V_old) still moves with V
                        // (and may differ from V by rounding only).
                        (l2, 2.0 * (vc - r))
                    } else {
                        (l2, 0.0)
                    }
                }
            };
            s.value_loss += lv * inv_b;
            dout[i] = T::of(hp.critic_weight * dv * inv_b);
        }
    }
    s.loss += hp.critic_weight * s.value_loss;
    net.critic()
        .backward(&net.params, batch.critic_obs, n, &mut ws.critic, grads);
    s
}

/// What one update reports (means over all its minibatches).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateStats {
    /// Total loss.
    pub loss: f64,
    /// Clipped surrogate loss.
    pub policy_loss: f64,
    /// Value loss (unweighted).
    pub value_loss: f64,
    /// Exact policy entropy.
    pub entropy: f64,
    /// Approximate KL.
    pub approx_kl: f64,
    /// Clip fraction.
    pub clip_frac: f64,
    /// Explained variance of the rollout's values.
    pub explained_variance: f64,
    /// Gradient norm before clipping.
    pub grad_norm: f64,
    /// Learning rate used.
    pub lr: f64,
    /// Mean of `V(s)` over the rollout.
    pub value_mean: f64,
    /// Mean advantage (before any normalisation).
    pub advantage_mean: f64,
    /// The `[imitation]` term `w·(1/K) Σ ½‖μ(s_k) − u_k‖²` (0 without it).
    pub imitation_loss: f64,
}

struct Shard {
    ws: LossWorkspace<f32>,
    grads: Vec<f32>,
    obs: Vec<f32>,
    /// Privileged critic inputs (empty when the critic reads `obs`).
    critic_obs: Vec<f32>,
    actions: Vec<f32>,
    logp: Vec<f32>,
    adv: Vec<f32>,
    ret: Vec<f32>,
    vold: Vec<f32>,
    sums: LossSums,
    rows: usize,
}

/// The preallocated machinery of [`PpoUpdater::update`].
pub struct PpoUpdater {
    shards: Vec<Shard>,
    perm: Vec<u32>,
    pool: Option<rayon::ThreadPool>,
    minibatch: usize,
}

impl PpoUpdater {
    /// Buffers for `net` and the config's batch sizes.
    pub fn new(net: &ActorCritic<f32>, cfg: &TrainConfig) -> Self {
        let s = cfg.ppo.grad_shards;
        let minibatch = cfg.minibatch_size();
        let cap = minibatch.div_ceil(s);
        let (od, na, np) = (net.obs_dim(), net.action_dim(), net.num_params());
        let cd = net.critic_input_dim();
        let privileged = cd != od;
        let shards = (0..s)
            .map(|_| Shard {
                ws: LossWorkspace::new(net, cap),
                grads: vec![0.0; np],
                obs: vec![0.0; cap * od],
                critic_obs: vec![0.0; if privileged { cap * cd } else { 0 }],
                actions: vec![0.0; cap * na],
                logp: vec![0.0; cap],
                adv: vec![0.0; cap],
                ret: vec![0.0; cap],
                vold: vec![0.0; cap],
                sums: LossSums::default(),
                rows: 0,
            })
            .collect();
        let threads = cfg.threads.min(s);
        let pool = (threads > 1)
            .then(|| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|i| format!("ppo-{i}"))
                    .build()
                    .ok()
            })
            .flatten();
        PpoUpdater {
            shards,
            perm: (0..cfg.batch_size() as u32).collect(),
            pool,
            minibatch,
        }
    }

    /// Run `f` on every shard, in parallel on the pool if there is one.
    fn for_each_shard<F>(pool: Option<&rayon::ThreadPool>, shards: &mut [Shard], f: F)
    where
        F: Fn(usize, &mut Shard) + Sync + Send,
    {
        match pool {
            None => shards.iter_mut().enumerate().for_each(|(j, s)| f(j, s)),
            Some(p) => p.install(|| shards.par_iter_mut().enumerate().for_each(|(j, s)| f(j, s))),
        }
    }

    /// `V(s)` for every slot of the buffer (step 1).
    pub fn compute_values(&mut self, net: &ActorCritic<f32>, buffer: &mut RolloutBuffer) {
        let rows = buffer.len * buffer.num_envs;
        // The critic's input rows: a privileged critic's own, else the observations.
        let (obs, od) = match buffer.critic_dim {
            0 => (&buffer.obs, buffer.obs_dim),
            d => (&buffer.critic_obs, d),
        };
        let per = rows.div_ceil(self.shards.len()).max(1);
        let work = |(j, (sh, out)): (usize, (&mut Shard, &mut [f64]))| {
            let start = j * per;
            let cap = sh.ws.critic.max_batch();
            let mut done = 0;
            while done < out.len() {
                let m = cap.min(out.len() - done);
                let x = &obs[(start + done) * od..(start + done + m) * od];
                net.critic().forward(&net.params, x, m, &mut sh.ws.critic);
                for (v, &y) in out[done..done + m].iter_mut().zip(sh.ws.critic.output(m)) {
                    *v = y as f64;
                }
                done += m;
            }
        };
        let values = &mut buffer.values[..rows];
        match &self.pool {
            None => self
                .shards
                .iter_mut()
                .zip(values.chunks_mut(per))
                .enumerate()
                .for_each(work),
            Some(p) => p.install(|| {
                self.shards
                    .par_iter_mut()
                    .zip(values.par_chunks_mut(per))
                    .enumerate()
                    .for_each(work)
            }),
        }
    }

    /// One full PPO update on a full buffer (module docs). Errors if the gradient becomes
    /// non-finite (training diverged).
    pub fn update(
        &mut self,
        net: &mut ActorCritic<f32>,
        adam: &mut Adam<f32>,
        buffer: &mut RolloutBuffer,
        cfg: &TrainConfig,
        rng: &mut ChaCha8Rng,
        mut imitation: Option<(&mut Demonstration, f64)>,
    ) -> Result<UpdateStats> {
        assert!(buffer.is_full(), "update needs a full rollout");
        let hp = LossParams::from_config(cfg);
        self.compute_values(net, buffer);
        buffer.compute_gae(cfg.ppo.gamma, cfg.ppo.gae_lambda);
        let nb = buffer.batch_size();
        let mut st = UpdateStats {
            lr: adam.lr,
            explained_variance: explained_variance(&buffer.returns, &buffer.values[..nb]),
            value_mean: buffer.values[..nb].iter().sum::<f64>() / nb as f64,
            advantage_mean: buffer.advantages.iter().sum::<f64>() / nb as f64,
            ..UpdateStats::default()
        };
        let b = self.minibatch;
        let s = self.shards.len();
        let (od, na) = (buffer.obs_dim, buffer.action_dim);
        let cd = buffer.critic_dim;
        let mut count = 0usize;
        for _epoch in 0..cfg.ppo.epochs {
            // A fresh permutation of 0..T·N each epoch (RLZoo: `shuffle!(rng, Vector(1:n))`).
            self.perm.iter_mut().enumerate().for_each(|(i, p)| *p = i as u32);
            self.perm.shuffle(rng);
            for mb in 0..cfg.ppo.minibatches {
                let idx = &self.perm[mb * b..(mb + 1) * b];
                let (mut adv_mean, mut adv_scale) = (0.0, 1.0);
                if cfg.ppo.normalize_advantages {
                    let m = idx.iter().map(|&k| buffer.advantages[k as usize]).sum::<f64>() / b as f64;
                    let var = idx
                        .iter()
                        .map(|&k| (buffer.advantages[k as usize] - m).powi(2))
                        .sum::<f64>()
                        / (b.max(2) - 1) as f64;
                    (adv_mean, adv_scale) = (m, 1.0 / (var.sqrt() + 1e-8));
                }
                let buf = &*buffer;
                let netr = &*net;
                Self::for_each_shard(self.pool.as_ref(), &mut self.shards, |j, sh| {
                    let rows = &idx[j * b / s..(j + 1) * b / s];
                    sh.rows = rows.len();
                    for (r, &k) in rows.iter().enumerate() {
                        let k = k as usize;
                        sh.obs[r * od..(r + 1) * od].copy_from_slice(&buf.obs[k * od..(k + 1) * od]);
                        sh.critic_obs[r * cd..(r + 1) * cd]
                            .copy_from_slice(&buf.critic_obs[k * cd..(k + 1) * cd]);
                        sh.actions[r * na..(r + 1) * na].copy_from_slice(&buf.actions[k * na..(k + 1) * na]);
                        sh.logp[r] = buf.log_probs[k];
                        sh.adv[r] = ((buf.advantages[k] - adv_mean) * adv_scale) as f32;
                        sh.ret[r] = buf.returns[k] as f32;
                        sh.vold[r] = buf.values[k] as f32;
                    }
                    sh.grads.iter_mut().for_each(|g| *g = 0.0);
                    let n = sh.rows;
                    let obs = &sh.obs[..n * od];
                    let batch = Batch {
                        obs,
                        critic_obs: if cd == 0 { obs } else { &sh.critic_obs[..n * cd] },
                        actions: &sh.actions[..n * na],
                        old_log_probs: &sh.logp[..n],
                        advantages: &sh.adv[..n],
                        returns: &sh.ret[..n],
                        old_values: &sh.vold[..n],
                        len: n,
                    };
                    sh.sums = loss_and_grad(netr, &batch, b, &hp, &mut sh.ws, &mut sh.grads);
                });
                let (first, rest) = self.shards.split_at_mut(1);
                let g0 = &mut first[0].grads;
                let mut sums = first[0].sums;
                for sh in rest.iter() {
                    g0.iter_mut().zip(&sh.grads).for_each(|(a, &b)| *a += b);
                    sums += sh.sums;
                }
                if let Some((demo, w)) = &mut imitation {
                    st.imitation_loss += demo.loss_and_grad(net, *w, g0);
                }
                let gn = clip_global_norm(g0, cfg.ppo.max_grad_norm);
                if !gn.is_finite() {
                    return Err(Error::Diverged(format!(
                        "PPO update: the gradient became non-finite (norm {gn}, loss {}); training diverged. \
                         Try a smaller ppo.lr, policy.obs_norm = true or a bounded action (policy.squash)",
                        sums.loss
                    )));
                }
                adam.step(&mut net.params, g0);
                st.loss += sums.loss;
                st.policy_loss += sums.policy_loss;
                st.value_loss += sums.value_loss;
                st.entropy += sums.entropy;
                st.approx_kl += sums.approx_kl;
                st.clip_frac += sums.clip_frac;
                st.grad_norm += gn;
                count += 1;
            }
        }
        let c = count.max(1) as f64;
        for v in [
            &mut st.loss,
            &mut st.policy_loss,
            &mut st.value_loss,
            &mut st.entropy,
            &mut st.approx_kl,
            &mut st.clip_frac,
            &mut st.grad_norm,
            &mut st.imitation_loss,
        ] {
            *v /= c;
        }
        Ok(st)
    }
}

/// `1 − Var(R − V)/Var(R)` (NaN when `Var(R) = 0`).
pub fn explained_variance(returns: &[f64], values: &[f64]) -> f64 {
    let n = returns.len() as f64;
    let mr = returns.iter().sum::<f64>() / n;
    let var_r = returns.iter().map(|r| (r - mr).powi(2)).sum::<f64>() / n;
    let md = returns.iter().zip(values).map(|(r, v)| r - v).sum::<f64>() / n;
    let var_d = returns
        .iter()
        .zip(values)
        .map(|(r, v)| (r - v - md).powi(2))
        .sum::<f64>()
        / n;
    if var_r == 0.0 {
        f64::NAN
    } else {
        1.0 - var_d / var_r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::{Activation, ActorCriticSpec, LogStdMode};
    use rand::{Rng, SeedableRng};

    struct Data {
        obs: Vec<f64>,
        act: Vec<f64>,
        logp: Vec<f64>,
        adv: Vec<f64>,
        ret: Vec<f64>,
        vold: Vec<f64>,
        critic_obs: Vec<f64>,
        n: usize,
    }

    fn data(net: &ActorCritic<f64>, n: usize, seed: u64) -> Data {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (od, na) = (net.obs_dim(), net.action_dim());
        let obs: Vec<f64> = (0..n * od).map(|_| rng.random_range(-1.0..1.0)).collect();
        let act: Vec<f64> = (0..n * na).map(|_| rng.random_range(-1.5..1.5)).collect();
        // Old log-probs = current ones ± up to 0.6, so that many ratios fall outside [0.8, 1.2]
        // and both branches of the clipped objective are exercised.
        let mut ws = MlpWorkspace::new(net.actor(), n);
        net.actor().forward(&net.params, &obs, n, &mut ws);
        let logp: Vec<f64> = (0..n)
            .map(|i| {
                let (mu, ls) = net.dist_row(ws.output(n), i);
                crate::policy::gaussian::log_prob(mu, ls, &act[i * na..(i + 1) * na])
                    + rng.random_range(-0.6..0.6)
            })
            .collect();
        let adv = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
        let ret = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let vold = (0..n).map(|_| rng.random_range(-0.5..0.5)).collect();
        // A privileged critic reads each observation row followed by its own extra values.
        let extra = net.critic_input_dim() - od;
        let critic_obs = obs
            .chunks_exact(od)
            .flat_map(|row| {
                let tail: Vec<f64> = (0..extra).map(|_| rng.random_range(-1.0..1.0)).collect();
                row.iter().copied().chain(tail).collect::<Vec<f64>>()
            })
            .collect();
        Data {
            critic_obs,
            obs,
            act,
            logp,
            adv,
            ret,
            vold,
            n,
        }
    }

    fn loss_only(net: &ActorCritic<f64>, d: &Data, hp: &LossParams) -> (f64, Vec<f64>, LossSums) {
        let batch = Batch {
            obs: &d.obs,
            critic_obs: &d.critic_obs,
            actions: &d.act,
            old_log_probs: &d.logp,
            advantages: &d.adv,
            returns: &d.ret,
            old_values: &d.vold,
            len: d.n,
        };
        let mut ws = LossWorkspace::new(net, d.n);
        let mut g = vec![0.0; net.num_params()];
        let s = loss_and_grad(net, &batch, d.n, hp, &mut ws, &mut g);
        (s.loss, g, s)
    }

    /// Central differences of the full PPO loss with respect to every parameter of a small
    /// actor-critic, in f64, for both logσ modes, both entropy formulas, value clipping and a
    /// privileged critic (4 inputs beyond the observation).
    #[test]
    fn full_ppo_loss_gradient_matches_central_differences() {
        for (log_std, entropy, value_clip, critic_extra) in [
            (LogStdMode::StateDependent, EntropyFormula::Rlzoo, None, 0),
            (LogStdMode::StateIndependent, EntropyFormula::Exact, Some(0.1), 0),
            (LogStdMode::StateDependent, EntropyFormula::Exact, Some(0.3), 0),
            (LogStdMode::StateIndependent, EntropyFormula::Rlzoo, None, 4),
        ] {
            let spec = ActorCriticSpec {
                obs_dim: 3,
                action_dim: 2,
                hidden: vec![6, 5],
                activation: Activation::Tanh,
                log_std,
                log_std_init: -0.3,
                critic_extra,
            };
            let mut net = ActorCritic::<f64>::new(&spec, &mut ChaCha8Rng::seed_from_u64(11)).unwrap();
            // Non-zero biases so every parameter matters.
            let np = net.num_params();
            net.params
                .iter_mut()
                .enumerate()
                .for_each(|(i, p)| *p += 0.03 * ((i as f64) * 0.77).sin());
            // Weights other than the defaults, so that a weight applied to the wrong term shows.
            let hp = LossParams {
                clip_range: 0.2,
                actor_weight: 0.7,
                critic_weight: 0.35,
                entropy_weight: 0.05,
                entropy,
                value_clip,
            };
            let d = data(&net, 24, 5);
            let (_, g, sums) = loss_only(&net, &d, &hp);
            assert!(
                sums.clip_frac > 0.1 && sums.clip_frac < 0.9,
                "both branches exercised: {}",
                sums.clip_frac
            );
            let h = 1e-6;
            for (j, &gj) in g.iter().enumerate().take(np) {
                let mut q = net.clone();
                q.params[j] += h;
                let lp = loss_only(&q, &d, &hp).0;
                q.params[j] -= 2.0 * h;
                let lm = loss_only(&q, &d, &hp).0;
                let fd = (lp - lm) / (2.0 * h);
                assert!(
                    (fd - gj).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{log_std:?}/{entropy:?}/{value_clip:?}/{critic_extra} param {j}: fd {fd} vs analytic {gj}"
                );
            }
        }
    }

    #[test]
    fn loss_terms_by_hand_at_ratio_one() {
        // When log π_old = log π, r = 1: L_actor = −mean(A), KL = 0, clip fraction 0.
        let spec = ActorCriticSpec {
            obs_dim: 2,
            action_dim: 1,
            hidden: vec![4],
            activation: Activation::Tanh,
            log_std: LogStdMode::StateDependent,
            log_std_init: 0.0,
            critic_extra: 0,
        };
        let net = ActorCritic::<f64>::new(&spec, &mut ChaCha8Rng::seed_from_u64(2)).unwrap();
        let mut d = data(&net, 8, 3);
        let mut ws = MlpWorkspace::new(net.actor(), 8);
        net.actor().forward(&net.params, &d.obs, 8, &mut ws);
        for i in 0..8 {
            let (mu, ls) = net.dist_row(ws.output(8), i);
            d.logp[i] = crate::policy::gaussian::log_prob(mu, ls, &d.act[i..i + 1]);
        }
        let hp = LossParams {
            clip_range: 0.2,
            actor_weight: 1.0,
            critic_weight: 0.5,
            entropy_weight: 0.0,
            entropy: EntropyFormula::Rlzoo,
            value_clip: None,
        };
        let (_, _, s) = loss_only(&net, &d, &hp);
        let mean_adv = d.adv.iter().sum::<f64>() / 8.0;
        assert!((s.policy_loss + mean_adv).abs() < 1e-12);
        assert!(s.approx_kl.abs() < 1e-12 && s.clip_frac == 0.0);
        // With zero weights elsewhere the value loss is the plain MSE of the critic output.
        let mut cws = MlpWorkspace::new(net.critic(), 8);
        net.critic().forward(&net.params, &d.obs, 8, &mut cws);
        let mse = cws
            .output(8)
            .iter()
            .zip(&d.ret)
            .map(|(v, r)| (v - r).powi(2))
            .sum::<f64>()
            / 8.0;
        assert!((s.value_loss - mse).abs() < 1e-12);
        assert!((s.loss - (s.policy_loss + 0.5 * mse)).abs() < 1e-12);
    }

    #[test]
    fn explained_variance_cases() {
        assert_eq!(explained_variance(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), 1.0);
        assert_eq!(explained_variance(&[1.0, 2.0, 3.0], &[0.0, 0.0, 0.0]), 0.0);
        assert!(explained_variance(&[1.0, 1.0], &[0.0, 2.0]).is_nan());
    }
}
