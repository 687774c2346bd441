//! A whole training run: environments, learner, periodic evaluation, checkpoints, metrics, plots,
//! resume and a clean stop.
//!
//! Output directory layout:
//! ```text
//! OUT/.lock                            held locked by the run in progress (its PID inside)
//! OUT/config.toml                      the effective config
//! OUT/checkpoint.safetensors           latest checkpoint (written atomically)
//! OUT/checkpoints/step_<N>.safetensors every `train.checkpoint_every` vector steps (if kept)
//! OUT/train.csv                        one row per PPO update
//! OUT/eval.csv                         one row per evaluation (docs/training.md)
//! OUT/plots/*.svg                     curves of eval.csv and train.csv (drawn by the front end
//!                                     after each evaluation, TrainObserver::on_metrics_written)
//! OUT/tensorboard/events.out.tfevents.* the same scalars for TensorBoard
//! ```
//! Each loop iteration is one [`Learner::step`] (one vector step). After it: a `train.csv` row if
//! an update ran; an evaluation every `eval.every` steps (counted from the start of the current
//! curriculum phase); the end of the phase if its advance rule says so (an evaluation of its final
//! policy unless one was just made, then the next phase: [`crate::train::curriculum`]); a checkpoint
//! every `train.checkpoint_every` steps. A run with a curriculum appends the phase's index and name
//! to every CSV row and keeps its place in the curriculum in the checkpoint, so a resume goes on
//! inside the phase it stopped in. A stop request (Ctrl-C) is honoured between steps: the current
//! step finishes and a checkpoint of exactly that state is written. `resume` restores that state
//! (networks, ADAM, RNGs, the partial rollout, the environments if they can save their state) and
//! drops CSV rows written after it, so an interrupted and resumed run writes the same CSV files
//! as an uninterrupted one.
//!
//! Safety of the files:
//! * The run holds an exclusive advisory lock (`flock`) on `OUT/.lock` from start to end; a second
//!   run on the same directory is refused with the holder's PID. The kernel drops the lock when
//!   the holder dies, so a crashed run never blocks the next one.
//! * Temporaries of the atomic writes (`<file>.tmp`) that a killed run left behind are removed on
//!   start.
//! * A checkpoint that is also a snapshot goes to `checkpoints/step_<N>.safetensors` first, then to
//!   `checkpoint.safetensors`: killed in between, the run resumes from the previous checkpoint and
//!   writes the same snapshot again. A resume whose checkpoint step should have a snapshot writes
//!   it if it is missing. Without a usable `checkpoint.safetensors` (missing, damaged) a resume
//!   continues from the newest snapshot that reads cleanly, and says so.
//! * The first evaluation writes a checkpoint if none exists yet, so a run killed before
//!   `train.checkpoint_every` can be resumed.
//! * On resume a partial last CSV row (a write cut off after the checkpoint) is dropped.
//! * An environment state that cannot be restored is an error unless
//!   [`TrainOptions::accept_fresh_episodes`] is set (the resumed run then is not exact).
//! * A stop request during an evaluation abandons it within a few vector steps of the evaluation
//!   loop: the checkpoint holds the state before the evaluation, marked as owing it, and `resume`
//!   runs that evaluation first, so the CSV files stay those of an uninterrupted run.

mod open;
mod run_dir;
mod session;
#[cfg(test)]
mod tests;

use crate::checkpoint::Checkpoint;
use crate::config::curriculum::Advance;
use crate::config::plan::RunPlan;
use crate::config::{InitLoad, TrainConfig};
use crate::env::choice::EnvChoice;
use crate::env::{EpisodeSummary, VecEnvironment};
use crate::eval::protocol::{evaluate, EvalMetrics};
use crate::io::json_f64::Num;
use crate::io::write_atomic;
use crate::policy::streams::{stream, STREAM_EVAL, STREAM_POLICY, STREAM_SHUFFLE};
use crate::policy::Policy;
use crate::train::curriculum::CurriculumState;
use crate::train::learner::{Learner, PhaseTimes};
use crate::train::learner_checkpoint;
use crate::train::metrics::{
    self, eval_row, train_row, CsvLog, EpisodeAccumulator, EVAL_HEADER, TRAIN_HEADER,
};
use crate::train::ppo::UpdateStats;
use crate::train::tensorboard::EventWriter;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use open::*;
use run_dir::*;
use session::*;

/// Callbacks for progress display (all optional).
pub trait TrainObserver {
    /// The run starts at `step` of `total` vector steps of `num_envs` transitions each.
    fn on_start(&mut self, _step: u64, _total: u64, _num_envs: usize) {}
    /// Called every 64 vector steps.
    fn on_progress(&mut self, _step: u64) {}
    /// An update ran at `step`.
    fn on_update(&mut self, _step: u64, _stats: &UpdateStats, _episodes: &EpisodeAccumulator) {}
    /// The run resumed at `step`; `last_eval` is its last evaluation before the stop (if any), so
    /// that a display can show it until the next one.
    fn on_resumed(&mut self, _step: u64, _last_eval: Option<(u64, &EvalMetrics)>) {}
    /// An evaluation finished at `step`.
    fn on_eval(&mut self, _step: u64, _metrics: &EvalMetrics) {}
    /// Called just after [`Self::on_eval`] with a copy of the policy that evaluation measured,
    /// for an observer that flies it further (`flyonic bench time-to-fly` confirms it on the
    /// test set). An error stops the run.
    fn on_eval_policy(&mut self, _step: u64, _metrics: &EvalMetrics, _policy: &mut Policy) -> Result<()> {
        Ok(())
    }
    /// The run's metrics files in `out` gained an evaluation row (called just before
    /// [`Self::on_eval`]): the moment to redraw what is drawn from them, such as the run's plots.
    /// `phases` holds the vector step at which each phase after the first began, with its name. An error stops the run.
    fn on_metrics_written(&mut self, _out: &Path, _phases: &[(f64, String)]) -> Result<()> {
        Ok(())
    }
    /// A row was appended to `file` (`"train.csv"` or `"eval.csv"`), as written there, under the
    /// file's `header` ([`TRAIN_HEADER`] or [`EVAL_HEADER`], each followed by
    /// [`metrics::PHASE_COLUMNS`] in a run with a curriculum).
    fn on_csv_row(&mut self, _file: &'static str, _header: &[&'static str], _row: &[String]) {}
    /// A checkpoint was written.
    fn on_checkpoint(&mut self, _step: u64, _path: &Path) {}
    /// Something the user should know.
    fn on_message(&mut self, _msg: &str) {}
    /// The run is over.
    fn on_finish(&mut self, _summary: &TrainSummary) {}
}

/// An observer that shows nothing.
pub struct Silent;
impl TrainObserver for Silent {}

/// Where and how to run.
#[derive(Clone, Debug, Default)]
pub struct TrainOptions {
    /// Output directory.
    pub out_dir: PathBuf,
    /// Continue the run in `out_dir` from its checkpoint.
    pub resume: bool,
    /// Set to stop after the current step (with a checkpoint); an evaluation in progress is
    /// abandoned (module docs).
    pub stop: Option<Arc<AtomicBool>>,
    /// On resume, start fresh episodes if the environments' saved state cannot be restored (the
    /// rollout in progress is discarded and the run is no longer exact); without it that is an
    /// error.
    pub accept_fresh_episodes: bool,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct TrainSummary {
    /// Vector steps done (in total, including those before a resume).
    pub steps: u64,
    /// Updates done.
    pub updates: u64,
    /// Stopped early on request.
    pub stopped: bool,
    /// The last evaluation and the vector step it was made at.
    pub last_eval: Option<(u64, EvalMetrics)>,
    /// The latest checkpoint.
    pub checkpoint: PathBuf,
    /// Wall time of this invocation.
    pub wall: Duration,
    /// Vector steps done in this invocation.
    pub steps_this_run: u64,
    /// Environment transitions per second in this invocation (evaluations and I/O included).
    pub transitions_per_s: f64,
    /// Time per learner phase.
    pub times: PhaseTimes,
}

/// Run (or resume) training as configured (see the module docs).
pub fn train(
    cfg: &TrainConfig,
    opts: &TrainOptions,
    observer: &mut dyn TrainObserver,
) -> Result<TrainSummary> {
    cfg.validate()?;
    let t_start = Instant::now();
    let plan = RunPlan::resolve(cfg)?;
    let dims = check_phase_envs(cfg, &plan)?;
    let out = opts.out_dir.clone();
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    let (_lock, unlocked) = lock_run_dir(&out)?;
    if let Some(w) = unlocked {
        observer.on_message(&w);
    }
    let stale = remove_stale_temporaries(&out)?;
    if stale > 0 {
        observer.on_message(&format!(
            "removed {stale} temporary file(s) left by an interrupted run"
        ));
    }
    let n = cfg.ppo.num_envs;
    let mut run = open_run(cfg, plan, opts, dims, observer)?;
    let start_step = run.learner.step;
    run.observer.on_start(start_step, cfg.train.total_steps, n);
    if opts.resume {
        let last = run.state.last_eval_step.zip(
            run.state
                .last_eval
                .map(|a| EvalMetrics::from_array(&a.map(|n| n.0))),
        );
        run.observer
            .on_resumed(start_step, last.as_ref().map(|(s, m)| (*s, m)));
    }
    let stop = opts.stop.clone();
    // An evaluation abandoned before the checkpoint comes first.
    let mut stopped = run.state.eval_pending && !run.evaluate_and_advance(true)?;
    let mut last_saved = stopped.then_some(start_step);
    let complete = |run: &Run| run.state.curriculum.as_ref().is_some_and(|c| c.complete);
    while !stopped && run.learner.step < cfg.train.total_steps && !complete(&run) {
        if stop.as_ref().is_some_and(|s| s.load(Ordering::SeqCst)) {
            stopped = true;
            break;
        }
        let stats = run.learner.step(run.env.as_mut(), &mut run.obs)?;
        run.finished.clear();
        run.env.drain_finished(&mut run.finished);
        for e in &run.finished {
            run.state.episodes.add(e);
        }
        let step = run.learner.step;
        if let Some(st) = stats {
            let row = run.with_phase(train_row(
                step,
                step * n as u64,
                run.learner.updates,
                &run.state.episodes,
                &st,
            ));
            run.train_csv.row(&row)?;
            run.tensorboard.row("train", &run.train_header, &row)?;
            run.observer.on_csv_row("train.csv", &run.train_header, &row);
            run.observer.on_update(step, &st, &run.state.episodes);
            run.state.episodes = EpisodeAccumulator::default();
        }
        if !run.evaluate_and_advance(run.eval_due(step))? {
            stopped = true;
            break;
        }
        // A checkpoint every `checkpoint_every` steps, and one at the first evaluation of a run
        // that has none yet, so that a run killed early can be resumed from there.
        let first_eval = run.state.last_eval_step == Some(step) && last_saved.is_none();
        if step % cfg.train.checkpoint_every == 0 || (first_eval && !run.checkpoint_path().exists()) {
            run.save()?;
            last_saved = Some(step);
        }
        if step % 64 == 0 {
            run.observer.on_progress(step);
        }
    }
    let step = run.learner.step;
    if !stopped && run.state.last_eval_step != Some(step) {
        stopped = !run.evaluate()?;
    }
    if last_saved != Some(step) {
        run.save()?;
    }
    let wall = t_start.elapsed();
    let steps_this_run = step - start_step;
    let summary = TrainSummary {
        steps: step,
        updates: run.learner.updates,
        stopped,
        last_eval: run.state.last_eval_step.zip(
            run.state
                .last_eval
                .map(|a| EvalMetrics::from_array(&a.map(|n| n.0))),
        ),
        checkpoint: run.checkpoint_path(),
        wall,
        steps_this_run,
        transitions_per_s: (steps_this_run * n as u64) as f64 / wall.as_secs_f64().max(1e-9),
        times: run.learner.times,
    };
    run.observer.on_finish(&summary);
    Ok(summary)
}
