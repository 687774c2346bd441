//! PPO training (spec §7): configuration, rollouts, the update, evaluation, checkpoints and
//! metrics.

pub mod checkpoint;
pub mod config;
pub mod course_env;
pub mod env_factory;
pub mod evaluate;
pub mod learner;
pub mod metrics;
pub mod ppo;
pub mod rollout;
pub mod toy_env;

pub use config::TrainConfig;
pub use env_factory::EnvChoice;
