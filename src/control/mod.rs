//! Classical controllers: Flyonic's port of the Crazyflie firmware's cascaded PID controller
//! (`docs/controller.md`), the baseline the learned policies are compared with
//! (`results/baselines/README.md`).
//!
//! [`pid`] (one loop) → [`euler`] (ZYX angles) → [`mixing`] (power distribution) →
//! [`crazyflie_cascade`] (the cascade) → [`waypoint_follower`] (flying the envs) → [`tune`]
//! (the seeded gain search); [`preset`] names the set-ups.

pub mod crazyflie_cascade;
pub mod euler;
pub mod mixing;
pub mod pid;
pub mod preset;
pub mod tune;
pub mod waypoint_follower;

pub use crazyflie_cascade::{CascadeParams, CrazyflieCascade, RateFeedback};
pub use pid::{Pid, PidGains};
pub use preset::PidPreset;
pub use waypoint_follower::{fly_episodes, PidController};
