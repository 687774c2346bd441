//! `flyonic._native.train`: `flyonic::train::train` from Python.
//!
//! The trainer runs on a worker thread without the GIL. The calling thread waits for it with the
//! GIL released, and between waits runs what needs Python: the user's callback (called with each
//! `train.csv` / `eval.csv` row while the trainer waits for it, so rows arrive in order and
//! training pauses during the call), log messages, and the check for Ctrl-C. A `KeyboardInterrupt`
//! or an exception from the callback sets the trainer's stop flag: it finishes the current step,
//! writes a checkpoint of exactly that state (resumable with `resume=True`) and returns, and then
//! the exception is raised.

use crate::config::{toml_source, TomlSource};
use crate::errors::to_py;
use crate::evaluate::metrics_dict;
use flyonic::config::TrainConfig;
use flyonic::plot::curves::PlotCurves;
use flyonic::train::{train as run_training, TrainObserver, TrainOptions, TrainSummary};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::time::Duration;

/// What the trainer thread sends to the calling thread.
enum Msg {
    /// A row appended to `train.csv` or `eval.csv`, with the file's header; the trainer waits
    /// for the reply.
    Row(&'static str, Vec<&'static str>, Vec<String>),
    /// A message for the `flyonic` logger.
    Log(String),
    /// The run is over.
    Done(flyonic::Result<TrainSummary>),
}

/// Forwards the trainer's rows and messages to the calling thread.
struct Forward {
    tx: Sender<Msg>,
    reply: Receiver<()>,
}

impl TrainObserver for Forward {
    fn on_csv_row(&mut self, file: &'static str, header: &[&'static str], row: &[String]) {
        if self
            .tx
            .send(Msg::Row(file, header.to_vec(), row.to_vec()))
            .is_ok()
        {
            let _ = self.reply.recv();
        }
    }
    fn on_message(&mut self, msg: &str) {
        let _ = self.tx.send(Msg::Log(msg.to_string()));
    }
}

/// The integer columns of `train.csv` and `eval.csv`.
const COUNTS: &[&str] = &["step", "transitions", "update", "episodes"];

/// A CSV row of `file` under `header` as a dict: `kind` ("train" or "eval"), then the columns: the
/// counts (`step`, `transitions`, `update`, `episodes`, and `phase` in a run with a curriculum) as
/// `int`, `phase_name` as `str`, the rest as `float` (`NaN` included).
fn row_dict<'py>(
    py: Python<'py>,
    file: &str,
    header: &[&str],
    values: &[String],
) -> PyResult<Bound<'py, PyDict>> {
    let kind = if file == "eval.csv" { "eval" } else { "train" };
    let d = PyDict::new(py);
    d.set_item("kind", kind)?;
    for (k, v) in header.iter().zip(values) {
        match (COUNTS.contains(k) || *k == "phase", v.parse::<u64>()) {
            (true, Ok(i)) => d.set_item(k, i)?,
            _ if *k == "phase_name" => d.set_item(k, v)?,
            _ => d.set_item(k, v.parse::<f64>().unwrap_or(f64::NAN))?,
        }
    }
    Ok(d)
}

/// The run's summary as a dict.
fn summary_dict<'py>(py: Python<'py>, s: &TrainSummary, out: &Path) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("out", out)?;
    d.set_item("checkpoint", &s.checkpoint)?;
    d.set_item("steps", s.steps)?;
    d.set_item("updates", s.updates)?;
    d.set_item("stopped", s.stopped)?;
    d.set_item("steps_this_run", s.steps_this_run)?;
    d.set_item("wall_s", s.wall.as_secs_f64())?;
    d.set_item("transitions_per_s", s.transitions_per_s)?;
    match &s.last_eval {
        Some((step, m)) => {
            let e = metrics_dict(py, m)?;
            e.set_item("step", step)?;
            d.set_item("last_eval", e)?
        }
        None => d.set_item("last_eval", py.None())?,
    }
    Ok(d)
}

/// Serve the trainer thread until it is done: call `callback` with each row, log its messages,
/// check for Ctrl-C. The first exception (from the callback or a `KeyboardInterrupt`) sets `stop`
/// and is returned beside the trainer's result.
fn pump(
    py: Python<'_>,
    mut rx: Receiver<Msg>,
    reply: Sender<()>,
    callback: Option<&Bound<'_, PyAny>>,
    stop: &AtomicBool,
) -> PyResult<(flyonic::Result<TrainSummary>, Option<PyErr>)> {
    let logger = py.import("logging")?.call_method1("getLogger", ("flyonic",))?;
    let mut raised: Option<PyErr> = None;
    loop {
        let (back, got) = py.detach(move || {
            let got = rx.recv_timeout(Duration::from_millis(50));
            (rx, got)
        });
        rx = back;
        let mut result = Ok(());
        match got {
            Ok(Msg::Row(file, header, values)) => {
                if let (Some(cb), None) = (callback, &raised) {
                    result = row_dict(py, file, &header, &values).and_then(|d| cb.call1((d,)).map(drop));
                }
                let _ = reply.send(());
            }
            Ok(Msg::Log(m)) => {
                logger.call_method1("info", (m,))?;
            }
            Ok(Msg::Done(r)) => return Ok((r, raised)),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "the trainer thread ended without a result",
                ))
            }
        }
        if let Err(e) = result.and_then(|()| py.check_signals()) {
            stop.store(true, Ordering::SeqCst);
            raised.get_or_insert(e);
        }
    }
}

/// Parse and validate a training config (a path, TOML text or a dict) with every default filled
/// in; returned as JSON text (`flyonic.load_config` turns it into a dict).
#[pyfunction]
fn load_config(config: &Bound<'_, PyAny>) -> PyResult<String> {
    let cfg = read_config(config)?.0;
    serde_json::to_string(&cfg).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The training config `config` names, and the default output directory (`runs/<file name>` for
/// a file).
fn read_config(config: &Bound<'_, PyAny>) -> PyResult<(TrainConfig, Option<PathBuf>)> {
    Ok(match toml_source(config, "config")? {
        TomlSource::Text { text, origin } => {
            (TrainConfig::from_toml_str(&text, &origin).map_err(to_py)?, None)
        }
        TomlSource::File(p) => (
            TrainConfig::from_toml_file(&p).map_err(to_py)?,
            p.file_stem().map(|s| Path::new("runs").join(s)),
        ),
    })
}

/// Train; see `flyonic.train` (training.py) for the arguments.
#[pyfunction]
#[pyo3(signature = (config, out=None, resume=false, callback=None, steps=None, seed=None, threads=None))]
#[allow(clippy::too_many_arguments)]
fn train<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    out: Option<PathBuf>,
    resume: bool,
    callback: Option<Bound<'py, PyAny>>,
    steps: Option<u64>,
    seed: Option<u64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    if let Some(cb) = &callback {
        if !cb.is_callable() {
            return Err(PyTypeError::new_err(
                "callback: must be callable (it gets one dict per CSV row)",
            ));
        }
    }
    let (mut cfg, default_out) = read_config(config)?;
    let out = out.or(default_out).ok_or_else(|| {
        PyTypeError::new_err(
            "out: required when the config is a dict or TOML text (the run's output directory)",
        )
    })?;
    if let Some(n) = steps {
        cfg.train.total_steps = n;
    }
    if let Some(s) = seed {
        cfg.seed = s;
    }
    if let Some(t) = threads {
        cfg.threads = t;
    }
    cfg.validate().map_err(to_py)?;
    let stop = Arc::new(AtomicBool::new(false));
    let opts = TrainOptions {
        out_dir: out.clone(),
        resume,
        stop: Some(Arc::clone(&stop)),
        // A resume whose saved environment state cannot be restored is an error, as in the CLI
        // without `--accept-fresh-episodes`.
        accept_fresh_episodes: false,
    };
    let (tx, rx) = channel::<Msg>();
    let (reply_tx, reply_rx) = channel::<()>();
    let (cfg, opts, stop) = (&cfg, &opts, &*stop);
    let (result, raised) = std::thread::scope(|scope| {
        scope.spawn(move || {
            let mut fwd = Forward {
                tx: tx.clone(),
                reply: reply_rx,
            };
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                run_training(cfg, opts, &mut PlotCurves(&mut fwd))
            }))
            .unwrap_or_else(|_| {
                Err(flyonic::Error::Other(
                    "internal error in the trainer (a bug; please report it)".into(),
                ))
            });
            let _ = tx.send(Msg::Done(r));
        });
        // On an error here the channels close and the stop flag is set, so the trainer ends soon.
        let r = pump(py, rx, reply_tx, callback.as_ref(), stop);
        if r.is_err() {
            stop.store(true, Ordering::SeqCst);
        }
        r
    })?;
    let summary = result.map_err(to_py)?;
    match raised {
        Some(e) if e.is_instance_of::<PyKeyboardInterrupt>(py) => Err(PyKeyboardInterrupt::new_err(format!(
            "training stopped at step {} with a checkpoint in {}; continue with flyonic.train(..., out={:?}, resume=True)",
            summary.steps,
            summary.checkpoint.display(),
            out.display().to_string()
        ))),
        Some(e) => Err(e),
        None => summary_dict(py, &summary, &out),
    }
}

/// Add this file's classes and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(train, m)?)?;
    m.add_function(wrap_pyfunction!(load_config, m)?)
}
