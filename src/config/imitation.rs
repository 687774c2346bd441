//! The `[imitation]` table: demonstration-augmented PPO (off by default; docs/training.md). The
//! demonstration itself and its loss belong to the trainer.

use crate::env::reference_starts::check_lap_file;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The `[imitation]` table of a training config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImitationConfig {
    /// CSV of the lap's actions, in the format of `reference_starts.actions`
    /// (docs/environments.md, Reference starts); a relative path is taken from the working
    /// directory.
    pub actions: String,
    /// Weight of the imitation term at the first update, ≥ 0.
    pub weight: f64,
    /// Factor of the weight per update, in (0, 1] (1: constant).
    pub decay: f64,
}

impl ImitationConfig {
    /// Check the values (the file is read when the learner is built).
    pub fn validate(&self) -> Result<()> {
        if !(self.weight.is_finite() && self.weight >= 0.0) {
            return Err(Error::invalid(
                "imitation.weight",
                self.weight,
                "must be finite and >= 0",
            ));
        }
        if !(self.decay > 0.0 && self.decay <= 1.0) {
            return Err(Error::invalid("imitation.decay", self.decay, "must be in (0, 1]"));
        }
        check_lap_file("imitation", &self.actions)
    }

    /// The weight of update `u` (0-based): `weight · decay^u`.
    pub fn weight_at(&self, update: u64) -> f64 {
        self.weight * self.decay.powf(update as f64)
    }
}
