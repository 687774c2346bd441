//! PPO training (spec §7): configuration, rollouts, the update, evaluation, checkpoints and
//! metrics.

pub mod config;
pub mod ppo;
pub mod rollout;

pub use config::TrainConfig;
