//! Reference-state initialisation (env config key `reference_starts`, a training device, off by
//! default; docs/environments.md, Reference starts): some resets start from a state of a recorded
//! lap of the env's fixed course instead of the configured start, so that a learner sees, from its
//! first update on, the states of a lap faster than its own and what they are worth.
//!
//! The lap is given by its actions only. At construction the env replays them from its own start,
//! through its own step, and keeps the state before each step; a reset drawn to use the lap takes
//! one of these states, uniformly, with its targets reached, progress and time. The states are thus
//! exactly those the env flies under those actions, whatever file recorded them.

use crate::error::{Error, Result};
use crate::sim::integrate::RigidBodyState;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The `reference_starts` table of an env config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceStarts {
    /// CSV file of the lap, one row per step, with a header: the action applied in that step in
    /// the columns `action1_next`, `action2_next`, … (the format of
    /// `tests/data/office_min_time_lap.csv`) or `action_0`, `action_1`, … (the `trajectory.csv` of
    /// `flyonic fly`). Rows after the one whose step completes the course are ignored (they may
    /// hold `nan`, as the last row of a lap does: no action follows it). A relative path is taken
    /// from the working directory.
    pub actions: String,
    /// Probability that a reset starts from a lap state, drawn from the env's RNG stream at each
    /// reset, in (0, 1].
    pub probability: f64,
}

/// One state of the replayed lap: what a reset restores.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LapState {
    /// The body state before the step (its `t` = steps·Δt).
    pub body: RigidBodyState,
    /// Index of the current target (targets `< next` are reached).
    pub next: usize,
    /// Progress along the path \[m\].
    pub progress: f64,
    /// Steps flown from the start.
    pub steps: usize,
}

impl ReferenceStarts {
    /// Check `probability` and that `actions` names a file (read when the env is built).
    pub fn validate(&self, field: &str) -> Result<()> {
        if !(self.probability > 0.0 && self.probability <= 1.0) {
            return Err(Error::invalid(
                format!("{field}.probability"),
                self.probability,
                "must be in (0, 1]",
            ));
        }
        check_lap_file(field, &self.actions)
    }

    /// Read the lap's actions, `action_dim` per row.
    pub fn read_actions(&self, action_dim: usize, field: &str) -> Result<Vec<Vec<f64>>> {
        read_lap_actions(&self.actions, action_dim, field)
    }
}

/// `{field}.actions = file` must name a lap CSV (it is read later, by [`read_lap_actions`]).
pub fn check_lap_file(field: &str, file: &str) -> Result<()> {
    if file.trim().is_empty() {
        return Err(Error::invalid(
            format!("{field}.actions"),
            "\"\"",
            "must name a CSV file of the lap's actions",
        ));
    }
    Ok(())
}

/// Read the actions of the lap CSV `file` ([`parse_actions`]), `action_dim` per row; errors are
/// named `{field}.actions`.
pub fn read_lap_actions(file: &str, action_dim: usize, field: &str) -> Result<Vec<Vec<f64>>> {
    let path = Path::new(file);
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_actions(&text, action_dim)
        .map_err(|why| Error::invalid(format!("{field}.actions"), format!("\"{file}\""), why))
}

/// The action columns of a lap CSV (see [`ReferenceStarts::actions`]): numbers, `nan` allowed
/// (the replay refuses a non-finite action it would apply); the error says what is wrong and where.
pub fn parse_actions(text: &str, action_dim: usize) -> std::result::Result<Vec<Vec<f64>>, String> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err("the file is empty: expected a header row".into());
    };
    let header: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |names: &dyn Fn(usize) -> String| -> Option<Vec<usize>> {
        (0..action_dim)
            .map(|i| header.iter().position(|h| *h == names(i)))
            .collect()
    };
    let cols = find(&|i| format!("action{}_next", i + 1))
        .or_else(|| find(&|i| format!("action_{i}")))
        .ok_or_else(|| {
            format!(
                "the header must name {action_dim} action columns, action1_next…action{action_dim}_next \
                 or action_0…action_{}",
                action_dim - 1
            )
        })?;
    let mut rows = Vec::new();
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let row = cols
            .iter()
            .map(|&c| {
                let cell = cells.get(c).copied().unwrap_or("");
                cell.parse::<f64>().map_err(|_| {
                    format!(
                        "line {}: column `{}` = {cell:?} is not a number",
                        n + 1,
                        header[c]
                    )
                })
            })
            .collect::<std::result::Result<Vec<f64>, String>>()?;
        rows.push(row);
    }
    if rows.is_empty() {
        return Err("the file holds a header but no action rows".into());
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_column_conventions_are_read_and_bad_cells_are_named() {
        let a = parse_actions("step,action1_next,action2_next\n0,1.5,2\n1,0,0.25\n", 2).unwrap();
        assert_eq!(a, vec![vec![1.5, 2.0], vec![0.0, 0.25]]);
        let b = parse_actions("t,action_1,action_0\n0,2,1\n", 2).unwrap();
        assert_eq!(b, vec![vec![1.0, 2.0]]);
        assert!(parse_actions("action_0,action_1\n1,nan\n", 2).unwrap()[0][1].is_nan());
        let e = parse_actions("action_0,action_1\n1,x\n", 2).unwrap_err();
        assert!(e.contains("line 2") && e.contains("action_1"), "{e}");
        let e = parse_actions("x,y\n1,2\n", 2).unwrap_err();
        assert!(e.contains("action1_next"), "{e}");
        assert!(parse_actions("action_0\n", 1)
            .unwrap_err()
            .contains("no action rows"));
        let bad = ReferenceStarts {
            actions: "lap.csv".into(),
            probability: 1.5,
        };
        let e = bad.validate("reference_starts").unwrap_err().to_string();
        assert!(
            e.contains("reference_starts.probability") && e.contains("1.5"),
            "{e}"
        );
    }
}
