//! Split times: the instant a flight reached each target, and the comparison with a reference
//! flight of the same course, segment by segment (docs/training.md, "Split times").
//!
//! From a flight's samples `(t_j, reached_j, speed_j)`, with `reached` the number of targets
//! reached so far (the start counts as the first), target `k` (1-based, start = 1) is reached at
//!
//! ```text
//! t_k = t_j  for the first j with reached_j ≥ k,        v_k = speed_j
//! Δt_k = t_k − t_{k−1}                                   (the segment into target k, k ≥ 2)
//! ```
//!
//! Against a reference `t'_k`: the segment loss `Δt_k − Δt'_k` and the cumulative loss
//! `t_k − t'_k`, for the targets both reached. Two targets reached in one step share the instant.

use crate::{Error, Result};
use std::fmt::Write as _;

/// One reached target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Split {
    /// Target number, 1-based (1 is the start).
    pub target: usize,
    /// Time it was reached \[s\].
    pub t: f64,
    /// Speed at that instant \[m/s\], if the flight records it.
    pub speed: Option<f64>,
}

/// The split times of one flight (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Splits {
    /// Reached targets in order, the start first.
    pub splits: Vec<Split>,
}

impl Splits {
    /// Splits from parallel samples: time (strictly increasing), targets reached so far, and
    /// optionally speed (same length). `what` names the flight in errors.
    pub fn from_samples(what: &str, t: &[f64], reached: &[usize], speed: Option<&[f64]>) -> Result<Self> {
        if t.len() != reached.len() || speed.is_some_and(|s| s.len() != t.len()) {
            return Err(Error::invalid(
                format!("{what}: samples"),
                format!("{} times, {} reached counts", t.len(), reached.len()),
                "need one time, one reached count (and one speed) per sample",
            ));
        }
        if let Some(j) = reached.windows(2).position(|w| w[1] < w[0]) {
            return Err(Error::invalid(
                format!("{what}: reached at sample {}", j + 1),
                format!("{} after {}", reached[j + 1], reached[j]),
                "the count of targets reached never decreases",
            ));
        }
        let mut splits = Vec::new();
        for (j, &r) in reached.iter().enumerate() {
            while splits.len() < r {
                splits.push(Split {
                    target: splits.len() + 1,
                    t: t[j],
                    speed: speed.map(|s| s[j]),
                });
            }
        }
        Ok(Splits { splits })
    }

    /// The time of the segment into each reached target after the start: `Δt_k`, k = 2, 3, ….
    pub fn segment_times(&self) -> Vec<f64> {
        self.splits.windows(2).map(|w| w[1].t - w[0].t).collect()
    }

    /// CSV with the header `target,t,segment_t,speed` and, with a reference,
    /// `reference_t,reference_segment_t,reference_speed,segment_loss,cumulative_loss` (empty cells where the
    /// reference did not reach the target or where a value does not exist).
    pub fn to_csv(&self, reference: Option<&Splits>) -> String {
        let mut s = String::from("target,t,segment_t,speed");
        if reference.is_some() {
            s.push_str(",reference_t,reference_segment_t,reference_speed,segment_loss,cumulative_loss");
        }
        s.push('\n');
        for row in self.rows(reference) {
            let cells = [
                Some(row.target as f64),
                Some(row.t),
                row.segment,
                row.speed,
                row.reference_t,
                row.reference_segment,
                row.reference_speed,
                row.segment_loss(),
                row.cumulative_loss(),
            ];
            let n = if reference.is_some() { cells.len() } else { 4 };
            let text: Vec<String> = cells[..n]
                .iter()
                .map(|c| c.map_or(String::new(), |v| format!("{v}")))
                .collect();
            let _ = writeln!(s, "{}", text.join(","));
        }
        s
    }

    /// A table for the terminal: one line per target (milliseconds, speed in m/s).
    pub fn table(&self, reference: Option<&Splits>) -> String {
        let ms = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{:.0}", v * 1e3));
        // `+ 0.0` turns a rounded −0 into +0.
        let signed =
            |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{:+.0}", (v * 1e3).round() + 0.0));
        let speed = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.2}"));
        let mut s = String::from("target   t [ms]  segment [ms]  speed [m/s]");
        if reference.is_some() {
            s.push_str("  reference [ms]  ref segment [ms]  ref speed [m/s]  segment loss [ms]  cumulative loss [ms]");
        }
        s.push('\n');
        for row in self.rows(reference) {
            let _ = write!(
                s,
                "{:>6}  {:>7}  {:>12}  {:>11}",
                row.target,
                ms(Some(row.t)),
                ms(row.segment),
                speed(row.speed),
            );
            if reference.is_some() {
                let _ = write!(
                    s,
                    "  {:>14}  {:>16}  {:>15}  {:>17}  {:>20}",
                    ms(row.reference_t),
                    ms(row.reference_segment),
                    speed(row.reference_speed),
                    signed(row.segment_loss()),
                    signed(row.cumulative_loss()),
                );
            }
            s.push('\n');
        }
        s
    }

    fn rows(&self, reference: Option<&Splits>) -> Vec<Row> {
        let reference_t = |k: usize| reference.and_then(|r| r.splits.get(k)).map(|s| s.t);
        let reference_speed = |k: usize| reference.and_then(|r| r.splits.get(k)).and_then(|s| s.speed);
        self.splits
            .iter()
            .enumerate()
            .map(|(k, sp)| Row {
                target: sp.target,
                t: sp.t,
                segment: k.checked_sub(1).map(|p| sp.t - self.splits[p].t),
                speed: sp.speed,
                reference_t: reference_t(k),
                reference_speed: reference_speed(k),
                reference_segment: k
                    .checked_sub(1)
                    .and_then(|p| Some(reference_t(k)? - reference_t(p)?)),
            })
            .collect()
    }
}

struct Row {
    target: usize,
    t: f64,
    segment: Option<f64>,
    speed: Option<f64>,
    reference_t: Option<f64>,
    reference_segment: Option<f64>,
    reference_speed: Option<f64>,
}

impl Row {
    fn segment_loss(&self) -> Option<f64> {
        Some(self.segment? - self.reference_segment?)
    }

    fn cumulative_loss(&self) -> Option<f64> {
        Some(self.t - self.reference_t?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_by_hand() {
        // Five samples at Δt = 0.5: the start, target 2 at t = 1.0, targets 3 and 4 in one step.
        let t = [0.0, 0.5, 1.0, 1.5, 2.0];
        let reached = [1, 1, 2, 2, 4];
        let speed = [0.0, 1.0, 2.0, 3.0, 4.0];
        let s = Splits::from_samples("flight", &t, &reached, Some(&speed)).unwrap();
        let got: Vec<(usize, f64, Option<f64>)> = s.splits.iter().map(|x| (x.target, x.t, x.speed)).collect();
        assert_eq!(
            got,
            vec![
                (1, 0.0, Some(0.0)),
                (2, 1.0, Some(2.0)),
                (3, 2.0, Some(4.0)),
                (4, 2.0, Some(4.0))
            ]
        );
        assert_eq!(s.segment_times(), vec![1.0, 1.0, 0.0]);
        // Reference: target 2 at 0.5, target 3 at 1.5, target 4 never.
        let r = Splits::from_samples("reference", &[0.0, 0.5, 1.0, 1.5], &[1, 2, 2, 3], None).unwrap();
        assert_eq!(
            s.to_csv(Some(&r)),
            "target,t,segment_t,speed,reference_t,reference_segment_t,reference_speed,segment_loss,cumulative_loss\n\
             1,0,,0,0,,,,0\n\
             2,1,1,2,0.5,0.5,,0.5,0.5\n\
             3,2,1,4,1.5,1,,0,0.5\n\
             4,2,0,4,,,,,\n"
        );
        assert_eq!(s.to_csv(None).lines().next(), Some("target,t,segment_t,speed"));
        let table = s.table(Some(&r));
        assert!(table.lines().nth(2).unwrap().contains("+500"), "{table}");
        // Equal segments print +0.
        assert!(table.lines().nth(3).unwrap().contains(" +0 "), "{table}");
        assert!(!table.contains("-0"), "{table}");
        // A loss that rounds to zero from below prints +0 too.
        let a = Splits::from_samples("a", &[0.0, 0.525], &[1, 2], None).unwrap();
        let b = Splits::from_samples("b", &[0.0, 0.5250001], &[1, 2], None).unwrap();
        assert!(!a.table(Some(&b)).contains("-0"), "{}", a.table(Some(&b)));
    }

    #[test]
    fn bad_samples_name_the_flight() {
        let e = Splits::from_samples("lap.csv", &[0.0, 1.0], &[2, 1], None).unwrap_err();
        assert!(e.to_string().contains("lap.csv: reached at sample 1"), "{e}");
        let e = Splits::from_samples("lap.csv", &[0.0], &[1, 1], None).unwrap_err();
        assert!(e.to_string().contains("lap.csv: samples"), "{e}");
    }
}
