//! Checkpoints: one safetensors file with everything needed to act, to warm-start and to resume.
//!
//! Tensors (little-endian, PyTorch names and `[out, in]` layout, so
//! `safetensors.torch.load_file(path)` gives a state dict whose `actor.*` / `critic.*` entries
//! load into `nn.Linear` layers directly):
//! * the weights, F32: `actor.trunk.{i}.weight|bias`, `actor.mu.weight|bias`,
//!   `actor.log_std.weight|bias` (or `actor.log_std`), `critic.trunk.{i}.weight|bias`,
//!   `critic.out.weight|bias`;
//! * ADAM moments, F32: `optimizer.exp_avg.<name>`, `optimizer.exp_avg_sq.<name>` (PyTorch's names);
//! * observation statistics, F64: `obs_norm.mean`, `obs_norm.var` (if used), and a privileged
//!   critic's course statistics `critic_norm.mean`, `critic_norm.var` (with `policy.critic_course`);
//! * the rollout in progress: `rollout.obs`, `rollout.actions`, `rollout.log_probs` (F32),
//!   `rollout.critic_obs` (F32, a privileged critic's inputs),
//!   `rollout.rewards` (F64), `rollout.dones` (U8), and the current observations `env.obs` (F64).
//!
//! The safetensors metadata holds `format`, `env`, `step` as plain strings and `flyonic`: a JSON
//! [`CheckpointMeta`] with the full training config (TOML text), counters, ADAM's scalars, the
//! RNG states, the environments' saved state (if they can save it) and the run's bookkeeping.
//!
//! The metadata key `checksum` (`fnv1a64:<16 hex digits>`) is a 64-bit FNV-1a hash over every
//! tensor (name, dtype, shape and bytes, in name order) and every other metadata entry (key and
//! value, in key order), each field length-prefixed. [`Checkpoint::read`] refuses a file whose
//! hash differs: each FNV-1a step is a bijection of the hash state for a given byte, so any
//! single changed byte changes the hash. Checkpoints written before the key existed load without
//! the check.
//!
//! On load `env_kind` must be one of [`crate::env::choice::ENV_KINDS`] (an allow-list: the kind
//! is written into exported C, ONNX and flight files), every tensor must hold finite numbers
//! (weights, ADAM moments, observation statistics, the rollout, the current observations) and
//! ADAM's scalars must be in range; the error names the file and the tensor. Sizes declared by the
//! embedded config are checked against the file before a network is built, so a damaged config
//! cannot make `eval` or `fly` allocate a huge network.
//!
//! Files are written atomically ([`crate::io::write_atomic`]), so a crash or Ctrl-C never leaves a
//! half-written checkpoint.

pub mod format;
pub mod policy_only;
pub mod reader;

pub use format::{AdamMeta, CheckpointMeta, CHECKSUM_ALGORITHM, CHECKSUM_KEY, FORMAT, VERSION};
pub use reader::{load_policy, Checkpoint, LoadedPolicy};
