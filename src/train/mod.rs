//! PPO training (docs/training.md): configuration, rollouts, the update, evaluation, checkpoints and
//! metrics.

pub mod curriculum;
pub mod imitation;
pub mod learner;
pub mod learner_checkpoint;
pub mod metrics;
pub mod ppo;
pub mod rollout_buffer;
pub mod run;
pub mod tensorboard;
pub mod throughput;
pub mod time_to_fly;
pub mod warm_start;

pub use run::{train, Silent, TrainObserver, TrainOptions, TrainSummary};
