//! Reading a checkpoint: the file checked as a whole on load (format, version, checksum, embedded
//! config, finite tensors, sizes against the file), then decoded on demand into a policy
//! ([`load_policy`]), its ADAM state or its observation statistics.

use crate::checkpoint::format::*;
use crate::config::{PolicyConfig, TrainConfig};
use crate::env::choice::{env_kinds_allowed, ENV_KINDS};
use crate::policy::{ActorCritic, Adam, Policy, RunningMeanStd, TensorInfo};
use crate::{Error, Result};
use safetensors::{Dtype, SafeTensors};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A checkpoint read from disk (tensors are decoded on demand).
pub struct Checkpoint {
    /// Where it was read from.
    pub path: PathBuf,
    /// Its metadata.
    pub meta: CheckpointMeta,
    /// The embedded training config.
    pub config: TrainConfig,
    bytes: Vec<u8>,
}

/// The largest transition count a checkpoint may hold: 2⁵³, below which every count is an exact
/// f64 (the CSV files and the JSON metadata carry them as numbers).
pub const MAX_TRANSITIONS: u64 = 1 << 53;

/// The counters of `meta` against each other and the config: at most [`MAX_TRANSITIONS`]
/// transitions, no more updates than vector steps, no more filled rollout slots than the buffer
/// has, observation-statistics counts finite and ≥ 0. The message says which is out of range.
fn check_counts(meta: &CheckpointMeta, config: &TrainConfig) -> std::result::Result<(), String> {
    let n = config.ppo.num_envs as u64;
    if meta.step.checked_mul(n).is_none_or(|t| t > MAX_TRANSITIONS) {
        return Err(format!(
            "step {} × {n} envs exceeds 2^53 transitions; the checkpoint is corrupt",
            meta.step
        ));
    }
    if meta.updates > meta.step {
        return Err(format!(
            "{} updates in {} vector steps (each update needs a rollout); the checkpoint is corrupt",
            meta.updates, meta.step
        ));
    }
    let slots = config.ppo.rollout_steps + 1;
    if meta.rollout_len > slots {
        return Err(format!(
            "rollout length {} exceeds the buffer ({slots} slots); the checkpoint is corrupt",
            meta.rollout_len
        ));
    }
    for (name, count) in [
        ("obs_norm_count", meta.obs_norm_count),
        ("critic_norm_count", meta.critic_norm_count),
    ] {
        if let Some(c) = count.filter(|c| !(c.is_finite() && *c >= 0.0)) {
            return Err(format!(
                "{name} = {c} must be finite and ≥ 0; the checkpoint is corrupt"
            ));
        }
    }
    Ok(())
}

impl Checkpoint {
    /// Read and check a checkpoint file: a valid safetensors file with flyonic metadata of this
    /// version and a valid embedded config.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::from_bytes(path, bytes)
    }

    /// [`Checkpoint::read`] of bytes already in memory (`path` names them in messages).
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Result<Self> {
        let parse = |message: String| Error::Checkpoint {
            path: path.to_path_buf(),
            message,
        };
        let (_, md) = SafeTensors::read_metadata(&bytes).map_err(|e| {
            parse(format!(
                "not a valid safetensors file ({e:?}); the file is corrupt or truncated"
            ))
        })?;
        let st = SafeTensors::deserialize(&bytes).map_err(|e| {
            parse(format!(
                "not a valid safetensors file ({e:?}); the file is corrupt or truncated"
            ))
        })?;
        let empty = HashMap::new();
        let metadata = md.metadata().as_ref().unwrap_or(&empty);
        if let Some(stored) = metadata.get(CHECKSUM_KEY) {
            let tensors = st.tensors();
            let computed = checksum(
                tensors
                    .iter()
                    .map(|(n, t)| (n.as_str(), t.dtype(), t.shape(), t.data())),
                metadata,
            );
            if *stored != computed {
                return Err(parse(format!(
                    "checksum mismatch (stored {stored}, computed {computed}): the file is corrupt; \
                     restore it from a copy or use another checkpoint (for example one in checkpoints/)"
                )));
            }
        }
        let json = metadata.get("flyonic").ok_or_else(|| {
            parse("a safetensors file but not a flyonic PPO checkpoint (no `flyonic` metadata)".into())
        })?;
        let meta: CheckpointMeta = serde_json::from_str(json)
            .map_err(|e| parse(format!("checkpoint metadata does not parse: {e}")))?;
        if meta.checksum.is_some() && !metadata.contains_key(CHECKSUM_KEY) {
            return Err(parse(
                "the `checksum` metadata entry is missing although the checkpoint was written with one: the \
                 file is corrupt"
                    .into(),
            ));
        }
        if meta.format != FORMAT || meta.version != VERSION {
            return Err(parse(format!(
                "checkpoint format {} v{} is not supported (this build reads {FORMAT} v{VERSION})",
                meta.format, meta.version
            )));
        }
        if !ENV_KINDS.contains(&meta.env_kind.as_str()) {
            return Err(Error::invalid(
                format!("env_kind (checkpoint metadata of {})", path.display()),
                format!("{:?}", meta.env_kind),
                env_kinds_allowed(),
            ));
        }
        let config = TrainConfig::from_toml_str(&meta.config_toml, path)
            .map_err(|e| parse(format!("the embedded training config is invalid: {e}")))?;
        check_counts(&meta, &config).map_err(parse)?;
        Ok(Checkpoint {
            path: path.to_path_buf(),
            meta,
            config,
            bytes,
        })
    }

    /// The file's bytes, as read.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    pub(crate) fn tensors(&self) -> SafeTensors<'_> {
        SafeTensors::deserialize(&self.bytes).expect("validated in Checkpoint::read")
    }

    pub(crate) fn err(&self, msg: String) -> Error {
        Error::Checkpoint {
            path: self.path.clone(),
            message: msg,
        }
    }

    pub(crate) fn read_f32(&self, name: &str, shape: &[usize]) -> Result<Vec<f32>> {
        let st = self.tensors();
        let t = st
            .tensor(name)
            .map_err(|_| self.err(format!("tensor `{name}` is missing")))?;
        if t.dtype() != Dtype::F32 {
            return Err(self.err(format!("tensor `{name}` is {:?}, expected F32", t.dtype())));
        }
        if t.shape() != shape {
            return Err(self.err(format!(
                "tensor `{name}` has shape {:?}, the network needs {shape:?}",
                t.shape()
            )));
        }
        let v: Vec<f32> = t
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        self.check_finite(name, v.iter().map(|&x| f64::from(x)))?;
        Ok(v)
    }

    /// Refuse a tensor with a NaN or an infinity, naming it, the index and the value.
    pub(crate) fn check_finite(&self, name: &str, values: impl Iterator<Item = f64>) -> Result<()> {
        match values.enumerate().find(|(_, x)| !x.is_finite()) {
            Some((i, x)) => Err(self.err(format!(
                "tensor `{name}` holds a non-finite value ({x}) at index {i}; the checkpoint is corrupt"
            ))),
            None => Ok(()),
        }
    }

    pub(crate) fn read_f64(&self, name: &str, len: usize) -> Result<Vec<f64>> {
        let st = self.tensors();
        let t = st
            .tensor(name)
            .map_err(|_| self.err(format!("tensor `{name}` is missing")))?;
        if t.dtype() != Dtype::F64 || t.shape().iter().product::<usize>() != len {
            return Err(self.err(format!(
                "tensor `{name}` is {:?} {:?}, expected F64 with {len} values",
                t.dtype(),
                t.shape()
            )));
        }
        let v: Vec<f64> = t
            .data()
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        self.check_finite(name, v.iter().copied())?;
        Ok(v)
    }

    /// Refuse a checkpoint made for other observation/action sizes, naming both environments.
    pub fn check_dims(&self, env_kind: &str, obs_dim: usize, action_dim: usize) -> Result<()> {
        let m = &self.meta;
        if m.obs_dim != obs_dim || m.action_dim != action_dim {
            return Err(self.err(format!(
                "trained for env `{}` (observations {}, actions {}); this env `{env_kind}` has observations \
                 {obs_dim}, actions {action_dim}",
                m.env_kind, m.obs_dim, m.action_dim
            )));
        }
        Ok(())
    }

    /// Refuse a warm start whose network would compute something else with the same tensors:
    /// `policy.activation`, `policy.log_std`, `policy.squash` and `policy.obs_norm` of `policy`
    /// (the new run's config) must equal the checkpoint's. The error names the field and both
    /// values. (Sizes are checked tensor by tensor in [`Checkpoint::load_weights`].)
    pub fn check_policy_compat(&self, policy: &PolicyConfig) -> Result<()> {
        let old = &self.config.policy;
        let pairs = [
            (
                "policy.activation",
                name(&old.activation),
                name(&policy.activation),
            ),
            ("policy.log_std", name(&old.log_std), name(&policy.log_std)),
            ("policy.squash", name(&old.squash), name(&policy.squash)),
            (
                "policy.obs_norm",
                old.obs_norm.to_string(),
                policy.obs_norm.to_string(),
            ),
        ];
        for (field, was, now) in pairs {
            if was != now {
                return Err(Error::invalid(
                    field,
                    &now,
                    format!(
                        "the checkpoint {} was trained with {field} = {was}; set {field} = {was} to warm \
                         start from it",
                        self.path.display()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Copy the weights into `net` (same sizes required; every tensor is checked).
    pub fn load_weights(&self, net: &mut ActorCritic<f32>) -> Result<()> {
        let m = &self.meta;
        if m.obs_dim != net.obs_dim() || m.action_dim != net.action_dim() {
            return Err(self.err(format!(
                "trained for env `{}` (observations {}, actions {}); the network to load into has \
                 observations {}, actions {}",
                m.env_kind,
                m.obs_dim,
                m.action_dim,
                net.obs_dim(),
                net.action_dim()
            )));
        }
        let own = self.own_shapes(net)?;
        for t in net.tensors().to_vec() {
            let r = t.offset..t.offset + t.len();
            let v = self
                .read_param(
                    &t.name,
                    stored_shape(&own, &t),
                    &t,
                    net,
                    Some(&net.params[r.clone()]),
                )
                .map_err(|e| {
                    let net = format!(
                        "(checkpoint network: hidden {:?}, {:?})",
                        self.config.policy.hidden, self.config.policy.log_std
                    );
                    match e {
                        Error::Checkpoint { path, message } => Error::Checkpoint {
                            path,
                            message: format!("{message} {net}"),
                        },
                        other => Error::Other(format!("{other} {net}")),
                    }
                })?;
            net.params[r].copy_from_slice(&v);
        }
        Ok(())
    }

    /// The shapes of the checkpoint's own tensors, by name: those of its network, with the widths
    /// it was trained with (`policy.hidden`, `policy.critic_course`). A network with the same
    /// number of hidden layers, each at least as wide, can hold them (docs/training.md, Wider
    /// layers on a warm start); any other is refused, naming `policy.hidden`.
    pub(crate) fn own_shapes(&self, net: &ActorCritic<f32>) -> Result<Vec<TensorInfo>> {
        let (old, new) = (&self.config.policy.hidden, &net.spec().hidden);
        if old.len() != new.len() || old.iter().zip(new).any(|(o, n)| o > n) {
            return Err(Error::invalid(
                "policy.hidden",
                format!("{new:?}"),
                format!(
                    "the checkpoint {} was trained with policy.hidden = {old:?}; a warm start can keep \
                     the widths or widen layers (the same number of layers, each at least as wide)",
                    self.path.display()
                ),
            ));
        }
        let spec = self.config.network_spec(self.meta.obs_dim, self.meta.action_dim);
        Ok(ActorCritic::<f32>::zeros(&spec)?.tensors().to_vec())
    }

    /// The stored tensor `name` (a weight or one of its ADAM moments) of shape `stored_shape`, for
    /// the place `t` of `net`. When the place is larger (docs/training.md, Wider layers on a warm
    /// start; A critic that sees the course) the stored `[r₀, c₀]` tensor fills its top-left;
    /// in the stored rows the new columns, which read the new units of the layer before or a
    /// privileged critic's course inputs, are 0, so every stored unit and both outputs compute
    /// what they did; the new rows (new units) take `fresh`, the network's own initial values, for
    /// a weight and 0 for an ADAM moment (`fresh = None`).
    pub(crate) fn read_param(
        &self,
        name: &str,
        stored_shape: &[usize],
        t: &TensorInfo,
        net: &ActorCritic<f32>,
        fresh: Option<&[f32]>,
    ) -> Result<Vec<f32>> {
        let first = &net.critic().layers()[0];
        let (have, want) = (self.config.critic_extra(), net.spec().critic_extra);
        if t.offset == first.weight && have != want && have != 0 {
            return Err(Error::invalid(
                "policy.critic_course",
                self.config.policy.critic_course,
                format!(
                    "the checkpoint {} was trained with policy.critic_course = {}; a warm start can keep it \
                     or add a course to a critic that had none",
                    self.path.display(),
                    self.config.policy.critic_course
                ),
            ));
        }
        if stored_shape == t.shape.as_slice() {
            return self.read_f32(name, &t.shape);
        }
        let stored = self.read_f32(name, stored_shape)?;
        let (rows, cols) = (t.shape[0], t.shape.get(1).copied().unwrap_or(1));
        let (rows0, cols0) = (stored_shape[0], stored_shape.get(1).copied().unwrap_or(1));
        if rows0 > rows || cols0 > cols {
            return Err(self.err(format!(
                "tensor `{name}` has shape {stored_shape:?}, larger than the network's {:?}",
                t.shape
            )));
        }
        let mut v = match fresh {
            Some(f) => f.to_vec(),
            None => vec![0.0; rows * cols],
        };
        for (dst, src) in v
            .chunks_exact_mut(cols)
            .zip(stored.chunks_exact(cols0))
            .take(rows0)
        {
            dst[..cols0].copy_from_slice(src);
            dst[cols0..].fill(0.0);
        }
        Ok(v)
    }

    /// Copy ADAM's moments and scalars into `adam` (sized for `net`).
    pub fn load_adam(&self, net: &ActorCritic<f32>, adam: &mut Adam<f32>) -> Result<()> {
        self.require_training_state(
            "a warm start with ADAM's moments (train.init_load = \"weights_and_optimizer\")",
            "set train.init_load = \"weights\" (fresh ADAM moments) or warm-start from the training checkpoint",
        )?;
        let a = &self.meta.adam;
        let unit = |x: f64, hi_open: bool| x >= 0.0 && (x < 1.0 || (!hi_open && x == 1.0));
        let scalars = [
            (
                "adam.lr",
                a.lr.to_string(),
                a.lr.is_finite() && a.lr >= 0.0,
                "finite and ≥ 0",
            ),
            (
                "adam.beta1",
                a.beta1.to_string(),
                unit(a.beta1, true),
                "in [0, 1)",
            ),
            (
                "adam.beta2",
                a.beta2.to_string(),
                unit(a.beta2, true),
                "in [0, 1)",
            ),
            (
                "adam.eps",
                a.eps.to_string(),
                a.eps.is_finite() && a.eps > 0.0,
                "finite and > 0",
            ),
            (
                "adam.beta_pow",
                format!("{:?}", a.beta_pow),
                a.beta_pow.iter().all(|&b| unit(b, true)),
                "each in [0, 1): β to the power of the steps taken + 1",
            ),
        ];
        if let Some((field, value, _, allowed)) = scalars.into_iter().find(|s| !s.2) {
            return Err(self.err(format!(
                "optimizer state `{field}` = {value} is out of range ({allowed}); the checkpoint is corrupt"
            )));
        }
        let own = self.own_shapes(net)?;
        for t in net.tensors() {
            let r = t.offset..t.offset + t.len();
            let shape = stored_shape(&own, t);
            adam.m[r.clone()].copy_from_slice(&self.read_param(
                &format!("optimizer.exp_avg.{}", t.name),
                shape,
                t,
                net,
                None,
            )?);
            let name = format!("optimizer.exp_avg_sq.{}", t.name);
            let v = self.read_param(&name, shape, t, net, None)?;
            if let Some(i) = v.iter().position(|&x| x < 0.0) {
                return Err(self.err(format!(
                    "tensor `{name}` holds a negative second moment ({}) at index {i}; the checkpoint is corrupt",
                    v[i]
                )));
            }
            adam.v[r].copy_from_slice(&v);
        }
        (adam.beta1, adam.beta2, adam.eps, adam.beta_pow, adam.steps) =
            (a.beta1, a.beta2, a.eps, a.beta_pow, a.steps);
        Ok(())
    }

    /// The observation statistics, if the policy was trained with them.
    pub fn obs_norm(&self) -> Result<Option<RunningMeanStd>> {
        self.running_stats("obs_norm", self.meta.obs_norm_count, self.meta.obs_dim)
    }

    /// A privileged critic's course statistics, if the run had them (`policy.critic_course`).
    pub fn critic_norm(&self) -> Result<Option<RunningMeanStd>> {
        self.running_stats(
            "critic_norm",
            self.meta.critic_norm_count,
            self.config.critic_extra(),
        )
    }

    /// The statistics `stem.mean`, `stem.var` of `d` dimensions merged from `count` rows.
    pub(crate) fn running_stats(
        &self,
        stem: &str,
        count: Option<f64>,
        d: usize,
    ) -> Result<Option<RunningMeanStd>> {
        match count {
            None => Ok(None),
            Some(count) => {
                if !(count.is_finite() && count > 0.0) {
                    return Err(self.err(format!(
                        "`{stem}_count` = {count} is out of range (finite and > 0); the checkpoint is corrupt"
                    )));
                }
                let var = self.read_f64(&format!("{stem}.var"), d)?;
                if let Some(i) = var.iter().position(|&x| x < 0.0) {
                    return Err(self.err(format!(
                        "tensor `{stem}.var` holds a negative variance ({}) at index {i}; the checkpoint is corrupt",
                        var[i]
                    )));
                }
                Ok(Some(RunningMeanStd {
                    mean: self.read_f64(&format!("{stem}.mean"), d)?,
                    var,
                    count,
                }))
            }
        }
    }

    /// The trained policy, ready to act (networks from the embedded config).
    ///
    /// The network the embedded config and metadata declare is sized against the file first: a
    /// network with more parameters than the file holds F32 values is refused before it is built.
    pub fn policy(&self) -> Result<Policy> {
        let spec = self.config.network_spec(self.meta.obs_dim, self.meta.action_dim);
        let stored: usize = self
            .tensors()
            .tensors()
            .iter()
            .filter(|(n, t)| t.dtype() == Dtype::F32 && (n.starts_with("actor.") || n.starts_with("critic.")))
            .map(|(_, t)| t.shape().iter().product::<usize>())
            .sum();
        match spec.param_count().and_then(|n| usize::try_from(n).ok()) {
            Some(n) if n <= stored => {}
            declared => {
                return Err(self.err(format!(
                    "the embedded config declares a network (observations {}, actions {}, hidden {:?}) of {} \
                     parameters, but the file holds {stored} F32 weight values; the checkpoint is corrupt",
                    spec.obs_dim,
                    spec.action_dim,
                    spec.hidden,
                    declared.map_or("more than 2^64".to_string(), |n| n.to_string())
                )))
            }
        }
        let mut net = ActorCritic::<f32>::zeros(&spec)?;
        self.load_weights(&mut net)?;
        Ok(Policy::new(net, self.obs_norm()?, self.config.action_squash()))
    }
}

/// A trained policy with what it was trained for (for `flyonic eval` and `flyonic fly`).
pub struct LoadedPolicy {
    /// Ready to act.
    pub policy: Policy,
    /// The training config (its `env` table says which environment, `eval` the test protocol).
    pub config: TrainConfig,
    /// Environment kind it was trained on.
    pub env_kind: String,
    /// Vector steps it was trained for.
    pub step: u64,
}

/// Load a policy from a checkpoint file.
pub fn load_policy(path: &Path) -> Result<LoadedPolicy> {
    let ck = Checkpoint::read(path)?;
    Ok(LoadedPolicy {
        policy: ck.policy()?,
        env_kind: ck.meta.env_kind.clone(),
        step: ck.meta.step,
        config: ck.config,
    })
}
