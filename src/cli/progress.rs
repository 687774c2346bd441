//! The terminal progress display of `flyonic train`: a bar over vector steps with steps/s,
//! transitions/s, ETA and the latest evaluation; evaluations, checkpoints and messages are
//! printed above it. Without a terminal (CI, pipes) the bar is hidden and evaluations and
//! messages go to stderr as plain lines.

use flyonic::eval::protocol::EvalMetrics;
use flyonic::io::number_text::{console, rate};
use flyonic::train::run::{TrainObserver, TrainSummary};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// Print a line to stderr, ignoring failure: after SIGHUP the terminal may be gone, and a
/// stopping run must still write its checkpoint and exit with its own status.
pub fn say(msg: &str) {
    let _ = writeln!(std::io::stderr(), "{msg}");
}

/// See the module docs.
pub struct ProgressObserver {
    bar: ProgressBar,
    started: Instant,
    start_step: u64,
    num_envs: u64,
    last_eval: String,
}

impl Default for ProgressObserver {
    fn default() -> Self {
        Self::new()
    }
}

impl ProgressObserver {
    /// A bar on stderr (hidden if stderr is not a terminal).
    pub fn new() -> Self {
        ProgressObserver {
            bar: ProgressBar::new(1),
            started: Instant::now(),
            start_step: 0,
            num_envs: 1,
            last_eval: "no evaluation yet".into(),
        }
    }

    fn line(&self, s: &str) {
        if self.bar.is_hidden() {
            say(s);
        } else {
            self.bar.println(s);
        }
    }

    fn rate(&self, step: u64) -> f64 {
        (step.saturating_sub(self.start_step) * self.num_envs) as f64
            / self.started.elapsed().as_secs_f64().max(1e-9)
    }
}

/// The bar's short form of an evaluation.
fn short_eval(m: &EvalMetrics) -> String {
    format!(
        "success {}%, v {} m/s",
        console(100.0 * m.success_rate, 0),
        console(m.avg_velocity, 2)
    )
}

/// One-line summary of an evaluation.
pub fn eval_line(step: u64, m: &EvalMetrics) -> String {
    format!(
        "eval @ {step}: success {}% | v {} m/s | t {} s (best {}) | return {} ({} episodes)",
        console(100.0 * m.success_rate, 1),
        console(m.avg_velocity, 2),
        console(m.avg_completion_time, 2),
        console(m.best_completion_time, 2),
        console(m.mean_return, 2),
        m.episodes
    )
}

impl TrainObserver for ProgressObserver {
    fn on_start(&mut self, step: u64, total: u64, num_envs: usize) {
        self.bar.set_length(total);
        self.bar.set_position(step);
        self.bar.reset_eta();
        let style = ProgressStyle::with_template(
            "{elapsed_precise} [{wide_bar:.cyan/blue}] {human_pos}/{human_len} steps (ETA {eta}) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
        self.bar.set_style(style);
        (self.started, self.start_step, self.num_envs) = (Instant::now(), step, num_envs as u64);
    }

    fn on_progress(&mut self, step: u64) {
        self.bar.set_position(step);
        let transitions = self.rate(step);
        self.bar.set_message(format!(
            "{} steps/s, {} transitions/s | {}",
            rate(transitions / self.num_envs as f64),
            rate(transitions),
            self.last_eval
        ));
    }

    fn on_resumed(&mut self, _step: u64, last_eval: Option<(u64, &EvalMetrics)>) {
        if let Some((step, m)) = last_eval {
            self.last_eval = format!("{} (eval @ {step})", short_eval(m));
        }
    }

    fn on_eval(&mut self, step: u64, m: &EvalMetrics) {
        self.last_eval = short_eval(m);
        self.line(&eval_line(step, m));
    }

    fn on_checkpoint(&mut self, step: u64, path: &Path) {
        if self.bar.is_hidden() {
            say(&format!("checkpoint @ {step}: {}", path.display()));
        }
    }

    fn on_message(&mut self, msg: &str) {
        self.line(msg);
    }

    fn on_finish(&mut self, s: &TrainSummary) {
        self.bar.finish_and_clear();
        eprintln!(
            "{} at step {} ({} updates) in {:.1} s, {} transitions/s; checkpoint {}",
            if s.stopped { "stopped" } else { "finished" },
            s.steps,
            s.updates,
            s.wall.as_secs_f64(),
            rate(s.transitions_per_s),
            s.checkpoint.display()
        );
        if let Some((step, m)) = &s.last_eval {
            eprintln!("last {}", eval_line(*step, m));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A resumed run's bar shows the last evaluation before the stop, not "no evaluation yet".
    #[test]
    fn a_resumed_bar_shows_the_last_evaluation() {
        let mut p = ProgressObserver::new();
        let m = EvalMetrics::from_array(&[200.0, 0.945, 2.31, 3.9, 2.0, 50.0, 150.0]);
        p.on_resumed(1_000, None);
        assert_eq!(p.last_eval, "no evaluation yet");
        p.on_resumed(1_000, Some((750, &m)));
        assert_eq!(p.last_eval, "success 94%, v 2.31 m/s (eval @ 750)");
    }
}
