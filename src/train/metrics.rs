//! Metrics as CSV: `train.csv` (one row per PPO update) and `eval.csv` (one row per evaluation).
//!
//! Every value is a deterministic function of the config and seed (no wall-clock column), and
//! numbers are written in Rust's shortest round-trip form (`NaN` for "no value"), so two runs with
//! the same config, seed and build give byte-identical files. On `--resume` the rows after the
//! checkpoint's step are dropped before appending.

use crate::eval::protocol::EvalMetrics;
use crate::train::ppo::UpdateStats;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Columns of `train.csv`.
pub const TRAIN_HEADER: &[&str] = &[
    "step",
    "transitions",
    "update",
    "episodes",
    "episode_return",
    "episode_length",
    "episode_success_rate",
    "loss",
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
    "clip_frac",
    "explained_variance",
    "grad_norm",
    "lr",
    "value_mean",
    "advantage_mean",
];

/// Columns of `eval.csv`.
pub const EVAL_HEADER: &[&str] = &[
    "step",
    "transitions",
    "episodes",
    "success_rate",
    "avg_velocity",
    "avg_completion_time",
    "best_completion_time",
    "mean_return",
    "mean_length",
];

/// Columns appended to both files in a run with a curriculum (docs/training.md): the phase's
/// index (0-based) and name. Runs without one write no such columns, so their files and readers
/// stay as they were.
pub const PHASE_COLUMNS: &[&str] = &["phase", "phase_name"];

/// The columns of a file with header `base`, with [`PHASE_COLUMNS`] after them when `curriculum`.
pub fn header(base: &[&'static str], curriculum: bool) -> Vec<&'static str> {
    let extra = if curriculum { PHASE_COLUMNS } else { &[] };
    base.iter().chain(extra).copied().collect()
}

/// A number as written to CSV: [`crate::io::number_text::num`] (shortest round-trip digits, an exponent
/// for very small and very large magnitudes, `NaN` for "no value").
pub fn fmt_num(x: f64) -> String {
    crate::io::number_text::num(x)
}

/// Training episodes that ended since the last row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeAccumulator {
    /// Episodes.
    pub count: u64,
    /// Sum of returns.
    pub return_sum: f64,
    /// Sum of lengths.
    pub length_sum: f64,
    /// Successes.
    pub successes: u64,
}

impl EpisodeAccumulator {
    /// Add one episode.
    pub fn add(&mut self, e: &crate::env::EpisodeSummary) {
        self.count += 1;
        self.return_sum += e.episode_return;
        self.length_sum += e.length as f64;
        self.successes += u64::from(e.success);
    }

    fn mean(&self, s: f64) -> f64 {
        if self.count == 0 {
            f64::NAN
        } else {
            s / self.count as f64
        }
    }
}

/// One row of `train.csv`.
pub fn train_row(
    step: u64,
    transitions: u64,
    update: u64,
    ep: &EpisodeAccumulator,
    s: &UpdateStats,
) -> Vec<String> {
    let mut v = vec![
        step.to_string(),
        transitions.to_string(),
        update.to_string(),
        ep.count.to_string(),
    ];
    for x in [
        ep.mean(ep.return_sum),
        ep.mean(ep.length_sum),
        ep.mean(ep.successes as f64),
        s.loss,
        s.policy_loss,
        s.value_loss,
        s.entropy,
        s.approx_kl,
        s.clip_frac,
        s.explained_variance,
        s.grad_norm,
        s.lr,
        s.value_mean,
        s.advantage_mean,
    ] {
        v.push(fmt_num(x));
    }
    v
}

/// One row of `eval.csv`.
pub fn eval_row(step: u64, transitions: u64, m: &EvalMetrics) -> Vec<String> {
    let mut v = vec![step.to_string(), transitions.to_string(), m.episodes.to_string()];
    v.extend(m.to_array()[1..].iter().map(|&x| fmt_num(x)));
    v
}

/// An append-only CSV file with a fixed header.
pub struct CsvLog {
    path: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
    columns: usize,
}

impl CsvLog {
    /// Start a new file holding the header (an existing regular file is replaced, anything else
    /// refused: [`crate::io::write_atomic`]).
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        Self::continue_with(path, header, header.join(",") + "\n")
    }

    /// Write `text` (the header and the rows kept) atomically, then open the file to append.
    fn continue_with(path: &Path, header: &[&str], text: String) -> Result<Self> {
        crate::io::write_atomic(path, text.as_bytes())?;
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        Ok(CsvLog {
            path: path.into(),
            file: std::io::BufWriter::new(f),
            columns: header.len(),
        })
    }

    /// Continue a file after a resume: keep the header and the rows whose `step` (first column)
    /// is ≤ `max_step`, then append. A missing file is created.
    ///
    /// A last line without its newline is a write cut off after the checkpoint (the files are
    /// flushed before every checkpoint): it is dropped and returned. Any other row with the wrong
    /// number of columns or an unreadable step is refused, naming the file and line.
    pub fn resume(path: &Path, header: &[&str], max_step: u64) -> Result<(Self, Option<String>)> {
        // A FIFO would block the read; a symlink would be replaced by the write.
        crate::io::atomic::check_regular_target(path)?;
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok((Self::create(path, header)?, None))
            }
            Err(e) => return Err(Error::io(path, e)),
        };
        let (complete, torn) = match text.rfind('\n') {
            Some(i) if i + 1 < text.len() => (&text[..=i], Some(text[i + 1..].to_string())),
            Some(_) => (text.as_str(), None),
            None => ("", Some(text.clone())),
        };
        let mut lines = complete.lines();
        if lines.next() != Some(header.join(",").as_str()) {
            return Err(Error::Parse {
                path: path.into(),
                message: "unexpected CSV header; not written by this version".into(),
            });
        }
        let mut kept = header.join(",") + "\n";
        for (i, l) in lines.enumerate() {
            let columns = l.split(',').count();
            let step = l.split(',').next().and_then(|s| s.parse::<u64>().ok());
            let step = step
                .filter(|_| columns == header.len())
                .ok_or_else(|| Error::Parse {
                    path: path.into(),
                    message: format!(
                        "line {}: a damaged row ({columns} columns, expected {}): `{l}`; remove it and the \
                     rows after it (they were written after the checkpoint if their step is larger) or \
                     restore the file",
                        i + 2,
                        header.len()
                    ),
                })?;
            if step <= max_step {
                kept.push_str(l);
                kept.push('\n');
            }
        }
        Ok((Self::continue_with(path, header, kept)?, torn))
    }

    /// Append one row.
    pub fn row(&mut self, fields: &[String]) -> Result<()> {
        debug_assert_eq!(fields.len(), self.columns);
        writeln!(self.file, "{}", fields.join(",")).map_err(|e| Error::io(&self.path, e))
    }

    /// Flush to the OS.
    pub fn flush(&mut self) -> Result<()> {
        self.file.flush().map_err(|e| Error::io(&self.path, e))
    }
}

/// Columns of a CSV file written by [`CsvLog`], by header name (for plotting).
pub fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let idx = names
        .iter()
        .map(|n| {
            header.iter().position(|h| h == n).ok_or_else(|| Error::Parse {
                path: path.into(),
                message: format!("no column `{n}`"),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let mut cols = vec![Vec::new(); names.len()];
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        for (c, &i) in cols.iter_mut().zip(&idx) {
            c.push(f.get(i).and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN));
        }
    }
    Ok(cols)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resume_drops_rows_after_the_checkpoint() {
        let d = std::env::temp_dir().join(format!("flyonic-csv-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("eval.csv");
        let mut log = CsvLog::create(&p, &["step", "x"]).unwrap();
        for s in [10u64, 20, 30] {
            log.row(&[s.to_string(), fmt_num(s as f64 / 4.0)]).unwrap();
        }
        log.row(&["40".into(), fmt_num(f64::NAN)]).unwrap();
        log.flush().unwrap();
        drop(log);
        let (mut log, torn) = CsvLog::resume(&p, &["step", "x"], 20).unwrap();
        assert_eq!(torn, None);
        log.row(&["25".into(), "1".into()]).unwrap();
        log.flush().unwrap();
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "step,x\n10,2.5\n20,5\n25,1\n"
        );
        let cols = read_columns(&p, &["x", "step"]).unwrap();
        assert_eq!(cols, vec![vec![2.5, 5.0, 1.0], vec![10.0, 20.0, 25.0]]);
        assert_eq!(fmt_num(0.1 + 0.2), "0.30000000000000004");
    }

    /// A kill during a write leaves a last line without its newline; its first field can read as
    /// a small step (`2` of `20,…`) that the old code kept. It is dropped; a complete row with the
    /// wrong column count is refused.
    #[test]
    fn resume_drops_a_torn_last_row_and_refuses_damaged_rows() {
        let d = std::env::temp_dir().join(format!("flyonic-csv-torn-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("train.csv");
        let h = &["step", "x", "y"];
        std::fs::write(&p, "step,x,y\n10,1,2\n20,3,4\n2").unwrap();
        let (log, torn) = CsvLog::resume(&p, h, 20).unwrap();
        drop(log);
        assert_eq!(torn.as_deref(), Some("2"));
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "step,x,y\n10,1,2\n20,3,4\n");
        // A torn row with every column but the last digits is dropped too.
        std::fs::write(&p, "step,x,y\n10,1,2\n20,3,4\n30,5,6").unwrap();
        let (_, torn) = CsvLog::resume(&p, h, 30).unwrap();
        assert_eq!(torn.as_deref(), Some("30,5,6"));
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "step,x,y\n10,1,2\n20,3,4\n");
        // Interleaved writers (two runs on one directory) leave complete rows of other lengths.
        std::fs::write(&p, "step,x,y\n10,1,2,20,3\n30,5,6\n").unwrap();
        let e = CsvLog::resume(&p, h, 30).err().unwrap().to_string();
        assert!(
            e.contains("line 2") && e.contains("5 columns, expected 3") && e.contains("train.csv"),
            "{e}"
        );
        std::fs::write(&p, "step,x,y\nten,1,2\n").unwrap();
        let e = CsvLog::resume(&p, h, 30).err().unwrap().to_string();
        assert!(e.contains("line 2") && e.contains("`ten,1,2`"), "{e}");
    }
}
