//! flyonic-rs: a native Rust port of the Flyonic drone simulator (TUM), the environments of
//! *"Time-optimal Flying a VTOL Drone"* and PPO training for them.
//!
//! The folders are layers, each using only the ones below it (docs/architecture.md): [`io`]
//! (atomic writes, numbers as text) → [`sim`] (parameters, models, integrators, paths) →
//! [`env`](mod@env) (the RL environments and their vector form) → [`policy`] (networks, acting,
//! RNG streams) → [`config`] (the training config and its run plan) → [`checkpoint`] (format and
//! reader) → [`control`] (the PID baseline), [`plan`] (the point-mass reference) → [`eval`] (the
//! evaluation protocol) → [`train`] (PPO and the run loop) → [`parity`] (the case format and the
//! jlrs bridge) → [`plot`], [`view`], [`export`] → `cli` (the `flyonic` binary).
//!
//! Frames and names: `_w` = world frame W (z up), `_b` = body frame B. `x_w` position in W,
//! `v_b` velocity in B, `r_w` rotation matrix whose columns are the body axes in W
//! (`v_w = r_w · v_b`), `omega_b` body angular velocity in B. See `docs/frames.md`.

pub mod checkpoint;
pub mod config;
pub mod control;
pub mod env;
pub mod error;
pub mod eval;
pub mod export;
pub mod io;
pub mod parity;
pub mod plan;
pub mod plot;
pub mod policy;
pub mod sim;
pub mod train;
pub mod view;

pub use error::{Error, Result};

/// A 3-vector of f64 (positions, velocities, forces, torques).
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 3×3 f64 matrix (rotations, inertia tensors).
pub type Mat3 = nalgebra::Matrix3<f64>;
