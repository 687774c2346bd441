//! Reinforcement-learning environments (docs/environments.md) and their vectorised form.
//!
//! Four environments share one implementation, [`WaypointEnv`], generic over the vehicle:
//! [`Quadrotor3d`] (Crazyflie, 21 observations, 4 actions), the office track (a [`Quadrotor3d`]
//! configured by [`EnvConfig::office`]), [`Vtol2d`] (ETH tailsitter in the x–z plane, 11
//! observations, 2 actions) and [`Vtol3d`] (the tailsitter in 3D with its wing, 21 observations,
//! 2 rotor thrusts and 2 flap angles). Build them from an [`EnvConfig`] with [`make_env`] (one env,
//! Gymnasium-style [`Environment`]) or [`make_vec_env`] (N envs with auto-reset,
//! [`VecEnvironment`]).

pub mod choice;
pub mod config;
pub mod controller;
pub mod course;
pub mod environment;
pub mod flight;
pub mod kind;
pub mod observation;
pub mod perturb;
pub mod quadrotor3d;
pub mod reference_starts;
pub mod reward;
pub mod termination;
pub mod throughput;
pub mod transition;
pub mod vec;
pub mod vehicle;
pub mod vtol2d;
pub mod vtol3d;
pub mod waypoint_env;

pub use choice::EnvChoice;
pub use config::{EnvConfig, NextNextAfterLast, Phase, PhaseParams};
pub use controller::{Controller, HoverController, RandomController};
pub use environment::{BoxSpace, EnvSpec, Environment, Step, StepInfo};
pub use kind::EnvKind;
pub use quadrotor3d::{Quadrotor, Quadrotor3d};
pub use termination::EndReason;
pub use vec::waypoint::{env_rng, AutoReset, VecEnv, MIN_ENVS_PER_THREAD};
pub use vec::{EpisodeSummary, VecEnvironment};
pub use vehicle::Vehicle;
pub use vtol2d::{PlanarTailsitter, Vtol2d};
pub use vtol3d::{Tailsitter, Vtol3d};
pub use waypoint_env::{StepOutcome, WaypointEnv};

use crate::error::Result;

/// One environment of `cfg` (call [`Environment::reset`] before stepping).
pub fn make_env(cfg: &EnvConfig) -> Result<Box<dyn Environment + Send>> {
    Ok(match cfg.env {
        EnvKind::Quadrotor3d | EnvKind::Office => Box::new(Quadrotor3d::new(cfg)?),
        EnvKind::Vtol2d => Box::new(Vtol2d::new(cfg)?),
        EnvKind::Vtol3d => Box::new(Vtol3d::new(cfg)?),
    })
}

/// `n_envs` environments of `cfg` with auto-reset; env i draws from stream i of `seed`
/// ([`env_rng`]), so results do not depend on `threads`. `threads` is an upper bound: at most
/// `n_envs / MIN_ENVS_PER_THREAD` threads are used (at least one), because below that a thread
/// costs more than it saves (`docs/performance.md`). [`VecEnv::new`] takes the count literally.
pub fn make_vec_env(
    cfg: &EnvConfig,
    n_envs: usize,
    seed: u64,
    threads: usize,
) -> Result<Box<dyn VecEnvironment + Send>> {
    let threads = threads.min(n_envs / MIN_ENVS_PER_THREAD).max(1);
    Ok(match cfg.env {
        EnvKind::Quadrotor3d | EnvKind::Office => {
            Box::new(VecEnv::<quadrotor3d::Quadrotor>::new(cfg, n_envs, seed, threads)?)
        }
        EnvKind::Vtol2d => Box::new(VecEnv::<vtol2d::PlanarTailsitter>::new(
            cfg, n_envs, seed, threads,
        )?),
        EnvKind::Vtol3d => Box::new(VecEnv::<vtol3d::Tailsitter>::new(cfg, n_envs, seed, threads)?),
    })
}
