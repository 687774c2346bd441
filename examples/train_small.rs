//! Run a small PPO training from Rust and read its result.
//!
//! ```sh
//! cargo run --release --example train_small                  # the toy point mass, a few seconds
//! cargo run --release --example train_small -- configs/recipes/quickstart.toml runs/from_rust
//! ```
//!
//! `flyonic::train::train` is what `flyonic train` runs: it writes checkpoints, `train.csv`,
//! `eval.csv` and plots into the output directory (default: a fresh directory under the system's
//! temporary directory) and returns a summary with the last evaluation.

use flyonic::config::TrainConfig;
use flyonic::eval::protocol::EvalMetrics;
use flyonic::train::{train, TrainObserver, TrainOptions};
use std::path::{Path, PathBuf};

/// Prints each evaluation as it arrives (the `flyonic` binary's progress bar is a CLI concern).
struct PrintEvals;

impl TrainObserver for PrintEvals {
    fn on_eval(&mut self, step: u64, m: &EvalMetrics) {
        eprintln!(
            "step {step}: success {:.1} %, mean return {:.3}",
            100.0 * m.success_rate,
            m.mean_return
        );
    }
}

fn main() -> flyonic::Result<()> {
    let mut args = std::env::args().skip(1);
    let cfg = match args.next() {
        Some(path) => TrainConfig::from_toml_file(Path::new(&path))?,
        // configs/recipes/point_mass.toml: a 1-D point mass that learns to reach its target in seconds.
        None => TrainConfig::from_toml_str(
            include_str!("../configs/recipes/point_mass.toml"),
            Path::new("configs/recipes/point_mass.toml"),
        )?,
    };
    let out = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join(format!("flyonic-train-small-{}", std::process::id())));
    let opts = TrainOptions {
        out_dir: out.clone(),
        ..Default::default()
    };
    let summary = train(&cfg, &opts, &mut PrintEvals)?;
    if let Some((step, m)) = &summary.last_eval {
        println!(
            "after {step} vector steps: success {:.1} % over {} test episodes, mean return {:.3}",
            100.0 * m.success_rate,
            m.episodes,
            m.mean_return
        );
    }
    println!("run directory: {}", out.display());
    Ok(())
}
