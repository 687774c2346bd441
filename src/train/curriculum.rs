//! Where a run stands in its curriculum (the phases themselves are config, [`crate::config::curriculum`]):
//! the current phase, the steps at which each phase began, and the success streak of a `success`
//! advance rule. Saved in the checkpoint's run bookkeeping, so a resumed run continues its phase.

use crate::config::curriculum::Advance;
use crate::config::TrainConfig;
use serde::{Deserialize, Serialize};

/// Where a run stands in its curriculum; saved in the checkpoint's run bookkeeping.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CurriculumState {
    /// Index of the current phase (0-based).
    pub phase: usize,
    /// Its name.
    pub name: String,
    /// The vector step at which each phase so far began (`starts[0] = 0`).
    pub starts: Vec<u64>,
    /// Evaluations of the current phase in a row that met its `success` threshold.
    pub streak: u32,
    /// The last phase's rule was met: the run is over.
    pub complete: bool,
}

impl CurriculumState {
    /// The state at the start of a run.
    pub fn first(cfg: &TrainConfig) -> Option<Self> {
        let first = cfg.phases().first()?;
        Some(CurriculumState {
            phase: 0,
            name: first.name.clone(),
            starts: vec![0],
            streak: 0,
            complete: false,
        })
    }

    /// The vector step at which the current phase began.
    pub fn start(&self) -> u64 {
        self.starts.last().copied().unwrap_or(0)
    }

    /// Count an evaluation of the current phase: the streak grows when the success rate meets
    /// the rule's threshold and restarts from 0 when it does not.
    pub fn record_eval(&mut self, rule: Advance, success_rate: f64) {
        if let Advance::Success { rate, .. } = rule {
            self.streak = if success_rate >= rate { self.streak + 1 } else { 0 };
        }
    }

    /// Whether the current phase is over at vector step `step` under `rule`.
    pub fn phase_over(&self, rule: Advance, step: u64) -> bool {
        let done = step - self.start();
        match rule {
            Advance::Steps(n) => done >= n,
            Advance::Success {
                evaluations,
                max_steps,
                ..
            } => self.streak >= evaluations || max_steps.is_some_and(|m| done >= m),
            Advance::Never => false,
        }
    }

    /// Move on to phase `k` of `cfg`, starting at `step`.
    pub fn enter(&mut self, cfg: &TrainConfig, k: usize, step: u64) {
        self.phase = k;
        self.name = cfg.phases()[k].name.clone();
        self.starts.push(step);
        self.streak = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_advance_rules() {
        let mut s = CurriculumState {
            starts: vec![0, 100],
            ..Default::default()
        };
        assert!(!s.phase_over(Advance::Steps(50), 149) && s.phase_over(Advance::Steps(50), 150));
        assert!(!s.phase_over(Advance::Never, u64::MAX / 2));
        let rule = Advance::Success {
            rate: 0.9,
            evaluations: 2,
            max_steps: Some(1000),
        };
        // 0.95, 0.85 (streak broken), 0.9 (= the threshold counts), 1.0 → over after the fourth.
        for (rate, streak, over) in [
            (0.95, 1, false),
            (0.85, 0, false),
            (0.9, 1, false),
            (1.0, 2, true),
        ] {
            s.record_eval(rule, rate);
            assert_eq!((s.streak, s.phase_over(rule, 200)), (streak, over));
        }
        s.streak = 0;
        assert!(
            !s.phase_over(rule, 1099) && s.phase_over(rule, 1100),
            "max_steps of the phase"
        );
        // A steps rule ignores evaluations.
        s.record_eval(Advance::Steps(5), 1.0);
        assert_eq!(s.streak, 0);
    }
}
