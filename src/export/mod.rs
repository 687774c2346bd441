//! Policy export: a trained actor as a dependency-free C99 function ([`c`]) or an ONNX graph
//! ([`onnx`]), computing what `flyonic eval --deterministic` computes (docs/interop.md).
//!
//! Both formats are written from one [`ExportedPolicy`], the deterministic actor spelled out:
//!
//! 1. observation normalisation, if the policy was trained with it, in f64 as
//!    [`RunningMeanStd::normalize`](crate::policy::RunningMeanStd::normalize): `x̂ = clip((x − μ)/s, −10, 10)` with `s = √(σ² + 10⁻⁸)`
//!    (precomputed here in f64, the same bits as the Rust path), then rounded to f32;
//! 2. the trunk, in f32: `h ← act(W h + b)` per layer, `act` = tanh or relu;
//! 3. the mean head, in f32: `u = W_μ h + b_μ` (the `logσ` head is not needed: a deterministic
//!    policy flies the mean);
//! 4. the squash of [`ActionSquash`], in f64 as [`ActionSquash::apply`]: none (`a = u`), clip
//!    (`a = clamp(u, low, high)`) or tanh (`a = low + (tanh u + 1)·½·(high − low)`).
//!
//! The only free text in the generated files is the `origin` the caller names (the checkpoint's
//! file name, its env kind and step): it goes through [`plain_text`] first, so a file name or a
//! forged checkpoint cannot end the C comment it sits in, splice lines or reach a doc string
//! with control characters or markup.

pub mod c;
pub mod onnx;

use crate::policy::obs_norm::{OBS_CLIP, OBS_VAR_EPS};
use crate::policy::{ActionSquash, Activation, Policy};

/// `s` reduced to characters that are inert in a C comment, a protobuf doc string and HTML:
/// ASCII letters, digits, space and `._-+=,:;()[]#@%~/` are kept, any other character becomes
/// `_`. Without `*` nothing closes or opens a comment, without `\` and `?` no line splice or
/// `??/` trigraph joins lines, without control characters the text stays on its line, and
/// without `<`, `&` and quotes no markup or string literal starts.
pub fn plain_text(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || " ._-+=,:;()[]#@%~/".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// One dense layer `y = act(W x + b)` of the exported actor.
#[derive(Clone, Debug, PartialEq)]
pub struct DenseLayer {
    /// Input width.
    pub in_dim: usize,
    /// Output width.
    pub out_dim: usize,
    /// `W [out × in]`, row-major (row `o` holds the weights into output `o`).
    pub weight: Vec<f32>,
    /// `b [out]`.
    pub bias: Vec<f32>,
    /// Activation after the affine map (identity for the mean head).
    pub activation: Activation,
}

/// Frozen observation normalisation `x̂ = clip((x − mean)/std, −clip, clip)` (f64).
#[derive(Clone, Debug, PartialEq)]
pub struct ObsNormalizer {
    /// Running mean per dimension.
    pub mean: Vec<f64>,
    /// `√(σ² + 10⁻⁸)` per dimension.
    pub std: Vec<f64>,
    /// The clip bound (10).
    pub clip: f64,
}

/// The deterministic actor of a [`Policy`]: what both export formats write.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportedPolicy {
    /// Observation length N.
    pub obs_dim: usize,
    /// Action length M.
    pub action_dim: usize,
    /// Normalisation applied to the observation first, if the policy was trained with it.
    pub obs_norm: Option<ObsNormalizer>,
    /// Trunk layers, then the mean head (identity activation, `M` outputs).
    pub layers: Vec<DenseLayer>,
    /// Mean → env action map.
    pub squash: ActionSquash,
}

impl ExportedPolicy {
    /// Read the deterministic actor out of `policy`: the trunk layers as they are, the mean rows
    /// of the head (the first `M` rows of the fused `μ`/`logσ` layer when `logσ` is
    /// state-dependent, the whole head otherwise).
    pub fn from_policy(policy: &Policy) -> Self {
        let net = &policy.net;
        let params = &net.params;
        let na = net.action_dim();
        let layers = net.actor().layers();
        let last = layers.len() - 1;
        let layers = layers
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let out_dim = if i == last { na } else { l.out_dim };
                DenseLayer {
                    in_dim: l.in_dim,
                    out_dim,
                    weight: params[l.weight..l.weight + out_dim * l.in_dim].to_vec(),
                    bias: params[l.bias..l.bias + out_dim].to_vec(),
                    activation: l.activation,
                }
            })
            .collect();
        let obs_norm = policy.obs_norm.as_ref().map(|s| ObsNormalizer {
            mean: s.mean.clone(),
            std: s.var.iter().map(|v| (v + OBS_VAR_EPS).sqrt()).collect(),
            clip: OBS_CLIP,
        });
        ExportedPolicy {
            obs_dim: net.obs_dim(),
            action_dim: na,
            obs_norm,
            layers,
            squash: policy.squash.clone(),
        }
    }

    /// Number of weights and biases (f32) in the exported layers.
    pub fn num_weights(&self) -> usize {
        self.layers.iter().map(|l| l.weight.len() + l.bias.len()).sum()
    }

    /// Bytes of constant data: the f32 layers plus the f64 normalisation and squash bounds.
    pub fn constant_bytes(&self) -> usize {
        let norm = self.obs_norm.as_ref().map_or(0, |n| 2 * n.mean.len());
        let bounds = match &self.squash {
            ActionSquash::None => 0,
            ActionSquash::Clip { .. } | ActionSquash::Tanh { .. } => 2 * self.action_dim,
        };
        4 * self.num_weights() + 8 * (norm + bounds)
    }

    /// Widest layer output (the scratch buffers of the C function).
    pub fn max_width(&self) -> usize {
        self.layers.iter().map(|l| l.out_dim).max().unwrap_or(0)
    }

    /// A one-line description: sizes, activation, normalisation and squash.
    pub fn describe(&self) -> String {
        let widths: Vec<String> = std::iter::once(self.obs_dim)
            .chain(self.layers.iter().map(|l| l.out_dim))
            .map(|w| w.to_string())
            .collect();
        let act = match self.layers.first().map(|l| l.activation) {
            _ if self.layers.len() < 2 => "no hidden layer",
            Some(Activation::Relu) => "relu",
            Some(Activation::Tanh) => "tanh",
            _ => "identity",
        };
        let squash = match &self.squash {
            ActionSquash::None => "none",
            ActionSquash::Clip { .. } => "clip",
            ActionSquash::Tanh { .. } => "tanh",
        };
        format!(
            "{} ({act}), observation normalisation {}, squash {squash}",
            widths.join(" -> "),
            if self.obs_norm.is_some() { "on" } else { "off" }
        )
    }
}
