//! Reinforcement-learning environments (spec §6) and their vectorised form.

pub mod vector;

pub use vector::{EpisodeSummary, VecEnvironment};
