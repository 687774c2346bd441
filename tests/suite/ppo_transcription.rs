//! The PPO loss pinned against an independent transcription of docs/training.md ("The PPO loss"):
//! a plain f64 scalar forward pass of both networks, read from the named tensors, and the loss
//!
//! ```text
//! L = w_a·(−mean min(r·A, clamp(r, 1 − ε, 1 + ε)·A)) + w_c·mean((R − V)²) − w_e·mean(H)
//! ```
//!
//! with weights other than 1 and ½, so that a wrong sign or weight of any term, made consistently in
//! the library's loss and its gradient, is caught. The library's analytic gradient is compared with
//! central differences of this transcription, on the f64 and on the f32 path; sharded gradient
//! accumulation is compared with the unsharded gradient.

use flyonic::config::{EntropyFormula, TrainConfig};
use flyonic::policy::{Activation, ActorCritic, ActorCriticSpec, Adam, LogStdMode, Real};
use flyonic::train::ppo::{loss_and_grad, Batch, LossParams, LossWorkspace, PpoUpdater};
use flyonic::train::rollout_buffer::RolloutBuffer;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const OBS: usize = 3;
const ACT: usize = 2;
const ROWS: usize = 24;

fn spec(log_std: LogStdMode) -> ActorCriticSpec {
    ActorCriticSpec {
        obs_dim: OBS,
        action_dim: ACT,
        hidden: vec![5, 4],
        activation: Activation::Tanh,
        log_std,
        log_std_init: -0.4,
        critic_extra: 0,
    }
}

/// A small pair with non-zero biases (so that every parameter matters).
fn net<T: Real>(log_std: LogStdMode) -> ActorCritic<T> {
    let mut net = ActorCritic::<T>::new(&spec(log_std), &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
    for (i, p) in net.params.iter_mut().enumerate() {
        *p = T::of(p.f64() + 0.05 * (i as f64 * 0.61).sin());
    }
    net
}

/// One minibatch, every value exactly representable in f32 (so the f32 and f64 paths see the
/// same numbers).
struct Data {
    obs: Vec<f64>,
    act: Vec<f64>,
    logp_old: Vec<f64>,
    adv: Vec<f64>,
    ret: Vec<f64>,
}

fn data(params: &[f64], net: &ActorCritic<f64>) -> Data {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut draw =
        |n: usize, r: f64| -> Vec<f64> { (0..n).map(|_| rng.random_range(-r..r) as f32 as f64).collect() };
    let (obs, act, adv, ret) = (
        draw(ROWS * OBS, 1.0),
        draw(ROWS * ACT, 1.5),
        draw(ROWS, 2.0),
        draw(ROWS, 1.0),
    );
    // Old log-probs = current ± up to 0.6: many ratios fall outside [1 − ε, 1 + ε], so both
    // branches of the clipped objective are taken.
    let shift = draw(ROWS, 0.6);
    let logp_old = (0..ROWS)
        .map(|i| {
            let (mu, ls, _) = forward(params, net, &obs[i * OBS..(i + 1) * OBS]);
            (log_prob(&mu, &ls, &act[i * ACT..(i + 1) * ACT]) + shift[i]) as f32 as f64
        })
        .collect();
    Data {
        obs,
        act,
        logp_old,
        adv,
        ret,
    }
}

/// `tensor[name]` of the flat parameter vector, with its shape.
fn tensor<'a>(params: &'a [f64], net: &ActorCritic<f64>, name: &str) -> (&'a [f64], Vec<usize>) {
    let t = net
        .tensors()
        .iter()
        .find(|t| t.name == name)
        .unwrap_or_else(|| panic!("no tensor {name}"));
    (&params[t.offset..t.offset + t.len()], t.shape.clone())
}

/// `y = W x + b` with `W` of shape `[out, in]` (row-major, as `torch.nn.Linear`).
fn dense(params: &[f64], net: &ActorCritic<f64>, stem: &str, x: &[f64]) -> Vec<f64> {
    let (w, shape) = tensor(params, net, &format!("{stem}.weight"));
    let (b, _) = tensor(params, net, &format!("{stem}.bias"));
    (0..shape[0])
        .map(|o| b[o] + (0..shape[1]).map(|i| w[o * shape[1] + i] * x[i]).sum::<f64>())
        .collect()
}

/// `(μ, logσ, V)` of one observation: tanh trunks, linear heads.
fn forward(params: &[f64], net: &ActorCritic<f64>, obs: &[f64]) -> (Vec<f64>, Vec<f64>, f64) {
    let trunk = |name: &str| {
        let mut h = obs.to_vec();
        for i in 0..2 {
            h = dense(params, net, &format!("{name}.trunk.{i}"), &h)
                .iter()
                .map(|z| z.tanh())
                .collect();
        }
        h
    };
    let (ha, hc) = (trunk("actor"), trunk("critic"));
    let mu = dense(params, net, "actor.mu", &ha);
    let log_std = match net.log_std_offset() {
        None => dense(params, net, "actor.log_std", &ha),
        Some(_) => tensor(params, net, "actor.log_std").0.to_vec(),
    };
    (mu, log_std, dense(params, net, "critic.out", &hc)[0])
}

/// `log N(a; μ, σ²) = Σ_d (−½ ((a_d − μ_d)/σ_d)² − logσ_d − ½ ln 2π)`.
fn log_prob(mu: &[f64], log_std: &[f64], a: &[f64]) -> f64 {
    (0..a.len())
        .map(|d| {
            let z = (a[d] - mu[d]) / log_std[d].exp();
            -0.5 * z * z - log_std[d] - 0.5 * (2.0 * std::f64::consts::PI).ln()
        })
        .sum()
}

/// The documented loss, term by term.
fn transcribed_loss(params: &[f64], net: &ActorCritic<f64>, d: &Data, hp: &LossParams) -> f64 {
    let ln_2pi = (2.0 * std::f64::consts::PI).ln();
    let na = ACT as f64;
    let (mut actor, mut critic, mut entropy) = (0.0, 0.0, 0.0);
    for i in 0..ROWS {
        let (mu, ls, v) = forward(params, net, &d.obs[i * OBS..(i + 1) * OBS]);
        let r = (log_prob(&mu, &ls, &d.act[i * ACT..(i + 1) * ACT]) - d.logp_old[i]).exp();
        let a = d.adv[i];
        actor += (r * a).min(r.clamp(1.0 - hp.clip_range, 1.0 + hp.clip_range) * a);
        critic += (d.ret[i] - v).powi(2);
        let sum_ls: f64 = ls.iter().sum();
        entropy += match hp.entropy {
            // RLZoo's term: (n_a (ln 2π + 1) + Σ logσ) / 2.
            EntropyFormula::Rlzoo => (na * (ln_2pi + 1.0) + sum_ls) / 2.0,
            // The Gaussian's: Σ (logσ_d + ½(1 + ln 2π)).
            EntropyFormula::Exact => sum_ls + na * 0.5 * (1.0 + ln_2pi),
        };
    }
    let n = ROWS as f64;
    hp.actor_weight * (-actor / n) + hp.critic_weight * (critic / n) - hp.entropy_weight * (entropy / n)
}

fn params_of(hp_entropy: EntropyFormula) -> LossParams {
    LossParams {
        clip_range: 0.2,
        actor_weight: 0.7,
        critic_weight: 0.35,
        entropy_weight: 0.3,
        entropy: hp_entropy,
        value_clip: None,
    }
}

/// The library's loss and gradient on rows `rows` of `d`, as a share of the whole minibatch.
fn library<T: Real>(
    net: &ActorCritic<T>,
    d: &Data,
    rows: std::ops::Range<usize>,
    hp: &LossParams,
    grads: &mut [T],
) -> f64 {
    let cast = |v: &[f64], w: usize| -> Vec<T> {
        v[rows.start * w..rows.end * w]
            .iter()
            .map(|&x| T::of(x))
            .collect()
    };
    let (obs, act, logp, adv, ret) = (
        cast(&d.obs, OBS),
        cast(&d.act, ACT),
        cast(&d.logp_old, 1),
        cast(&d.adv, 1),
        cast(&d.ret, 1),
    );
    let n = rows.len();
    let batch = Batch {
        obs: &obs,
        critic_obs: &obs,
        actions: &act,
        old_log_probs: &logp,
        advantages: &adv,
        returns: &ret,
        old_values: &ret,
        len: n,
    };
    let mut ws = LossWorkspace::new(net, n);
    loss_and_grad(net, &batch, ROWS, hp, &mut ws, grads).loss
}

/// Central differences of the transcription at `p`.
fn transcribed_gradient(p: &[f64], net: &ActorCritic<f64>, d: &Data, hp: &LossParams) -> Vec<f64> {
    let h = 1e-6;
    (0..p.len())
        .map(|j| {
            let mut q = p.to_vec();
            q[j] += h;
            let up = transcribed_loss(&q, net, d, hp);
            q[j] -= 2.0 * h;
            (up - transcribed_loss(&q, net, d, hp)) / (2.0 * h)
        })
        .collect()
}

#[test]
fn f64_loss_and_gradient_match_the_transcription() {
    for (log_std, entropy) in [
        (LogStdMode::StateDependent, EntropyFormula::Rlzoo),
        (LogStdMode::StateIndependent, EntropyFormula::Exact),
        (LogStdMode::StateIndependent, EntropyFormula::Rlzoo),
    ] {
        let net = net::<f64>(log_std);
        let d = data(&net.params, &net);
        let hp = params_of(entropy);
        let mut g = vec![0.0; net.num_params()];
        let loss = library(&net, &d, 0..ROWS, &hp, &mut g);
        let want = transcribed_loss(&net.params, &net, &d, &hp);
        assert!(
            (loss - want).abs() < 1e-12 * (1.0 + want.abs()),
            "{log_std:?}/{entropy:?}: {loss} vs {want}"
        );
        let fd = transcribed_gradient(&net.params, &net, &d, &hp);
        for (j, (a, b)) in g.iter().zip(&fd).enumerate() {
            assert!(
                (a - b).abs() < 1e-6 * (1.0 + b.abs()),
                "{log_std:?}/{entropy:?} param {j}: {a} vs {b}"
            );
        }
        if let Some(o) = net.log_std_offset() {
            // Hand check of the entropy term's sign and weight: the actor's part of ∂L/∂logσ_d is
            // Σ_i w_a·(∂L_actor/∂log π_i)·(z² − 1); the entropy adds −w_e·(½ for RLZoo, 1 exact).
            // With every advantage 0 the actor's part vanishes and the entropy's is all that is left.
            let flat = Data {
                adv: vec![0.0; ROWS],
                ..data(&net.params, &net)
            };
            let mut g = vec![0.0; net.num_params()];
            library(&net, &flat, 0..ROWS, &hp, &mut g);
            let per_dim = match entropy {
                EntropyFormula::Rlzoo => 0.5,
                EntropyFormula::Exact => 1.0,
            };
            for dim in 0..ACT {
                assert!(
                    (g[o + dim] + hp.entropy_weight * per_dim).abs() < 1e-15,
                    "{}",
                    g[o + dim]
                );
            }
        }
    }
}

/// The f32 path (the one training runs) against central differences of the f64 transcription at
/// the same (f32) parameters: agreement to f32 rounding.
#[test]
fn f32_gradient_matches_central_differences_of_the_transcription() {
    for (log_std, entropy) in [
        (LogStdMode::StateDependent, EntropyFormula::Rlzoo),
        (LogStdMode::StateIndependent, EntropyFormula::Exact),
    ] {
        let net32 = net::<f32>(log_std);
        let net64 = net::<f64>(log_std);
        let p64: Vec<f64> = net32.params.iter().map(|&x| x as f64).collect();
        let d = data(&p64, &net64);
        let hp = params_of(entropy);
        let mut g = vec![0.0f32; net32.num_params()];
        let loss = library(&net32, &d, 0..ROWS, &hp, &mut g);
        let want = transcribed_loss(&p64, &net64, &d, &hp);
        assert!(
            (loss - want).abs() < 1e-5 * (1.0 + want.abs()),
            "{loss} vs {want}"
        );
        let fd = transcribed_gradient(&p64, &net64, &d, &hp);
        let scale = fd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (j, (a, b)) in g.iter().zip(&fd).enumerate() {
            assert!(
                (*a as f64 - b).abs() < 1e-5 * scale + 1e-4 * b.abs(),
                "{log_std:?}/{entropy:?} param {j}: {a} vs {b} (largest |g| {scale})"
            );
        }
    }
}

/// Gradients of row ranges, each normalised by the whole minibatch, add up to the minibatch's
/// gradient (what `ppo.grad_shards` relies on).
#[test]
fn sharded_gradients_add_up_to_the_unsharded_one() {
    let net = net::<f64>(LogStdMode::StateDependent);
    let d = data(&net.params, &net);
    let hp = params_of(EntropyFormula::Rlzoo);
    let mut whole = vec![0.0; net.num_params()];
    let loss = library(&net, &d, 0..ROWS, &hp, &mut whole);
    for cuts in [vec![0, 12, 24], vec![0, 5, 11, 24], vec![0, 1, 2, 3, 24]] {
        let mut sum = vec![0.0; net.num_params()];
        let mut sum_loss = 0.0;
        for w in cuts.windows(2) {
            sum_loss += library(&net, &d, w[0]..w[1], &hp, &mut sum);
        }
        assert!((sum_loss - loss).abs() < 1e-12, "{cuts:?}");
        for (a, b) in sum.iter().zip(&whole) {
            assert!((a - b).abs() < 1e-12 * (1.0 + b.abs()), "{cuts:?}: {a} vs {b}");
        }
    }
}

/// A full PPO update with `ppo.grad_shards` = 1, 2 and 3 (f32, the training path): the gradient norm
/// and the losses agree to f32 rounding and the updated weights to well below one ADAM step.
#[test]
fn ppo_update_with_shards_equals_the_unsharded_update() {
    let base = TrainConfig::from_toml_str(
        "[env]\nenv = \"point_mass\"\n[policy]\nhidden = [5, 4]\n[ppo]\nnum_envs = 4\nrollout_steps = 12\n\
         minibatches = 2\nepochs = 2\nlr = 1e-3\n",
        std::path::Path::new("shards.toml"),
    )
    .unwrap();
    let mut results = Vec::new();
    for shards in [1, 2, 3] {
        let mut cfg = base.clone();
        cfg.ppo.grad_shards = shards;
        cfg.validate().unwrap();
        let mut net = net::<f32>(LogStdMode::StateDependent);
        let p = &cfg.ppo;
        let mut adam = Adam::new(net.num_params(), p.lr, p.adam_beta1, p.adam_beta2, p.adam_eps);
        let mut buf = RolloutBuffer::new(p.rollout_steps, p.num_envs, OBS, ACT);
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let n = p.num_envs;
        for t in 0..=p.rollout_steps {
            let obs: Vec<f32> = (0..n * OBS).map(|_| rng.random_range(-1.0..1.0)).collect();
            let act: Vec<f32> = (0..n * ACT).map(|_| rng.random_range(-1.0..1.0)).collect();
            let logp: Vec<f32> = (0..n).map(|_| rng.random_range(-3.0..-1.0)).collect();
            buf.push_act(&obs, &[], &act, &logp);
            if t < p.rollout_steps {
                let r: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
                let done: Vec<bool> = (0..n).map(|_| rng.random_range(0.0..1.0) < 0.1).collect();
                buf.push_outcome(&r, &done);
            }
        }
        let mut updater = PpoUpdater::new(&net, &cfg);
        let st = updater
            .update(
                &mut net,
                &mut adam,
                &mut buf,
                &cfg,
                &mut ChaCha8Rng::seed_from_u64(4),
                None,
            )
            .unwrap();
        results.push((st, net.params));
    }
    let (s1, p1) = &results[0];
    for (s, p) in &results[1..] {
        for (a, b) in [
            (s.grad_norm, s1.grad_norm),
            (s.loss, s1.loss),
            (s.value_loss, s1.value_loss),
        ] {
            assert!((a - b).abs() < 1e-5 * (1.0 + b.abs()), "{a} vs {b}");
        }
        for (a, b) in p.iter().zip(p1) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b} (an ADAM step is ≈ 1e-3)");
        }
    }
}
