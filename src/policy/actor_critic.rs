//! The actor-critic pair of docs/training.md over one flat parameter vector.
//!
//! * Actor: trunk `obs → h₁ → … → h_k` (activation on every trunk layer), then heads
//!   `μ = W_μ h_k + b_μ` and, state-dependent (faithful), `logσ = W_σ h_k + b_σ`. The two heads
//!   are stored as one fused `[2 n_a × h_k]` layer so a forward pass is one product (initialised
//!   as two separate `Dense(h_k, n_a)` layers, see [`ActorCritic::new`]); with
//!   state-independent `logσ` the head is `μ` only and `logσ` is a free parameter vector.
//! * Critic: `obs → h₁ → … → h_k → 1` (activation on the hidden layers, identity output); with a
//!   privileged critic (`policy.critic_course`) its input is the observation followed by
//!   `critic_extra` course values, `[obs, c] → h₁ → … → 1`.
//!
//! Defaults (3D): 21 → 256 → 256 tanh, 4 actions; (2D): 11 → 128 → 128, 2 actions.
//!
//! Tensor names and shapes follow PyTorch (`[out, in]` weights): `actor.trunk.{i}.weight`,
//! `actor.trunk.{i}.bias`, `actor.mu.weight`, `actor.mu.bias`, `actor.log_std.weight`,
//! `actor.log_std.bias` (or `actor.log_std` `[n_a]` when state-independent),
//! `critic.trunk.{i}.weight`, `critic.trunk.{i}.bias`, `critic.out.weight`, `critic.out.bias`.

use crate::policy::mlp::{Activation, Mlp};
use crate::policy::scalar::Real;
use crate::{Error, Result};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// How `logσ` is produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogStdMode {
    /// A linear head on the actor trunk (the original `GaussianNetwork`).
    StateDependent,
    /// One learned value per action dimension (CleanRL's default).
    StateIndependent,
}

/// Sizes and kinds of the two networks.
#[derive(Clone, Debug, PartialEq)]
pub struct ActorCriticSpec {
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub action_dim: usize,
    /// Hidden widths (actor trunk and critic alike).
    pub hidden: Vec<usize>,
    /// Hidden activation.
    pub activation: Activation,
    /// `logσ` parametrisation.
    pub log_std: LogStdMode,
    /// Initial value of the free `logσ` (state-independent mode only).
    pub log_std_init: f64,
    /// Inputs the critic sees after the observation (a privileged critic, `policy.critic_course`;
    /// 0: the critic sees exactly the observation, as in the original). Its first layer is
    /// `[h₁ × (obs_dim + critic_extra)]`; the actor is unchanged.
    pub critic_extra: usize,
}

impl ActorCriticSpec {
    /// Number of parameters of both networks, computed from the sizes alone (nothing allocated):
    /// `Σ (in + 1)·out` over the actor's layers (its head has `2·n_a` outputs when logσ is
    /// state-dependent, else `n_a` plus the free `n_a`-vector) and the critic's (input
    /// `obs_dim + critic_extra`, head 1); `None` if the count overflows (sizes from a damaged file).
    pub fn param_count(&self) -> Option<u64> {
        let na = self.action_dim as u64;
        let dense = |inputs: u64, head: u64| {
            let mut widths = vec![inputs];
            widths.extend(self.hidden.iter().map(|&w| w as u64));
            widths.push(head);
            widths.windows(2).try_fold(0u64, |acc, w| {
                acc.checked_add(w[0].checked_add(1)?.checked_mul(w[1])?)
            })
        };
        let od = self.obs_dim as u64;
        let actor = match self.log_std {
            LogStdMode::StateDependent => dense(od, na.checked_mul(2)?)?,
            LogStdMode::StateIndependent => dense(od, na)?.checked_add(na)?,
        };
        actor.checked_add(dense(od.checked_add(self.critic_extra as u64)?, 1)?)
    }
}

/// A named tensor inside the flat parameter vector.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TensorInfo {
    /// PyTorch-style dotted name.
    pub name: String,
    /// Shape (`[out, in]` for weights).
    pub shape: Vec<usize>,
    /// First element in the flat vector.
    pub offset: usize,
}

impl TensorInfo {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// True for an empty tensor.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Actor and critic with their parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct ActorCritic<T> {
    spec: ActorCriticSpec,
    actor: Mlp,
    critic: Mlp,
    log_std_offset: Option<usize>,
    tensors: Vec<TensorInfo>,
    /// All parameters: actor, then the free `logσ` (if any), then critic.
    pub params: Vec<T>,
}

impl<T: Real> ActorCritic<T> {
    /// Networks with all parameters zero.
    pub fn zeros(spec: &ActorCriticSpec) -> Result<Self> {
        if spec.obs_dim == 0 || spec.action_dim == 0 {
            return Err(Error::invalid(
                "network dimensions",
                format!("obs {} / action {}", spec.obs_dim, spec.action_dim),
                "must both be ≥ 1",
            ));
        }
        if let Some(w) = spec.hidden.iter().find(|&&w| w == 0) {
            return Err(Error::invalid("policy.hidden", w, "every width must be ≥ 1"));
        }
        let na = spec.action_dim;
        let head = match spec.log_std {
            LogStdMode::StateDependent => 2 * na,
            LogStdMode::StateIndependent => na,
        };
        let mut sizes = vec![spec.obs_dim];
        sizes.extend(&spec.hidden);
        let mut actor_sizes = sizes.clone();
        actor_sizes.push(head);
        let actor = Mlp::new(&actor_sizes, spec.activation, Activation::Identity, 0);
        let mut off = actor.end();
        let log_std_offset = match spec.log_std {
            LogStdMode::StateIndependent => {
                off += na;
                Some(off - na)
            }
            LogStdMode::StateDependent => None,
        };
        let mut critic_sizes = sizes;
        critic_sizes[0] += spec.critic_extra;
        critic_sizes.push(1);
        let critic = Mlp::new(&critic_sizes, spec.activation, Activation::Identity, off);
        let n = critic.end();

        let mut tensors = Vec::new();
        let k = spec.hidden.len();
        for (i, l) in actor.layers().iter().enumerate() {
            if i < k {
                tensors.push(TensorInfo {
                    name: format!("actor.trunk.{i}.weight"),
                    shape: vec![l.out_dim, l.in_dim],
                    offset: l.weight,
                });
                tensors.push(TensorInfo {
                    name: format!("actor.trunk.{i}.bias"),
                    shape: vec![l.out_dim],
                    offset: l.bias,
                });
            } else {
                // Fused head: rows 0..na are μ, rows na..2na are logσ; same for the bias.
                tensors.push(TensorInfo {
                    name: "actor.mu.weight".into(),
                    shape: vec![na, l.in_dim],
                    offset: l.weight,
                });
                tensors.push(TensorInfo {
                    name: "actor.mu.bias".into(),
                    shape: vec![na],
                    offset: l.bias,
                });
                if spec.log_std == LogStdMode::StateDependent {
                    tensors.push(TensorInfo {
                        name: "actor.log_std.weight".into(),
                        shape: vec![na, l.in_dim],
                        offset: l.weight + na * l.in_dim,
                    });
                    tensors.push(TensorInfo {
                        name: "actor.log_std.bias".into(),
                        shape: vec![na],
                        offset: l.bias + na,
                    });
                }
            }
        }
        if let Some(o) = log_std_offset {
            tensors.push(TensorInfo {
                name: "actor.log_std".into(),
                shape: vec![na],
                offset: o,
            });
        }
        for (i, l) in critic.layers().iter().enumerate() {
            let stem = if i < k {
                format!("critic.trunk.{i}")
            } else {
                "critic.out".to_string()
            };
            tensors.push(TensorInfo {
                name: format!("{stem}.weight"),
                shape: vec![l.out_dim, l.in_dim],
                offset: l.weight,
            });
            tensors.push(TensorInfo {
                name: format!("{stem}.bias"),
                shape: vec![l.out_dim],
                offset: l.bias,
            });
        }
        debug_assert_eq!(tensors.iter().map(TensorInfo::len).sum::<usize>(), n);
        Ok(ActorCritic {
            spec: spec.clone(),
            actor,
            critic,
            log_std_offset,
            tensors,
            params: vec![T::zero(); n],
        })
    }

    /// Freshly initialised networks: Glorot-uniform weights, zero biases, free `logσ` at
    /// `log_std_init` (docs/training.md).
    ///
    /// One RNG in the original's order (`ActorCritic(actor = GaussianNetwork(pre, μ, logσ),
    /// critic)` with keyword arguments evaluated left to right, every `Dense(in, out)` drawing
    /// `W = glorot_uniform(rng, out, in)` column-major and a bias of zeros that draws nothing):
    /// actor trunk layers in order, then all of `W_μ` with the bound `√(6/(h + n_a))` of a
    /// `Dense(h, n_a)`, then all of `W_σ` with the same bound (not the fused `[2 n_a × h]`
    /// layer's `√(6/(h + 2 n_a))`), then the critic layers in order.
    pub fn new<R: Rng + ?Sized>(spec: &ActorCriticSpec, rng: &mut R) -> Result<Self> {
        let mut ac = Self::zeros(spec)?;
        let heads = match spec.log_std {
            LogStdMode::StateDependent => 2,
            LogStdMode::StateIndependent => 1,
        };
        ac.actor.init_glorot_stacked_head(&mut ac.params, rng, heads);
        ac.set_log_std(T::of(spec.log_std_init));
        ac.critic.init_glorot(&mut ac.params, rng);
        Ok(ac)
    }

    /// Multiply the `μ` rows of the actor's head (weights, not biases) by `factor`
    /// (`policy.mean_init_scale`; 1 leaves them bit for bit).
    pub fn scale_mean_head(&mut self, factor: f64) {
        let head = &self.actor.layers()[self.actor.layers().len() - 1];
        let mu = head.weight..head.weight + self.spec.action_dim * head.in_dim;
        let f = T::of(factor);
        self.params[mu].iter_mut().for_each(|w| *w = *w * f);
    }

    /// The sizes this pair was built from.
    pub fn spec(&self) -> &ActorCriticSpec {
        &self.spec
    }

    /// The actor network (trunk and fused head).
    pub fn actor(&self) -> &Mlp {
        &self.actor
    }

    /// The critic network.
    pub fn critic(&self) -> &Mlp {
        &self.critic
    }

    /// Offset of the free `logσ` vector (state-independent mode).
    pub fn log_std_offset(&self) -> Option<usize> {
        self.log_std_offset
    }

    /// Set every entry of the free `logσ` vector to `v`; false (nothing changed) without one
    /// (state-dependent mode).
    pub fn set_log_std(&mut self, v: T) -> bool {
        let Some(o) = self.log_std_offset else {
            return false;
        };
        let na = self.action_dim();
        self.params[o..o + na].fill(v);
        true
    }

    /// Named tensors in storage order.
    pub fn tensors(&self) -> &[TensorInfo] {
        &self.tensors
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.params.len()
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.spec.obs_dim
    }

    /// Length of the critic's input row: the observation and any privileged course values
    /// (`obs_dim + critic_extra`).
    pub fn critic_input_dim(&self) -> usize {
        self.spec.obs_dim + self.spec.critic_extra
    }

    /// Action length.
    pub fn action_dim(&self) -> usize {
        self.spec.action_dim
    }

    /// `(μ, logσ)` of batch row `row`, given the actor output `out` of the last forward pass.
    pub fn dist_row<'a>(&'a self, out: &'a [T], row: usize) -> (&'a [T], &'a [T]) {
        let na = self.spec.action_dim;
        match self.log_std_offset {
            None => {
                let r = &out[row * 2 * na..(row + 1) * 2 * na];
                (&r[..na], &r[na..])
            }
            Some(o) => (&out[row * na..(row + 1) * na], &self.params[o..o + na]),
        }
    }

    /// A copy converted to another scalar type.
    pub fn cast<U: Real>(&self) -> ActorCritic<U> {
        ActorCritic {
            spec: self.spec.clone(),
            actor: self.actor.clone(),
            critic: self.critic.clone(),
            log_std_offset: self.log_std_offset,
            tensors: self.tensors.clone(),
            params: self.params.iter().map(|p| U::of(p.f64())).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn spec_3d() -> ActorCriticSpec {
        ActorCriticSpec {
            obs_dim: 21,
            action_dim: 4,
            hidden: vec![256, 256],
            activation: Activation::Tanh,
            log_std: LogStdMode::StateDependent,
            log_std_init: 0.0,
            critic_extra: 0,
        }
    }

    #[test]
    fn scaling_the_mean_head_touches_only_the_mu_weights() {
        let spec = spec_3d();
        let a = ActorCritic::<f32>::new(&spec, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        let mut b = a.clone();
        b.scale_mean_head(0.5);
        let head = &a.actor().layers()[a.actor().layers().len() - 1];
        let mu = head.weight..head.weight + spec.action_dim * head.in_dim;
        for (i, (x, y)) in a.params.iter().zip(&b.params).enumerate() {
            let want = if mu.contains(&i) { x * 0.5 } else { *x };
            assert_eq!(*y, want, "parameter {i}");
        }
        let mut c = a.clone();
        c.scale_mean_head(1.0);
        assert_eq!(c.params, a.params);
    }

    #[test]
    fn the_3d_networks_have_the_papers_sizes() {
        // Actor: 21·256+256 + 256·256+256 + 2·(256·4+4) = 5632 + 65792 + 2056 = 73480;
        // critic: 5632 + 65792 + 257 = 71681.
        let ac = ActorCritic::<f32>::new(&spec_3d(), &mut ChaCha8Rng::seed_from_u64(0)).unwrap();
        assert_eq!(ac.num_params(), 73_480 + 71_681);
        assert_eq!(spec_3d().param_count(), Some(73_480 + 71_681));
        // State-independent logσ: the head loses 256·4 + 4 = 1028 and gains the free 4-vector.
        let free = ActorCriticSpec {
            log_std: LogStdMode::StateIndependent,
            ..spec_3d()
        };
        assert_eq!(free.param_count(), Some(73_480 - 1028 + 4 + 71_681));
        let net = ActorCritic::<f32>::new(&free, &mut ChaCha8Rng::seed_from_u64(0)).unwrap();
        assert_eq!(Some(net.num_params() as u64), free.param_count());
        let names: Vec<_> = ac
            .tensors()
            .iter()
            .map(|t| (t.name.as_str(), t.shape.clone()))
            .collect();
        assert_eq!(names[0], ("actor.trunk.0.weight", vec![256, 21]));
        assert_eq!(names[4], ("actor.mu.weight", vec![4, 256]));
        assert_eq!(names[6], ("actor.log_std.weight", vec![4, 256]));
        assert_eq!(names.last().unwrap(), &("critic.out.bias", vec![1]));
        // Tensors tile the vector without overlap.
        let mut t = ac.tensors().to_vec();
        t.sort_by_key(|t| t.offset);
        let mut next = 0;
        for x in &t {
            assert_eq!(x.offset, next, "{}", x.name);
            next += x.len();
        }
        assert_eq!(next, ac.num_params());
    }

    #[test]
    fn state_independent_log_std_is_a_free_vector() {
        let mut s = spec_3d();
        s.log_std = LogStdMode::StateIndependent;
        s.log_std_init = -0.5;
        let ac = ActorCritic::<f64>::new(&s, &mut ChaCha8Rng::seed_from_u64(0)).unwrap();
        let o = ac.log_std_offset().unwrap();
        assert_eq!(&ac.params[o..o + 4], &[-0.5; 4]);
        assert_eq!(ac.num_params(), (5632 + 65792 + 256 * 4 + 4) + 4 + 71_681);
    }

    /// Each head is a `Dense(256, 4)`: |w| < a = √(6/(256 + 4)) = 0.151911. The fused layer's
    /// bound √(6/(256 + 8)) = 0.150756 would cap the draws below 0.99240·a; 1024 draws per head
    /// all stay under that with probability 0.99240¹⁰²⁴ ≈ 4·10⁻⁴, so each head's maximum must
    /// exceed the fused bound (the seed is fixed, so this is deterministic).
    #[test]
    fn each_head_block_uses_its_own_dense_bound() {
        let ac = ActorCritic::<f32>::new(&spec_3d(), &mut ChaCha8Rng::seed_from_u64(123)).unwrap();
        let a = (6.0f32 / 260.0).sqrt();
        let fused = (6.0f32 / 264.0).sqrt();
        for name in ["actor.mu.weight", "actor.log_std.weight"] {
            let t = ac.tensors().iter().find(|t| t.name == name).unwrap();
            assert_eq!(t.len(), 1024);
            let w = &ac.params[t.offset..t.offset + t.len()];
            let max = w.iter().fold(0.0f32, |m, x| m.max(x.abs()));
            assert!(max < a && max > 0.95 * a, "{name}: max |w| {max}, bound {a}");
            assert!(max > fused, "{name}: max |w| {max} ≤ fused-layer bound {fused}");
        }
        // The trunk keeps its own bound √(6/(21 + 256)).
        let t = &ac.tensors()[0];
        let a0 = (6.0f32 / 277.0).sqrt();
        let max = ac.params[t.offset..t.offset + t.len()]
            .iter()
            .fold(0.0f32, |m, x| m.max(x.abs()));
        assert!(max < a0 && max > 0.95 * a0, "trunk max {max}, bound {a0}");
    }

    /// The draw order of docs/training.md, rebuilt from raw draws of the same seed: actor trunk, `W_μ`,
    /// `W_σ`, critic trunk, critic output; each `W [out, in]` filled column-major (Julia's
    /// `rand(Float32, out, in)`) with `(u − ½)·√(24/(in + out))`; biases zero and drawing nothing.
    #[test]
    fn draw_order_matches_flux() {
        let spec = ActorCriticSpec {
            obs_dim: 3,
            action_dim: 2,
            hidden: vec![5, 4],
            activation: Activation::Tanh,
            log_std: LogStdMode::StateDependent,
            log_std_init: 0.0,
            critic_extra: 0,
        };
        let ac = ActorCritic::<f32>::new(&spec, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut expected = vec![0.0f32; ac.num_params()];
        let order = [
            "actor.trunk.0.weight",
            "actor.trunk.1.weight",
            "actor.mu.weight",
            "actor.log_std.weight",
            "critic.trunk.0.weight",
            "critic.trunk.1.weight",
            "critic.out.weight",
        ];
        for name in order {
            let t = ac.tensors().iter().find(|t| t.name == name).unwrap();
            let (out, inp) = (t.shape[0], t.shape[1]);
            let scale = (24.0f32 / (inp + out) as f32).sqrt();
            for i in 0..inp {
                for o in 0..out {
                    let u: f32 = rng.random();
                    expected[t.offset + o * inp + i] = (u - 0.5) * scale;
                }
            }
        }
        assert_eq!(ac.params, expected);
    }

    #[test]
    fn zero_sizes_are_refused() {
        let mut s = spec_3d();
        s.hidden = vec![256, 0];
        let e = ActorCritic::<f32>::zeros(&s).unwrap_err().to_string();
        assert!(e.contains("policy.hidden"), "{e}");
    }
}
