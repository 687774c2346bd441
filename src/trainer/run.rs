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
//! OUT/plots/*.svg                     curves of eval.csv and train.csv (`crate::plot::curves`)
//! OUT/tensorboard/events.out.tfevents.* the same scalars for TensorBoard
//! ```
//! Each loop iteration is one [`Learner::step`] (one vector step). After it: a `train.csv` row if
//! an update ran; an evaluation every `eval.every` steps (counted from the start of the current
//! curriculum phase); the end of the phase if its advance rule says so (an evaluation of its final
//! policy unless one was just made, then the next phase: [`super::curriculum`]); a checkpoint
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
//!   it if it is missing.
//! * On resume a partial last CSV row (a write cut off after the checkpoint) is dropped.
//! * An environment state that cannot be restored is an error unless
//!   [`TrainOptions::accept_fresh_episodes`] is set (the resumed run then is not exact).
//! * A stop request during an evaluation abandons it within a few vector steps of the evaluation
//!   loop: the checkpoint holds the state before the evaluation, marked as owing it, and `resume`
//!   runs that evaluation first, so the CSV files stay those of an uninterrupted run.

use super::checkpoint::{self, Checkpoint};
use super::config::{InitLoad, TrainConfig};
use super::curriculum::{Advance, CurriculumState};
use super::env_factory::EnvChoice;
use super::evaluate::{evaluate, EvalMetrics};
use super::learner::{stream, Learner, PhaseTimes, STREAM_EVAL, STREAM_POLICY, STREAM_SHUFFLE};
use super::metrics::{self, eval_row, train_row, CsvLog, EpisodeAccumulator, EVAL_HEADER, TRAIN_HEADER};
use super::ppo::UpdateStats;
use super::tensorboard::EventWriter;
use crate::env::{EpisodeSummary, VecEnvironment};
use crate::io::json_f64::Num;
use crate::io::write_atomic;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Callbacks for progress display (all optional).
pub trait TrainObserver {
    /// The run starts at `step` of `total` vector steps of `num_envs` transitions each.
    fn on_start(&mut self, _step: u64, _total: u64, _num_envs: usize) {}
    /// Called every 64 vector steps.
    fn on_progress(&mut self, _step: u64) {}
    /// An update ran at `step`.
    fn on_update(&mut self, _step: u64, _stats: &UpdateStats, _episodes: &EpisodeAccumulator) {}
    /// An evaluation finished at `step`.
    fn on_eval(&mut self, _step: u64, _metrics: &EvalMetrics) {}
    /// A row was appended to `file` (`"train.csv"` with the columns [`TRAIN_HEADER`], or
    /// `"eval.csv"` with [`EVAL_HEADER`], each followed by [`metrics::PHASE_COLUMNS`] in a run
    /// with a curriculum), as written there.
    fn on_csv_row(&mut self, _file: &'static str, _row: &[String]) {}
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

/// The loop's bookkeeping saved in checkpoints.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct RunState {
    episodes: EpisodeAccumulator,
    last_eval_step: Option<u64>,
    /// NaN entries (an evaluation without a successful episode) go through JSON as `"NaN"`; the
    /// `null` that older checkpoints hold there reads back as NaN too.
    last_eval: Option<[Num; 7]>,
    /// The evaluation due at the checkpoint's step was abandoned on a stop request; resume runs
    /// it first. (Absent in older checkpoints: false.)
    #[serde(default)]
    eval_pending: bool,
    /// The run's place in its curriculum (absent without one, and in older checkpoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    curriculum: Option<CurriculumState>,
}

fn metrics_to_array(m: &EvalMetrics) -> [f64; 7] {
    [
        m.episodes as f64,
        m.success_rate,
        m.avg_velocity,
        m.avg_completion_time,
        m.best_completion_time,
        m.mean_return,
        m.mean_length,
    ]
}

fn metrics_from_array(a: &[f64; 7]) -> EvalMetrics {
    EvalMetrics {
        episodes: a[0] as usize,
        success_rate: a[1],
        avg_velocity: a[2],
        avg_completion_time: a[3],
        best_completion_time: a[4],
        mean_return: a[5],
        mean_length: a[6],
    }
}

struct Run<'a> {
    /// The run's config as given; `learner.cfg` is the current phase's ([`TrainConfig::phase_config`]).
    cfg: TrainConfig,
    /// The current phase's training environment.
    choice: EnvChoice,
    /// The current phase's evaluation environment.
    eval_choice: EnvChoice,
    out: PathBuf,
    learner: Learner,
    env: Box<dyn VecEnvironment + Send>,
    obs: Vec<f64>,
    state: RunState,
    /// The columns of train.csv and eval.csv (with the phase columns in a curriculum run).
    train_header: Vec<&'static str>,
    eval_header: Vec<&'static str>,
    train_csv: CsvLog,
    eval_csv: CsvLog,
    tensorboard: EventWriter,
    finished: Vec<EpisodeSummary>,
    stop: Option<Arc<AtomicBool>>,
    observer: &'a mut dyn TrainObserver,
}

/// The evaluation env of a run that may be asked to stop: once `stop` is set, the step ends every
/// episode at once (an empty summary, nothing simulated) and [`VecEnvironment::stop_requested`]
/// ends the evaluation loop after that step, however many episodes are left; `abandoned` says so
/// and the run discards the result.
struct StopOnRequest<'a> {
    env: &'a mut dyn VecEnvironment,
    stop: Option<&'a AtomicBool>,
    abandoned: bool,
}

impl VecEnvironment for StopOnRequest<'_> {
    fn num_envs(&self) -> usize {
        self.env.num_envs()
    }

    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    fn action_dim(&self) -> usize {
        self.env.action_dim()
    }

    fn reset_all(&mut self, obs: &mut [f64]) {
        self.env.reset_all(obs)
    }

    fn step(
        &mut self,
        actions: &[f64],
        obs: &mut [f64],
        rewards: &mut [f64],
        dones: &mut [bool],
        truncated: &mut [bool],
    ) {
        self.abandoned = self.abandoned || self.stop.is_some_and(|s| s.load(Ordering::SeqCst));
        if self.abandoned {
            rewards.fill(0.0);
            dones.fill(true);
            truncated.fill(true);
        } else {
            self.env.step(actions, obs, rewards, dones, truncated);
        }
    }

    fn stop_requested(&self) -> bool {
        self.abandoned
    }

    fn drain_finished(&mut self, out: &mut Vec<EpisodeSummary>) {
        if self.abandoned {
            out.extend(std::iter::repeat_n(
                EpisodeSummary::default(),
                self.env.num_envs(),
            ));
        } else {
            self.env.drain_finished(out);
        }
    }
}

/// Where the snapshot of `step` goes, if that step keeps one.
fn snapshot_path(out: &Path, cfg: &TrainConfig, step: u64) -> Option<PathBuf> {
    (cfg.train.keep_checkpoints && step % cfg.train.checkpoint_every == 0)
        .then(|| out.join("checkpoints").join(format!("step_{step}.safetensors")))
}

/// Take the run directory's lock (module docs) and write our PID into it; the lock lasts as
/// long as the returned file is open. On a file system without locks the run goes on unlocked,
/// with the returned warning. A lock held under this very process's PID is tried again for up to
/// a second before it is refused: a run of this process that has just ended may still hold it
/// through a child that another thread forked meanwhile, which keeps a copy of the descriptor
/// until it execs.
fn lock_run_dir(out: &Path) -> Result<(std::fs::File, Option<String>)> {
    let path = out.join(".lock");
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    #[cfg(unix)]
    let warning = {
        use std::os::fd::AsRawFd;
        let ours = std::process::id().to_string();
        let mut tries = 0;
        // SAFETY: `flock` on a descriptor this function owns (open until `file` is dropped).
        let lock = || unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        loop {
            if lock() == 0 {
                break None;
            }
            match std::io::Error::last_os_error() {
                e if e.kind() == std::io::ErrorKind::WouldBlock => {
                    let holder = lock_holder(&path);
                    tries += 1;
                    if holder == ours && tries < 50 {
                        std::thread::sleep(Duration::from_millis(20));
                        continue;
                    }
                    let who = if holder == ours {
                        format!("another run in this process (PID {holder}), or a child it forked")
                    } else {
                        format!("another `flyonic train` (PID {holder})")
                    };
                    return Err(Error::Other(format!(
                        "{} is in use by {who}; wait for it to end, stop it, or choose another --out",
                        out.display(),
                    )));
                }
                e => {
                    break Some(format!(
                        "cannot lock {} ({e}); make sure no other run writes into {}",
                        path.display(),
                        out.display()
                    ))
                }
            }
        }
    };
    #[cfg(not(unix))]
    let warning = None;
    file.set_len(0)
        .and_then(|()| writeln!(file, "{}", std::process::id()))
        .and_then(|()| file.flush())
        .map_err(|e| Error::io(&path, e))?;
    Ok((file, warning))
}

/// The PID in a lock file held by another run. The holder writes it right after locking, so an
/// empty file is read again for up to half a second.
#[cfg(unix)]
fn lock_holder(path: &Path) -> String {
    use std::io::Read;
    let mut holder = String::new();
    for _ in 0..25 {
        holder.clear();
        let read = std::fs::File::open(path).and_then(|mut f| f.read_to_string(&mut holder));
        if read.is_ok() && !holder.trim().is_empty() {
            return holder.trim().to_string();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    "unknown".into()
}

/// Whether `name` in `OUT/<sub>` is the temporary of one of this module's atomic writes.
fn is_our_temporary(sub: &str, name: &str) -> bool {
    let Some(target) = name.strip_suffix(".tmp") else {
        return false;
    };
    match sub {
        "" => ["checkpoint.safetensors", "config.toml", "train.csv", "eval.csv"].contains(&target),
        "checkpoints" => target
            .strip_prefix("step_")
            .and_then(|r| r.strip_suffix(".safetensors"))
            .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())),
        "plots" => target.ends_with(".svg"),
        _ => false,
    }
}

/// Remove the temporaries (`<file>.tmp`) of this module's atomic writes that a killed run left
/// in `out`; returns how many.
fn remove_stale_temporaries(out: &Path) -> Result<usize> {
    let mut removed = 0;
    for sub in ["", "checkpoints", "plots"] {
        let dir = out.join(sub);
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(Error::io(&dir, e)),
        };
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(&dir, e))?;
            let is_file = entry.file_type().is_ok_and(|t| t.is_file());
            if is_file
                && entry
                    .file_name()
                    .to_str()
                    .is_some_and(|n| is_our_temporary(sub, n))
            {
                let p = entry.path();
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

impl Run<'_> {
    fn checkpoint_path(&self) -> PathBuf {
        self.out.join("checkpoint.safetensors")
    }

    /// The current phase's advance rule ([`Advance::Never`] without a curriculum).
    fn rule(&self) -> Advance {
        match &self.state.curriculum {
            Some(c) => self.cfg.phases()[c.phase].advance(),
            None => Advance::Never,
        }
    }

    /// The vector step at which the current phase began (0 without a curriculum).
    fn phase_start(&self) -> u64 {
        self.state.curriculum.as_ref().map_or(0, CurriculumState::start)
    }

    /// Whether the periodic evaluation is due at `step` (every `eval.every` steps of the phase).
    fn eval_due(&self, step: u64) -> bool {
        let every = self.cfg.eval.every;
        every > 0 && (step - self.phase_start()) % every == 0
    }

    /// `row` with the phase columns appended in a curriculum run.
    fn with_phase(&self, mut row: Vec<String>) -> Vec<String> {
        if let Some(c) = &self.state.curriculum {
            row.extend([c.phase.to_string(), c.name.clone()]);
        }
        row
    }

    /// Evaluate at the current step; false if a stop request abandoned it (module docs). An
    /// evaluation on the phase's schedule counts towards its `success` rule; another one (the
    /// last of a run, or the one closing a phase) does not, so that a run cut short and resumed
    /// advances where the uninterrupted one does.
    fn evaluate(&mut self) -> Result<bool> {
        let cfg = &self.cfg;
        let mut inner = self
            .eval_choice
            .make_vec_env(cfg.ppo.num_envs, cfg.eval.seed, cfg.threads)?;
        let mut env = StopOnRequest {
            env: inner.as_mut(),
            stop: self.stop.as_deref(),
            abandoned: false,
        };
        let mut policy = self.learner.policy();
        let mut rng = stream(cfg.eval.seed, STREAM_EVAL);
        let m = evaluate(
            &mut policy,
            &mut env,
            cfg.eval.episodes,
            cfg.eval.deterministic,
            &mut rng,
        )?;
        self.state.eval_pending = env.abandoned;
        if env.abandoned {
            self.observer.on_message(&format!(
                "stop requested: the evaluation at step {} is abandoned; --resume runs it again",
                self.learner.step
            ));
            return Ok(false);
        }
        let step = self.learner.step;
        let row = self.with_phase(eval_row(step, step * cfg.ppo.num_envs as u64, &m));
        self.eval_csv.row(&row)?;
        self.eval_csv.flush()?;
        self.train_csv.flush()?;
        self.tensorboard.row("eval", &self.eval_header, &row)?;
        self.observer.on_csv_row("eval.csv", &row);
        self.state.last_eval_step = Some(step);
        self.state.last_eval = Some(metrics_to_array(&m).map(Num));
        let (rule, due) = (self.rule(), self.eval_due(step));
        if let Some(c) = self.state.curriculum.as_mut().filter(|_| due) {
            c.record_eval(rule, m.success_rate);
        }
        crate::plot::curves::render_with_phases(&self.out, &self.phase_marks())?;
        self.observer.on_eval(step, &m);
        Ok(true)
    }

    /// The starts of the phases after the first, for the plots.
    fn phase_marks(&self) -> Vec<(f64, String)> {
        let Some(c) = &self.state.curriculum else {
            return Vec::new();
        };
        c.starts
            .iter()
            .zip(self.cfg.phases())
            .skip(1)
            .map(|(&s, p)| (s as f64, p.name.clone()))
            .collect()
    }

    /// After a vector step: the evaluation if `due`, then the end of the phase if its rule says
    /// so. False if a stop request abandoned an evaluation.
    fn evaluate_and_advance(&mut self, due: bool) -> Result<bool> {
        if due && !self.evaluate()? {
            return Ok(false);
        }
        let step = self.learner.step;
        let over = self
            .state
            .curriculum
            .as_ref()
            .is_some_and(|c| !c.complete && c.phase_over(self.rule(), step));
        if !over {
            return Ok(true);
        }
        // Every phase ends with an evaluation of its final policy on its own env.
        if self.state.last_eval_step != Some(step) && !self.evaluate()? {
            return Ok(false);
        }
        self.next_phase()?;
        Ok(true)
    }

    /// Enter the next phase at the current step (module docs of [`super::curriculum`]), or mark
    /// the curriculum complete after the last.
    fn next_phase(&mut self) -> Result<()> {
        let step = self.learner.step;
        let Some(c) = self.state.curriculum.as_mut() else {
            return Ok(());
        };
        let k = c.phase + 1;
        if k == self.cfg.phases().len() {
            c.complete = true;
            self.observer.on_message(&format!(
                "curriculum complete at step {step}: the last phase `{}` met its rule",
                c.name
            ));
            return Ok(());
        }
        let phase = &self.cfg.phases()[k];
        let pc = self.cfg.phase_config(k);
        let choice = EnvChoice::parse(&pc.env)?;
        let n = self.cfg.ppo.num_envs;
        let mut env = choice.make_vec_env(n, pc.seed, self.cfg.threads)?;
        if phase.restart {
            env.reset_all(&mut self.obs);
            self.learner.buffer.clear();
            self.learner.policy_rng = stream(pc.seed, STREAM_POLICY);
            self.learner.shuffle_rng = stream(pc.seed, STREAM_SHUFFLE);
        } else {
            carry_episodes(self.env.as_ref(), env.as_mut(), k)?;
        }
        self.eval_choice = pc.eval_env()?;
        self.learner.cfg = pc;
        self.choice = choice;
        self.env = env;
        // A train.csv row counts the episodes that ended in its own phase.
        self.state.episodes = EpisodeAccumulator::default();
        c.enter(&self.cfg, k, step);
        self.observer.on_message(&format!(
            "phase {k} `{}` starts at step {step}{}",
            phase.name,
            if phase.restart {
                format!(
                    " (restart: fresh episodes and streams of seed {})",
                    self.learner.cfg.seed
                )
            } else {
                String::new()
            }
        ));
        Ok(())
    }

    fn save(&mut self) -> Result<()> {
        self.train_csv.flush()?;
        self.eval_csv.flush()?;
        let path = self.checkpoint_path();
        let run = serde_json::to_value(&self.state).map_err(|e| Error::Other(e.to_string()))?;
        let bytes = checkpoint::encode(
            &self.learner,
            self.choice.kind_name(),
            &self.obs,
            self.env.save_state(),
            run,
        )?;
        let step = self.learner.step;
        // The snapshot first (module docs).
        if let Some(snap) = snapshot_path(&self.out, &self.cfg, step) {
            write_atomic(&snap, &bytes)?;
        }
        write_atomic(&path, &bytes)?;
        self.observer.on_checkpoint(step, &path);
        Ok(())
    }
}

/// Move every env's random stream and episode in flight from `from` into `to`, the envs of phase
/// `k` (a phase without `restart`).
fn carry_episodes(from: &dyn VecEnvironment, to: &mut dyn VecEnvironment, k: usize) -> Result<()> {
    let refuse = |why: String| {
        Error::invalid(
            format!("curriculum.phase[{k}].restart"),
            false,
            format!(
                "the episodes in flight cannot go on in this phase's env ({why}); set restart = true to \
                 start fresh episodes"
            ),
        )
    };
    let state = from
        .save_state()
        .ok_or_else(|| refuse("the env cannot save its state".into()))?;
    to.load_state(&state).map_err(|e| refuse(e.to_string()))
}

/// Build one env of every phase (training and evaluation) and check that they all have the
/// observation and action sizes of the first, and that a phase without `restart` can take over
/// the episodes of the phase before it. Returns the sizes.
fn check_phase_envs(cfg: &TrainConfig) -> Result<(usize, usize)> {
    let first_choice = EnvChoice::parse(&cfg.env)?;
    let first = first_choice.make_vec_env(1, cfg.seed, 1)?;
    let dims = (first.obs_dim(), first.action_dim());
    let mut prev = first;
    for k in 0..cfg.phases().len().max(1) {
        let pc = cfg.phase_config(k);
        // The config key an error names: the phase's env (or evaluation env) and `key` in it.
        let field = |what: &str, key: &str| {
            if cfg.curriculum.is_some() {
                format!("curriculum.phase[{k}] {what}{key}")
            } else {
                format!("eval.env{key}")
            }
        };
        let (env_choice, eval_choice) = (EnvChoice::parse(&pc.env)?, pc.eval_env()?);
        for (what, c) in [("env", &env_choice), ("eval env", &eval_choice)] {
            if c.velocity_frame() != first_choice.velocity_frame() {
                return Err(Error::invalid(
                    field(what, ".velocity_frame"),
                    format!("\"{}\"", c.velocity_frame().name()),
                    format!(
                        "every env of a run needs the training env's \"{}\": the velocity entries \
                         would hold another quantity",
                        first_choice.velocity_frame().name()
                    ),
                ));
            }
            if c.lookahead_targets() != first_choice.lookahead_targets() {
                return Err(Error::invalid(
                    field(what, ".lookahead_targets"),
                    c.lookahead_targets(),
                    format!(
                        "every env of a run needs the training env's {}: the observation entries \
                         would mean something else",
                        first_choice.lookahead_targets()
                    ),
                ));
            }
        }
        let env = env_choice.make_vec_env(1, pc.seed, 1)?;
        let eval = eval_choice.make_vec_env(1, pc.eval.seed, 1)?;
        for (what, e) in [("env", &env), ("eval env", &eval)] {
            if (e.obs_dim(), e.action_dim()) != dims {
                return Err(Error::invalid(
                    field(what, ""),
                    format!(
                        "observation length {}, action length {}",
                        e.obs_dim(),
                        e.action_dim()
                    ),
                    format!(
                        "every env of a run needs the first's sizes ({}, {}): the policy is shared",
                        dims.0, dims.1
                    ),
                ));
            }
        }
        let mut env = env;
        if k > 0 && !cfg.phases()[k].restart {
            carry_episodes(prev.as_ref(), env.as_mut(), k)?;
        }
        prev = env;
    }
    Ok(dims)
}

fn init_from(
    cfg: &TrainConfig,
    learner: &mut Learner,
    kind: &str,
    observer: &mut dyn TrainObserver,
) -> Result<()> {
    let Some(path) = &cfg.train.init_from else {
        return Ok(());
    };
    // A missing or unreadable file names the config key that asked for it.
    let ck = Checkpoint::read(path).map_err(|e| match e {
        Error::Io { path, source } => {
            let msg = format!("train.init_from (or --init-from): {source}");
            Error::io(path, std::io::Error::new(source.kind(), msg))
        }
        other => other,
    })?;
    ck.check_dims(kind, learner.net.obs_dim(), learner.net.action_dim())?;
    ck.check_policy_compat(&cfg.policy)?;
    ck.load_weights(&mut learner.net)?;
    if cfg.train.init_load == InitLoad::WeightsAndOptimizer {
        ck.load_adam(&learner.net, &mut learner.adam)?;
        if let Some(note) = learner.adopt_optimizer_settings() {
            observer.on_message(&note);
        }
    }
    if let (Some(v), Some(off)) = (cfg.train.init_log_std, learner.net.log_std_offset()) {
        let na = learner.net.action_dim();
        learner.net.params[off..off + na]
            .iter_mut()
            .for_each(|p| *p = v as f32);
        observer.on_message(&format!("logσ of every action set to {v} (train.init_log_std)"));
    }
    match (ck.obs_norm()?, cfg.policy.obs_norm) {
        (Some(s), true) => learner.obs_norm = Some(s),
        (Some(_), false) => {
            return Err(Error::invalid(
                "train.init_from",
                path.display(),
                "was trained with policy.obs_norm = true; set it here too",
            ))
        }
        (None, true) => observer.on_message("init_from has no observation statistics; starting them fresh"),
        (None, false) => {}
    }
    match (ck.config.critic_extra(), cfg.critic_extra()) {
        (0, e) if e > 0 => observer.on_message(&format!(
            "warm start of a critic that saw only the observation: its first layer gets {e} zero columns \
             for the course inputs (policy.critic_course = {}; docs/training.md, A critic that sees the course)",
            cfg.policy.critic_course
        )),
        (a, b) if a == b && a > 0 => {
            learner.critic_norm = ck.critic_norm()?.filter(|_| cfg.policy.obs_norm);
        }
        _ => {}
    }
    if ck.config.policy.hidden != cfg.policy.hidden {
        observer.on_message(&format!(
            "warm start into wider hidden layers {:?} → {:?}: the new units' outgoing weights are 0, so \
             the network computes what the stored one did (docs/training.md, Wider layers on a warm start)",
            ck.config.policy.hidden, cfg.policy.hidden
        ));
    }
    let (trained, first) = (
        super::warm_start::trained_env(&ck.config)?,
        EnvChoice::parse(&cfg.phase_config(0).env)?,
    );
    super::warm_start::check_velocity_frame(
        trained.velocity_frame(),
        first.velocity_frame(),
        &format!("train.init_from {}", path.display()),
    )?;
    let (from, to) = (trained.lookahead_targets(), first.lookahead_targets());
    if let Some(note) = super::warm_start::adapt_lookahead(learner, from, to)? {
        observer.on_message(&note);
    }
    if ck.meta.env_kind != kind {
        observer.on_message(&format!(
            "warm start from a `{}` policy on `{kind}`",
            ck.meta.env_kind
        ));
    }
    observer.on_message(&format!(
        "initialised from {} (step {}, {})",
        path.display(),
        ck.meta.step,
        match cfg.train.init_load {
            InitLoad::WeightsAndOptimizer => "weights and ADAM state",
            InitLoad::Weights => "weights only",
        }
    ));
    Ok(())
}

/// Open the run in `out`: a new one (after `init_from`), or the one its checkpoint continues.
fn open_run<'a>(
    cfg: &TrainConfig,
    opts: &TrainOptions,
    (od, na): (usize, usize),
    observer: &'a mut dyn TrainObserver,
) -> Result<Run<'a>> {
    let out = opts.out_dir.clone();
    let ckpt_path = out.join("checkpoint.safetensors");
    let n = cfg.ppo.num_envs;
    let ck = if opts.resume {
        if !ckpt_path.exists() {
            return Err(Error::Other(format!(
                "{}: nothing to resume (no checkpoint.safetensors)",
                out.display()
            )));
        }
        Some(Checkpoint::read(&ckpt_path)?)
    } else {
        if ckpt_path.exists() {
            return Err(Error::Other(format!(
                "{} already holds a run (checkpoint.safetensors); pass --resume to continue it or choose another --out",
                out.display()
            )));
        }
        None
    };
    let mut state = match &ck {
        None => RunState {
            curriculum: CurriculumState::first(cfg),
            ..RunState::default()
        },
        Some(ck) => match serde_json::from_value::<RunState>(ck.meta.run.clone()) {
            Ok(s) => s,
            Err(e) => {
                observer.on_message(&format!(
                    "the checkpoint's run bookkeeping does not parse ({e}); the episode statistics of the \
                     next train.csv row start from zero"
                ));
                RunState::default()
            }
        },
    };
    if cfg.curriculum.is_some() && state.curriculum.is_none() {
        state.curriculum = CurriculumState::first(cfg);
    }
    if let Some(c) = state
        .curriculum
        .as_ref()
        .filter(|c| c.phase >= cfg.phases().len())
    {
        return Err(Error::Other(format!(
            "{}: the checkpoint is in phase {} of a curriculum of {} phase(s)",
            ckpt_path.display(),
            c.phase,
            cfg.phases().len()
        )));
    }
    let phase_cfg = cfg.phase_config(state.curriculum.as_ref().map_or(0, |c| c.phase));
    let choice = EnvChoice::parse(&phase_cfg.env)?;
    let mut env = choice.make_vec_env(n, phase_cfg.seed, cfg.threads)?;
    let mut learner = Learner::new(&phase_cfg, od, na)?;
    let mut obs = vec![0.0; n * od];
    let header = |base| metrics::header(base, cfg.curriculum.is_some());
    let (train_header, eval_header) = (header(TRAIN_HEADER), header(EVAL_HEADER));
    let (train_csv, eval_csv);
    if let Some(ck) = &ck {
        let diffs = ck.config.resume_differences(&phase_cfg);
        if !diffs.is_empty() {
            return Err(Error::Other(format!(
                "{}: the config differs from the checkpoint's in {}; resume with the original config \
                 (only train.total_steps, train.checkpoint_every, train.keep_checkpoints, eval.every and \
                 threads may change)",
                ckpt_path.display(),
                diffs.join(", ")
            )));
        }
        if ck.meta.env_kind != choice.kind_name() {
            return Err(Error::Other(format!(
                "checkpoint is for env `{}`",
                ck.meta.env_kind
            )));
        }
        ck.check_dims(choice.kind_name(), od, na)?;
        obs = ck.restore(&mut learner)?;
        let restored = match &ck.meta.env_state {
            Some(s) => env.load_state(s),
            None => Err(Error::Other("the checkpoint holds no environment state".into())),
        };
        if let Err(e) = restored {
            if !opts.accept_fresh_episodes {
                return Err(Error::Other(format!(
                    "{}: {e}; the environments cannot be restored, so the resumed run would not be exact. \
                     Pass --accept-fresh-episodes to resume with fresh episodes (the {} steps of the \
                     rollout in progress are then discarded)",
                    ckpt_path.display(),
                    learner.buffer.len
                )));
            }
            // Fresh episodes from new streams; the partial rollout belongs to the old ones.
            let seed = phase_cfg.seed ^ learner.step.wrapping_mul(0x9E37_79B9_7F4A_7C15);
            env = choice.make_vec_env(n, seed, cfg.threads)?;
            env.reset_all(&mut obs);
            observer.on_message(&format!(
                "{e}; resuming with fresh episodes (the {} steps of the rollout in progress are discarded)",
                learner.buffer.len
            ));
            learner.buffer.clear();
        }
        let mut resume_csv = |name: &str, header: &[&str]| -> Result<CsvLog> {
            let (log, torn) = CsvLog::resume(&out.join(name), header, learner.step)?;
            if let Some(row) = torn {
                observer.on_message(&format!(
                    "{name}: dropped a partial last row written after the checkpoint: `{row}`"
                ));
            }
            Ok(log)
        };
        train_csv = resume_csv("train.csv", &train_header)?;
        eval_csv = resume_csv("eval.csv", &eval_header)?;
        if let Some(snap) = snapshot_path(&out, cfg, learner.step).filter(|p| !p.exists()) {
            write_atomic(&snap, ck.bytes())?;
            observer.on_message(&format!("wrote the missing snapshot {}", snap.display()));
        }
        observer.on_message(&format!("resumed {} at step {}", out.display(), learner.step));
    } else {
        init_from(cfg, &mut learner, choice.kind_name(), observer)?;
        env.reset_all(&mut obs);
        train_csv = CsvLog::create(&out.join("train.csv"), &train_header)?;
        eval_csv = CsvLog::create(&out.join("eval.csv"), &eval_header)?;
    }
    write_atomic(&out.join("config.toml"), cfg.to_toml_string()?.as_bytes())?;
    let tensorboard = EventWriter::create(&out)?;
    Ok(Run {
        cfg: cfg.clone(),
        eval_choice: phase_cfg.eval_env()?,
        choice,
        out,
        learner,
        env,
        obs,
        state,
        train_header,
        eval_header,
        train_csv,
        eval_csv,
        tensorboard,
        finished: Vec::with_capacity(4 * n),
        stop: opts.stop.clone(),
        observer,
    })
}

/// Run (or resume) training as configured (see the module docs).
pub fn train(
    cfg: &TrainConfig,
    opts: &TrainOptions,
    observer: &mut dyn TrainObserver,
) -> Result<TrainSummary> {
    cfg.validate()?;
    let t_start = Instant::now();
    let dims = check_phase_envs(cfg)?;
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
    let mut run = open_run(cfg, opts, dims, observer)?;
    let start_step = run.learner.step;
    run.observer.on_start(start_step, cfg.train.total_steps, n);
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
            run.observer.on_csv_row("train.csv", &row);
            run.observer.on_update(step, &st, &run.state.episodes);
            run.state.episodes = EpisodeAccumulator::default();
        }
        if !run.evaluate_and_advance(run.eval_due(step))? {
            stopped = true;
            break;
        }
        if step % cfg.train.checkpoint_every == 0 {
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
        last_eval: run
            .state
            .last_eval_step
            .zip(run.state.last_eval.map(|a| metrics_from_array(&a.map(|n| n.0)))),
        checkpoint: run.checkpoint_path(),
        wall,
        steps_this_run,
        transitions_per_s: (steps_this_run * n as u64) as f64 / wall.as_secs_f64().max(1e-9),
        times: run.learner.times,
    };
    run.observer.on_finish(&summary);
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toy(total: u64) -> TrainConfig {
        let mut c = TrainConfig::from_toml_str(
            include_str!("../../configs/point_mass.toml"),
            Path::new("point_mass.toml"),
        )
        .unwrap();
        c.train.total_steps = total;
        c
    }

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("flyonic-run-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn read(d: &Path, f: &str) -> String {
        std::fs::read_to_string(d.join(f)).unwrap()
    }

    /// Same config and seed ⇒ byte-identical metrics, for 1 and 2 threads; an interrupted and
    /// resumed run writes the same files as an uninterrupted one.
    #[test]
    fn runs_are_deterministic_and_resume_exactly() {
        let cfg = toy(640);
        let a = dir("a");
        let sa = train(
            &cfg,
            &TrainOptions {
                out_dir: a.clone(),
                ..Default::default()
            },
            &mut Silent,
        )
        .unwrap();
        assert_eq!(
            (sa.steps, sa.updates),
            (640, 9),
            "updates at steps 65, 129, …, 577"
        );
        let mut one = cfg.clone();
        one.threads = 1;
        let b = dir("b");
        train(
            &one,
            &TrainOptions {
                out_dir: b.clone(),
                ..Default::default()
            },
            &mut Silent,
        )
        .unwrap();
        for f in ["train.csv", "eval.csv"] {
            assert_eq!(read(&a, f), read(&b, f), "{f} differs between 2 and 1 threads");
        }
        assert_eq!(read(&a, "train.csv").lines().count(), 10);
        // eval.every = 1600 > 640: only the final evaluation (header + 1 row).
        assert_eq!(read(&a, "eval.csv").lines().count(), 2);

        // Stop after 300 steps (mid-rollout), then resume to 640.
        let c = dir("c");
        let mut part = cfg.clone();
        part.train.total_steps = 300;
        let s1 = train(
            &part,
            &TrainOptions {
                out_dir: c.clone(),
                ..Default::default()
            },
            &mut Silent,
        )
        .unwrap();
        assert_eq!(s1.steps, 300);
        // total_steps may change on resume; nothing else.
        let s2 = train(
            &cfg,
            &TrainOptions {
                out_dir: c.clone(),
                resume: true,
                ..Default::default()
            },
            &mut Silent,
        )
        .unwrap();
        assert_eq!(s2.steps, 640);
        assert_eq!(read(&a, "train.csv"), read(&c, "train.csv"));
        // The uninterrupted run evaluated only at the end; the interrupted one also at 300.
        let ea: Vec<String> = read(&a, "eval.csv").lines().map(String::from).collect();
        let ec: Vec<String> = read(&c, "eval.csv").lines().map(String::from).collect();
        assert_eq!(ea.last(), ec.last());
        assert!(
            a.join("plots/success_rate.svg").exists() && !a.join("checkpoints/step_640.safetensors").exists()
        );
        let wa = Checkpoint::read(&a.join("checkpoint.safetensors")).unwrap();
        let wc = Checkpoint::read(&c.join("checkpoint.safetensors")).unwrap();
        assert_eq!(wa.policy().unwrap().net.params, wc.policy().unwrap().net.params);
    }

    /// An evaluation without successes has NaN metrics; the run state still goes through JSON
    /// (the checkpoint's metadata) and back, and so do the episode statistics next to it.
    #[test]
    fn run_state_with_nan_metrics_round_trips() {
        let st = RunState {
            episodes: EpisodeAccumulator {
                count: 3,
                return_sum: -1.25,
                length_sum: 40.0,
                successes: 0,
            },
            last_eval_step: Some(80),
            last_eval: Some([4.0, 0.0, f64::NAN, f64::NAN, f64::NAN, -17.5, 12.25].map(Num)),
            eval_pending: false,
            curriculum: None,
        };
        let text = serde_json::to_string(&serde_json::to_value(&st).unwrap()).unwrap();
        let back: RunState = serde_json::from_value(serde_json::from_str(&text).unwrap()).unwrap();
        assert_eq!((back.episodes, back.last_eval_step), (st.episodes, Some(80)));
        let (a, b) = (
            back.last_eval.unwrap().map(|n| n.0),
            st.last_eval.unwrap().map(|n| n.0),
        );
        for (x, y) in a.iter().zip(&b) {
            assert!(x == y || (x.is_nan() && y.is_nan()), "{a:?} vs {b:?}");
        }
        // Checkpoints written before NaN was stored as "NaN" hold `null` there (serde_json's NaN).
        let mut old = serde_json::to_value(&st).unwrap();
        old["last_eval"][2] = serde_json::Value::Null;
        let back: RunState = serde_json::from_value(old).unwrap();
        assert!(back.last_eval.unwrap()[2].0.is_nan());
        let none: RunState =
            serde_json::from_str(&serde_json::to_string(&RunState::default()).unwrap()).unwrap();
        assert!(none.last_eval.is_none());
    }

    #[test]
    fn stop_flag_leaves_a_resumable_checkpoint_and_bad_resumes_are_refused() {
        let cfg = toy(640);
        let d = dir("stop");
        let stop = Arc::new(AtomicBool::new(true));
        let s = train(
            &cfg,
            &TrainOptions {
                out_dir: d.clone(),
                stop: Some(stop),
                ..Default::default()
            },
            &mut Silent,
        )
        .unwrap();
        assert!(s.stopped && s.steps == 0 && d.join("checkpoint.safetensors").exists());
        // A fresh run into the same directory is refused.
        let e = train(
            &cfg,
            &TrainOptions {
                out_dir: d.clone(),
                ..Default::default()
            },
            &mut Silent,
        )
        .unwrap_err();
        assert!(e.to_string().contains("--resume"), "{e}");
        // Resuming with another learning rate is refused, naming the field.
        let mut other = cfg.clone();
        other.ppo.lr = 1e-2;
        let e = train(
            &other,
            &TrainOptions {
                out_dir: d.clone(),
                resume: true,
                ..Default::default()
            },
            &mut Silent,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("ppo.lr"), "{e}");
        // Warm start into fewer hidden layers is refused, naming the key and both widths.
        let mut warm = cfg.clone();
        warm.policy.hidden = vec![8];
        warm.train.init_from = Some(d.join("checkpoint.safetensors"));
        let e = train(
            &warm,
            &TrainOptions {
                out_dir: dir("warm"),
                ..Default::default()
            },
            &mut Silent,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("policy.hidden") && e.contains("[8]") && e.contains("[32, 32]"),
            "{e}"
        );
    }

    /// Curriculum warm start: weights and ADAM moments come from the checkpoint, the step count
    /// restarts at 0 (docs/training.md, curriculum).
    #[test]
    fn init_from_copies_weights_and_adam_and_restarts_the_step_count() {
        let cfg = toy(200);
        let d = dir("slow");
        train(
            &cfg,
            &TrainOptions {
                out_dir: d.clone(),
                ..Default::default()
            },
            &mut Silent,
        )
        .unwrap();
        let ck = Checkpoint::read(&d.join("checkpoint.safetensors")).unwrap();
        let mut fast = cfg.clone();
        fast.train.init_from = Some(d.join("checkpoint.safetensors"));
        let mut l = Learner::new(&fast, 2, 1).unwrap();
        init_from(&fast, &mut l, "point_mass", &mut Silent).unwrap();
        let mut expect = Learner::new(&cfg, 2, 1).unwrap();
        ck.restore(&mut expect).unwrap();
        assert_eq!(l.net.params, expect.net.params);
        assert_eq!(
            (l.adam.m.clone(), l.adam.v.clone(), l.adam.steps),
            (expect.adam.m, expect.adam.v, 3 * 4 * 4)
        );
        assert_eq!((l.step, l.updates, l.buffer.len), (0, 0, 0));
        fast.train.init_load = InitLoad::Weights;
        let mut w = Learner::new(&fast, 2, 1).unwrap();
        init_from(&fast, &mut w, "point_mass", &mut Silent).unwrap();
        assert_eq!((w.adam.steps, w.net.params == expect.net.params), (0, true));
        // Same tensor shapes but another activation: refused before any weight is copied.
        let mut relu = fast.clone();
        relu.policy.activation = match cfg.policy.activation {
            crate::policy::Activation::Relu => crate::policy::Activation::Tanh,
            _ => crate::policy::Activation::Relu,
        };
        let mut r = Learner::new(&relu, 2, 1).unwrap();
        let before = r.net.params.clone();
        let e = init_from(&relu, &mut r, "point_mass", &mut Silent)
            .unwrap_err()
            .to_string();
        assert!(e.contains("policy.activation"), "{e}");
        assert_eq!(r.net.params, before);
    }

    /// A warm start into wider layers says so and trains the new units: after a few updates the
    /// outputs read them (the new columns of `actor.mu.weight` are no longer 0).
    #[test]
    fn a_widened_warm_start_trains_the_new_units() {
        let cfg = toy(200);
        let d = dir("narrow");
        train(&cfg, &fresh_opts(&d), &mut Silent).unwrap();
        let mut wide = cfg.clone();
        wide.policy.hidden = vec![40, 36];
        wide.train.init_from = Some(d.join("checkpoint.safetensors"));
        let d2 = dir("wide");
        let mut log = Script::default();
        train(&wide, &fresh_opts(&d2), &mut log).unwrap();
        assert!(
            log.messages
                .iter()
                .any(|m| m.contains("wider hidden layers [32, 32] → [40, 36]")),
            "{:?}",
            log.messages
        );
        let net = Checkpoint::read(&d2.join("checkpoint.safetensors"))
            .unwrap()
            .policy()
            .unwrap()
            .net;
        let mu = net
            .tensors()
            .iter()
            .find(|t| t.name == "actor.mu.weight")
            .unwrap();
        assert_eq!(mu.shape, [1, 36]);
        assert!(net.params[mu.offset + 32..mu.offset + 36]
            .iter()
            .all(|&w| w != 0.0));
    }

    fn resume_opts(d: &Path) -> TrainOptions {
        TrainOptions {
            out_dir: d.to_path_buf(),
            resume: true,
            ..Default::default()
        }
    }

    fn fresh_opts(d: &Path) -> TrainOptions {
        TrainOptions {
            out_dir: d.to_path_buf(),
            ..Default::default()
        }
    }

    /// Records messages; sets `stop` when the update at `stop_at` is reported (that is, just
    /// before the evaluation of the same step starts).
    #[derive(Default)]
    struct Script {
        messages: Vec<String>,
        stop_at: Option<(u64, Arc<AtomicBool>)>,
    }

    impl TrainObserver for Script {
        fn on_update(&mut self, step: u64, _: &UpdateStats, _: &EpisodeAccumulator) {
            if let Some((at, stop)) = &self.stop_at {
                if *at == step {
                    stop.store(true, Ordering::SeqCst);
                }
            }
        }

        fn on_message(&mut self, msg: &str) {
            self.messages.push(msg.to_string());
        }
    }

    #[test]
    fn the_run_directory_lock_is_exclusive_and_names_the_holder() {
        let d = dir("lock");
        std::fs::create_dir_all(&d).unwrap();
        let (held, warning) = lock_run_dir(&d).unwrap();
        assert_eq!(warning, None);
        assert_eq!(read(&d, ".lock"), format!("{}\n", std::process::id()));
        // A second lock (here from the same process: flock locks belong to the open file) fails,
        // after the retries for a holder under our own PID (49 sleeps of 20 ms), naming this process.
        let t = std::time::Instant::now();
        let e = lock_run_dir(&d).unwrap_err().to_string();
        assert!(t.elapsed() >= Duration::from_millis(980), "{:?}", t.elapsed());
        assert!(
            e.contains(&format!(
                "another run in this process (PID {})",
                std::process::id()
            )) && e.contains("--out"),
            "{e}"
        );
        let e = train(&toy(10), &fresh_opts(&d), &mut Silent)
            .unwrap_err()
            .to_string();
        assert!(e.contains("in use by another"), "{e}");
        drop(held);
        train(&toy(10), &fresh_opts(&d), &mut Silent).unwrap();
    }

    /// Snapshots go first, a missing one is written on resume, and stale temporaries of our own
    /// names are removed (others are left alone).
    #[test]
    fn snapshots_survive_and_stale_temporaries_are_removed() {
        let mut cfg = toy(320);
        cfg.train.checkpoint_every = 160;
        let d = dir("snap");
        // The latest checkpoint cannot be written (a directory in the way of its temporary):
        // the snapshot of the same step is already on disk.
        std::fs::create_dir_all(d.join("checkpoint.safetensors.tmp")).unwrap();
        let e = train(&cfg, &fresh_opts(&d), &mut Silent).unwrap_err().to_string();
        assert!(e.contains("checkpoint.safetensors.tmp"), "{e}");
        assert!(d.join("checkpoints/step_160.safetensors").exists());
        assert!(!d.join("checkpoint.safetensors").exists());
        std::fs::remove_dir(d.join("checkpoint.safetensors.tmp")).unwrap();

        train(&cfg, &fresh_opts(&d), &mut Silent).unwrap();
        let latest = std::fs::read(d.join("checkpoint.safetensors")).unwrap();
        assert_eq!(
            std::fs::read(d.join("checkpoints/step_320.safetensors")).unwrap(),
            latest
        );
        // As if killed between the two writes of an older build, and with temporaries left over.
        std::fs::remove_file(d.join("checkpoints/step_320.safetensors")).unwrap();
        let ours = [
            "checkpoint.safetensors.tmp",
            "train.csv.tmp",
            "config.toml.tmp",
            "checkpoints/step_480.safetensors.tmp",
            "plots/return.svg.tmp",
        ];
        let theirs = [
            "notes.tmp",
            "checkpoints/mine.tmp",
            "checkpoints/step_x.safetensors.tmp",
        ];
        for f in ours.iter().chain(&theirs) {
            std::fs::write(d.join(f), "partial").unwrap();
        }
        let mut script = Script::default();
        let mut more = cfg.clone();
        more.train.total_steps = 400;
        train(&more, &resume_opts(&d), &mut script).unwrap();
        assert_eq!(
            std::fs::read(d.join("checkpoints/step_320.safetensors")).unwrap(),
            latest
        );
        assert!(ours.iter().all(|f| !d.join(f).exists()));
        assert!(theirs.iter().all(|f| d.join(f).exists()));
        assert!(
            script
                .messages
                .iter()
                .any(|m| m.contains("removed 5 temporary file(s)"))
                && script.messages.iter().any(|m| m.contains("missing snapshot")),
            "{:?}",
            script.messages
        );
    }

    #[test]
    fn an_unrestorable_environment_state_is_an_error_unless_accepted() {
        let cfg = toy(100);
        let d = dir("envstate");
        train(&cfg, &fresh_opts(&d), &mut Silent).unwrap();
        // Rewrite the checkpoint with a garbled environment state.
        let p = d.join("checkpoint.safetensors");
        let ck = Checkpoint::read(&p).unwrap();
        let mut l = Learner::new(&cfg, 2, 1).unwrap();
        let obs = ck.restore(&mut l).unwrap();
        let garbled = Some(serde_json::json!({"format": "something else"}));
        checkpoint::save(&p, &l, "point_mass", &obs, garbled, ck.meta.run.clone()).unwrap();
        let more = toy(200);
        let e = train(&more, &resume_opts(&d), &mut Silent)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("checkpoint.safetensors") && e.contains("--accept-fresh-episodes"),
            "{e}"
        );
        let mut script = Script::default();
        let opts = TrainOptions {
            accept_fresh_episodes: true,
            ..resume_opts(&d)
        };
        assert_eq!(train(&more, &opts, &mut script).unwrap().steps, 200);
        assert!(
            script.messages.iter().any(|m| m.contains("fresh episodes")),
            "{:?}",
            script.messages
        );
    }

    /// A stop request ends even the largest evaluation (10⁷ episodes) after one vector step: the
    /// loop asks the env, not the episode count, when to end (it used to fly 10⁷/N cheap but
    /// policy-driven steps, 10–13 s under load).
    #[test]
    fn a_stop_request_ends_a_ten_million_episode_evaluation_after_one_step() {
        use crate::trainer::evaluate::{run_actor_episodes, MAX_EPISODES};
        use crate::trainer::toy_env::{PointMassConfig, PointMassVec};
        let mut inner = PointMassVec::new(&PointMassConfig::default(), 4, 1);
        let stop = AtomicBool::new(true);
        let mut env = StopOnRequest {
            env: &mut inner,
            stop: Some(&stop),
            abandoned: false,
        };
        let mut calls = 0;
        let eps = run_actor_episodes(&mut env, MAX_EPISODES, |_, _, _| {
            calls += 1;
            Ok(())
        })
        .unwrap();
        assert!(env.abandoned);
        assert_eq!((calls, eps.len()), (1, 4));
    }

    /// A stop request during an evaluation abandons it (no row, the checkpoint owes it); the
    /// resumed run evaluates first and writes what an uninterrupted run writes.
    #[test]
    fn a_stop_during_an_evaluation_abandons_it_and_resume_redoes_it_exactly() {
        let mut cfg = toy(200);
        cfg.eval.every = 65; // the first update is at step 65 too, so the stop comes just before it
        let a = dir("eval-a");
        train(&cfg, &fresh_opts(&a), &mut Silent).unwrap();
        assert_eq!(
            read(&a, "eval.csv").lines().count(),
            1 + 4,
            "evaluations at 65, 130, 195, 200"
        );

        let b = dir("eval-b");
        let stop = Arc::new(AtomicBool::new(false));
        let mut script = Script {
            stop_at: Some((65, Arc::clone(&stop))),
            ..Default::default()
        };
        let opts = TrainOptions {
            stop: Some(stop),
            ..fresh_opts(&b)
        };
        let s = train(&cfg, &opts, &mut script).unwrap();
        assert!(s.stopped && s.steps == 65 && s.last_eval.is_none());
        assert_eq!(
            read(&b, "eval.csv").lines().count(),
            1,
            "no row for the abandoned evaluation"
        );
        assert!(
            script
                .messages
                .iter()
                .any(|m| m.contains("evaluation at step 65 is abandoned")),
            "{:?}",
            script.messages
        );
        let ck = Checkpoint::read(&b.join("checkpoint.safetensors")).unwrap();
        assert_eq!(ck.meta.run["eval_pending"], true);
        train(&cfg, &resume_opts(&b), &mut Silent).unwrap();
        for f in ["train.csv", "eval.csv"] {
            assert_eq!(read(&a, f), read(&b, f), "{f}");
        }
        let wa = Checkpoint::read(&a.join("checkpoint.safetensors")).unwrap();
        let wb = Checkpoint::read(&b.join("checkpoint.safetensors")).unwrap();
        assert_eq!(wa.policy().unwrap().net.params, wb.policy().unwrap().net.params);
        assert_eq!(wb.meta.run["eval_pending"], false);
    }
}
