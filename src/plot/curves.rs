//! The training-curve plots of a run, redrawn from its CSV files after each evaluation:
//!
//! ```text
//! OUT/plots/success_rate.svg         success rate with its 95 % Wilson interval (eval.csv)
//! OUT/plots/avg_velocity.svg         average velocity of the successful flights (eval.csv)
//! OUT/plots/completion_time.svg      average and best completion time (eval.csv)
//! OUT/plots/return.svg               mean evaluation return (eval.csv)
//! OUT/plots/train_return.svg         mean return of the training episodes per update (train.csv)
//! OUT/plots/train_entropy.svg        policy entropy per update (train.csv)
//! OUT/plots/train_approx_kl.svg      approximate KL divergence per update (train.csv)
//! OUT/plots/train_clip_frac.svg      fraction of clipped ratios per update (train.csv)
//! OUT/plots/train_explained_variance.svg   explained variance of the value function (train.csv)
//! ```
//!
//! The first four are the paper's Fig. 3; the `train_*` ones have a point per PPO update, so a
//! young run shows curves before its evaluations do, drawn faint under their trailing mean over
//! [`SMOOTHING`] updates. Every chart names its run and config under its title and spans the same
//! steps (0 to the run's last row); a velocity or time point made of fewer than
//! [`FEW_SUCCESSES`] successful flights is labelled with their count (`n = 3`). In a run with a
//! curriculum every chart marks the start of each phase after the first with a dashed vertical line
//! labelled with its name.

use crate::eval::protocol::EvalMetrics;
use crate::io::write_atomic;
use crate::plot::line::{Band, LineChart, Marker, Series};
use crate::train::metrics::{read_columns, EpisodeAccumulator, EVAL_HEADER};
use crate::train::ppo::UpdateStats;
use crate::train::run::{TrainObserver, TrainSummary};
use crate::Result;
use std::path::Path;

/// An observer that redraws the run's curves ([`render_with_phases`]) after each evaluation and
/// passes every event on to `inner`: what `flyonic train` and Python's `flyonic.train` run with.
pub struct PlotCurves<'a>(pub &'a mut dyn TrainObserver);

impl TrainObserver for PlotCurves<'_> {
    fn on_start(&mut self, step: u64, total: u64, num_envs: usize) {
        self.0.on_start(step, total, num_envs)
    }
    fn on_progress(&mut self, step: u64) {
        self.0.on_progress(step)
    }
    fn on_update(&mut self, step: u64, stats: &UpdateStats, episodes: &EpisodeAccumulator) {
        self.0.on_update(step, stats, episodes)
    }
    fn on_resumed(&mut self, step: u64, last_eval: Option<(u64, &EvalMetrics)>) {
        self.0.on_resumed(step, last_eval)
    }
    fn on_eval(&mut self, step: u64, metrics: &EvalMetrics) {
        self.0.on_eval(step, metrics)
    }
    fn on_metrics_written(&mut self, out: &Path, phases: &[(f64, String)]) -> Result<()> {
        render_with_phases(out, phases)?;
        self.0.on_metrics_written(out, phases)
    }
    fn on_csv_row(&mut self, file: &'static str, header: &[&'static str], row: &[String]) {
        self.0.on_csv_row(file, header, row)
    }
    fn on_checkpoint(&mut self, step: u64, path: &Path) {
        self.0.on_checkpoint(step, path)
    }
    fn on_message(&mut self, msg: &str) {
        self.0.on_message(msg)
    }
    fn on_finish(&mut self, summary: &TrainSummary) {
        self.0.on_finish(summary)
    }
}

/// Updates in the trailing mean drawn over each `train_*` curve.
pub const SMOOTHING: usize = 20;
/// Below this many successful flights a velocity or time point shows its count.
pub const FEW_SUCCESSES: f64 = 10.0;

/// The subtitle of a run's charts: its directory and config (`run NAME · config.toml: env E,
/// seed S`; what of it cannot be read is left out).
fn run_subtitle(out: &Path) -> String {
    let name = out
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| out.display().to_string());
    let cfg: Option<toml::Table> = crate::io::read_config_text(&out.join("config.toml"))
        .ok()
        .and_then(|t| t.parse().ok());
    let Some(cfg) = cfg else {
        return format!("run {name}");
    };
    let env = cfg
        .get("env")
        .and_then(|e| e.get("env"))
        .and_then(|v| v.as_str())
        .unwrap_or("?");
    let seed = cfg
        .get("seed")
        .and_then(|v| v.as_integer())
        .map_or("?".into(), |s| s.to_string());
    let phases = cfg
        .get("curriculum")
        .and_then(|c| c.get("phase"))
        .and_then(|p| p.as_array())
        .map_or(String::new(), |p| format!(", {} phases", p.len()));
    format!("run {name} · its config.toml: env {env}, seed {seed}{phases}")
}

/// z of the two-sided 95 % normal quantile.
const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of a success rate `p` observed in `n` episodes, at normal quantile
/// `z`:
///
/// ```text
/// centre = (p + z²/2n) / (1 + z²/n),   half width = z/(1 + z²/n) · √(p(1−p)/n + z²/4n²)
/// ```
///
/// It stays inside [0, 1] and has width > 0 at p = 0 and p = 1 (unlike the normal
/// approximation p ± z√(p(1−p)/n)). `n = 0` (or NaN input) gives `(NaN, NaN)`.
pub fn wilson_interval(p: f64, n: f64, z: f64) -> (f64, f64) {
    if !(n > 0.0 && p.is_finite()) {
        return (f64::NAN, f64::NAN);
    }
    let z2n = z * z / n;
    let centre = (p + z2n / 2.0) / (1.0 + z2n);
    let half = z / (1.0 + z2n) * (p * (1.0 - p) / n + z2n / (4.0 * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

fn pairs(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().copied().zip(y.iter().copied()).collect()
}

/// Write the plots listed in the module docs into `out/plots/`, from `out/eval.csv` and
/// `out/train.csv`.
pub fn render(out: &Path) -> Result<()> {
    render_with_phases(out, &[])
}

/// [`render`], marking each `(vector step, name)` of `phases` (the starts of a curriculum's
/// phases after the first) on every chart.
pub fn render_with_phases(out: &Path, phases: &[(f64, String)]) -> Result<()> {
    let dir = out.join("plots");
    let mut charts: Vec<(String, LineChart)> = Vec::new();

    let eval = read_columns(&out.join("eval.csv"), EVAL_HEADER)?;
    let col = |name: &str| {
        eval[EVAL_HEADER
            .iter()
            .position(|h| *h == name)
            .expect("an eval.csv column")]
        .as_slice()
    };
    let step = col("step");
    let successes: Vec<f64> = col("success_rate")
        .iter()
        .zip(col("episodes"))
        .map(|(p, n)| (p * n).round())
        .collect();
    let few: Vec<(usize, String)> = successes
        .iter()
        .enumerate()
        .filter(|(_, &k)| k > 0.0 && k < FEW_SUCCESSES)
        .map(|(i, k)| (i, format!("n = {k}")))
        .collect();
    let mut success = Series::new("success rate", pairs(step, col("success_rate")));
    success.band = Some(Band {
        label: "95 % Wilson interval".into(),
        bounds: col("success_rate")
            .iter()
            .zip(col("episodes"))
            .map(|(&p, &n)| wilson_interval(p, n, Z95))
            .collect(),
    });
    let mut rate = LineChart::new("Success rate", "vector steps", "success rate", vec![success]);
    rate.y_range = Some((-0.02, 1.02));
    let mut avg_velocity = Series::new("avg velocity", pairs(step, col("avg_velocity")));
    avg_velocity.notes = few.clone();
    let mut velocity = LineChart::new(
        "Average velocity of successful flights",
        "vector steps",
        "m/s",
        vec![avg_velocity],
    );
    let mut avg_time = Series::new("average", pairs(step, col("avg_completion_time")));
    avg_time.notes = few;
    let mut time = LineChart::new(
        "Completion time of successful flights",
        "vector steps",
        "s",
        vec![
            avg_time,
            Series::new("best", pairs(step, col("best_completion_time"))),
        ],
    );
    for c in [&mut velocity, &mut time] {
        c.empty_note = "no successful flight yet".into();
    }
    let ret = LineChart::new(
        "Mean episode return",
        "vector steps",
        "return",
        vec![Series::new("mean return", pairs(step, col("mean_return")))],
    );
    for (f, c) in [
        ("success_rate", rate),
        ("avg_velocity", velocity),
        ("completion_time", time),
        ("return", ret),
    ] {
        charts.push((f.into(), c));
    }

    let cols = [
        ("episode_return", "Mean return of the training episodes", "return"),
        ("entropy", "Policy entropy", "nats"),
        ("approx_kl", "Approximate KL divergence", "KL"),
        ("clip_frac", "Fraction of clipped probability ratios", "fraction"),
        (
            "explained_variance",
            "Explained variance of the value function",
            "explained variance",
        ),
    ];
    let mut names = vec!["step"];
    names.extend(cols.iter().map(|c| c.0));
    let t = read_columns(&out.join("train.csv"), &names)?;
    for (k, (col, title, unit)) in cols.iter().enumerate() {
        let file = if *col == "episode_return" {
            "train_return".to_string()
        } else {
            format!("train_{col}")
        };
        let mut raw = Series::new(col, pairs(&t[0], &t[k + 1]));
        let smooth = raw.trailing_mean(&format!("mean of the last {SMOOTHING} updates"), SMOOTHING);
        raw.faint = true;
        let mut c = LineChart::new(title, "vector steps", unit, vec![raw, smooth]);
        c.empty_note = "no PPO update yet".into();
        charts.push((file, c));
    }
    let last = step
        .iter()
        .chain(&t[0])
        .chain(phases.iter().map(|p| &p.0))
        .copied()
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max);
    let subtitle = run_subtitle(out);
    for (file, mut c) in charts {
        c.subtitle = subtitle.clone();
        c.x_range = Some((0.0, if last > 0.0 { last } else { 1.0 }));
        c.markers = phases
            .iter()
            .map(|(x, name)| Marker {
                x: *x,
                label: name.clone(),
            })
            .collect();
        write_atomic(&dir.join(format!("{file}.svg")), c.to_svg().as_bytes())?;
    }
    Ok(())
}
