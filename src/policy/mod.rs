//! Policy networks for PPO (docs/training.md): MLPs with hand-written forward and backward passes
//! over batches, the diagonal Gaussian policy, ADAM as in Flux 0.12 and global-norm clipping.
//!
//! Reading order: [`scalar`] (f32/f64 and the GEMM calls) → [`mlp`] → [`actor_critic`] →
//! [`gaussian`] → [`acting`] (observations → actions) → [`adam`], [`clip`], [`obs_norm`].
//!
//! Why by hand and not a framework: the networks are three dense layers; the whole backward
//! pass is twelve lines over `matrixmultiply`'s GEMM (pure Rust, no system BLAS, AVX2/AVX-512
//! kernels picked at run time), with every buffer allocated once. A framework (candle, burn,
//! tch) would add a large dependency, per-op allocation and dispatch overhead that dominates at
//! these sizes, and (tch) a libtorch install. Speed on the paper's 3D networks is measured in
//! `docs/performance.md`.

pub mod acting;
pub mod actor_critic;
pub mod adam;
pub mod clip;
pub mod gaussian;
pub mod mlp;
pub mod obs_norm;
pub mod scalar;
pub mod streams;

pub use acting::{Acting, ActionSquash, Policy};
pub use actor_critic::{ActorCritic, ActorCriticSpec, LogStdMode, TensorInfo};
pub use adam::Adam;
pub use clip::clip_global_norm;
pub use mlp::{Activation, Mlp, MlpWorkspace};
pub use obs_norm::RunningMeanStd;
pub use scalar::Real;
