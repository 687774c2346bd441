//! The checkpoint file's layout (module docs of [`crate::checkpoint`]): the metadata types, the
//! format version and the checksum.

use crate::policy::TensorInfo;
use crate::{Error, Result};
use rand_chacha::ChaCha8Rng;
use safetensors::Dtype;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Value of the `format` metadata key.
pub const FORMAT: &str = "flyonic-ppo-checkpoint";
/// Layout version of [`CheckpointMeta`].
pub const VERSION: u32 = 1;

/// ADAM's scalar state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdamMeta {
    /// Learning rate at the last step.
    pub lr: f64,
    /// β₁.
    pub beta1: f64,
    /// β₂.
    pub beta2: f64,
    /// ε.
    pub eps: f64,
    /// `βp` for the next step.
    pub beta_pow: [f64; 2],
    /// Steps taken.
    pub steps: u64,
}

/// The JSON metadata of a checkpoint (see the module docs).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CheckpointMeta {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// Crate version that wrote it.
    pub flyonic_version: String,
    /// Environment kind (`quadrotor3d`, `vtol2d`, `office`, `point_mass`).
    pub env_kind: String,
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub action_dim: usize,
    /// The training config, as TOML.
    pub config_toml: String,
    /// Vector steps taken in the run.
    pub step: u64,
    /// Updates done in the run.
    pub updates: u64,
    /// ADAM scalars.
    pub adam: AdamMeta,
    /// Action-sampling RNG.
    pub policy_rng: ChaCha8Rng,
    /// Minibatch-shuffle RNG.
    pub shuffle_rng: ChaCha8Rng,
    /// Rows merged into the observation statistics.
    pub obs_norm_count: Option<f64>,
    /// Rows merged into a privileged critic's course statistics (absent before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub critic_norm_count: Option<f64>,
    /// Filled rollout slots.
    pub rollout_len: usize,
    /// The environments' own state, if they could save it.
    pub env_state: Option<serde_json::Value>,
    /// The run loop's bookkeeping.
    pub run: serde_json::Value,
    /// `fnv1a64` when the file carries the `checksum` metadata entry, which then must be present
    /// (module docs); absent in older files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checksum: Option<String>,
    /// The file holds the policy alone: the weights and the observation statistics, without
    /// ADAM's moments, the rollout in progress and the current observations (written by
    /// `flyonic export --format checkpoint`, [`crate::checkpoint::policy_only`]). It acts,
    /// evaluates, exports and warm-starts weights (`train.init_load = "weights"`) like any
    /// checkpoint; it cannot resume a run or hand on ADAM's moments. Absent: false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub policy_only: bool,
}

/// The config-file spelling of a unit enum (`tanh`, `state_dependent`, …).
pub(crate) fn name<S: Serialize>(v: &S) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(e) => format!("<{e}>"),
    }
}

/// Bytes of f32 / f64 slices, little-endian.
pub(crate) fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

pub(crate) fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Name of the metadata key holding the checksum (module docs).
pub const CHECKSUM_KEY: &str = "checksum";
/// The checksum's algorithm, the prefix of its value.
pub const CHECKSUM_ALGORITHM: &str = "fnv1a64";

/// 64-bit FNV-1a: `h ← (h ⊕ byte) · 1099511628211` from `h = 14695981039346656037`.
struct Fnv1a(u64);

impl Fnv1a {
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 = (self.0 ^ u64::from(x)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// A length-prefixed field, so that field boundaries are part of the hash.
    fn field(&mut self, b: &[u8]) {
        self.bytes(&(b.len() as u64).to_le_bytes());
        self.bytes(b);
    }
}

/// The checksum of tensors `(name, dtype, shape, data)` and metadata (module docs); the
/// `checksum` entry itself is skipped.
pub(crate) fn checksum<'a>(
    tensors: impl IntoIterator<Item = (&'a str, Dtype, &'a [usize], &'a [u8])>,
    metadata: &HashMap<String, String>,
) -> String {
    let mut h = Fnv1a(0xcbf2_9ce4_8422_2325);
    let mut ts: Vec<_> = tensors.into_iter().collect();
    ts.sort_by_key(|t| t.0);
    for (name, dtype, shape, data) in ts {
        h.field(name.as_bytes());
        h.field(format!("{dtype:?}").as_bytes());
        h.bytes(&(shape.len() as u64).to_le_bytes());
        for &d in shape {
            h.bytes(&(d as u64).to_le_bytes());
        }
        h.field(data);
    }
    let mut md: Vec<_> = metadata.iter().filter(|(k, _)| *k != CHECKSUM_KEY).collect();
    md.sort();
    for (k, v) in md {
        h.field(k.as_bytes());
        h.field(v.as_bytes());
    }
    format!("{CHECKSUM_ALGORITHM}:{:016x}", h.0)
}

/// A tensor to write: name, dtype, shape and little-endian bytes.
pub(crate) type NamedTensor = (String, Dtype, Vec<usize>, Vec<u8>);

/// The bytes of a checkpoint file of `tensors` and `meta`: the metadata keys `format`, `env`,
/// `step` and `flyonic` (the JSON of `meta`), then the checksum over all of it (module docs of
/// [`crate::checkpoint`]).
pub(crate) fn serialize(tensors: &[NamedTensor], meta: &CheckpointMeta) -> Result<Vec<u8>> {
    let mut md = HashMap::new();
    md.insert("format".to_string(), FORMAT.to_string());
    md.insert("env".to_string(), meta.env_kind.clone());
    md.insert("step".to_string(), meta.step.to_string());
    md.insert(
        "flyonic".to_string(),
        serde_json::to_string(meta)
            .map_err(|e| Error::Other(format!("cannot encode checkpoint metadata: {e}")))?,
    );
    let sum = checksum(
        tensors
            .iter()
            .map(|(n, dt, shape, data)| (n.as_str(), *dt, shape.as_slice(), data.as_slice())),
        &md,
    );
    md.insert(CHECKSUM_KEY.to_string(), sum);
    let views = tensors
        .iter()
        .map(|(name, dt, shape, data)| {
            safetensors::tensor::TensorView::new(*dt, shape.clone(), data)
                .map(|v| (name.clone(), v))
                .map_err(|e| Error::Other(format!("tensor {name}: {e}")))
        })
        .collect::<Result<Vec<_>>>()?;
    safetensors::serialize(views, Some(md))
        .map_err(|e| Error::Other(format!("cannot encode checkpoint: {e}")))
}

/// The shape `own` (a checkpoint's network, [`Checkpoint::own_shapes`]) gives the tensor named
/// as `t`; `t`'s own shape if it has none (reading it then reports the tensor missing).
pub(crate) fn stored_shape<'a>(own: &'a [TensorInfo], t: &'a TensorInfo) -> &'a [usize] {
    own.iter()
        .find(|o| o.name == t.name)
        .map_or(&t.shape, |o| &o.shape)
}
