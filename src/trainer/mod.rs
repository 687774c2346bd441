//! PPO training (docs/training.md): configuration, rollouts, the update, evaluation, checkpoints and
//! metrics.

pub mod bench;
pub mod checkpoint;
pub mod config;
pub mod controller;
pub mod course_env;
pub mod curriculum;
pub mod env_factory;
pub mod evaluate;
pub mod imitation;
pub mod learner;
pub mod metrics;
pub mod ppo;
pub mod progress;
pub mod rollout;
pub mod run;
pub mod tensorboard;
pub mod toy_env;
pub mod warm_start;

pub use bench::{bench_networks, bench_training, BenchOptions, BenchReport, NetBenchReport};
pub use checkpoint::{load_policy, LoadedPolicy};
pub use config::TrainConfig;
pub use controller::PolicyController;
pub use env_factory::EnvChoice;
pub use run::{train, Silent, TrainObserver, TrainOptions, TrainSummary};
