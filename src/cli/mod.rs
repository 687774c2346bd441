//! Command-line interface. Each subcommand lives in its own file and only parses arguments,
//! calls the library and prints; no physics or learning logic lives here.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod bench;
mod courses;
mod eval;
mod export;
mod fly;
mod parity;
mod perturbations;
mod pid;
mod plan;
mod progress;
mod replay;
mod results;
mod train;
mod view;

/// flyonic: the Flyonic drone simulator, its RL environments and PPO training, in Rust.
///
/// Start here:
///   flyonic train                                  quick default: the 3D quadrotor flies (≥ 90 % success)
///                                                  after 20–31 CPU-seconds (seeds 1–5); Ctrl-C when satisfied
///   flyonic eval runs/quickstart/checkpoint.safetensors
///   flyonic fly --controller runs/quickstart/checkpoint.safetensors --deterministic --out runs/fly
///   flyonic train configs/paper/quadrotor3d_slow.toml    the faithful paper setup (40 M vector steps;
///                                                  its first 15 M took 3.8 h on 2 cores)
///   flyonic train configs/paper/quadrotor3d_fast.toml    then the fast phase, starting from the slow checkpoint
///   flyonic reproduce vtol2d_curriculum             a shipped result again from its recipe (results/index.toml)
///   flyonic fly --env quadrotor3d --controller hover --out runs/hover     (CSV, JSON, SVG plot)
///   flyonic plan office                            the point-mass reference for the lap (2.600 s)
///   flyonic replay validation/*.json               check the physics against the reference cases
///   flyonic bench                                  measure simulator and training speed
///
/// Configs are in configs/ (paper/: the original's, recipes/: one per result, experiments/); the
/// equations, options and quirks in docs/.
/// Trained policies with their numbers (e.g. the office track in 2.800 s, the paper's PPO 3.61 s)
/// are in results/ (results/README.md). `flyonic <command> --help` explains each command.
#[derive(Parser)]
#[command(name = "flyonic", version, about, long_about, verbatim_doc_comment)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Replay reference case files and compare every output with its `expected` value.
    Replay(replay::ReplayArgs),
    /// Cross-check Rust against the original Julia Flyonic, case by case (needs `--features julia`).
    Parity(parity::ParityArgs),
    /// Measure simulator and training throughput.
    Bench(bench::BenchArgs),
    /// Fly one episode with a simple controller or a trained policy; write trajectory and plots.
    Fly(fly::FlyArgs),
    /// Train a PPO policy from a TOML config (default: the quick 3D recipe, configs/recipes/quickstart.toml).
    Train(train::TrainArgs),
    /// Evaluate a trained policy with the paper's metrics.
    Eval(eval::EvalArgs),
    /// Export a trained policy as a C function or an ONNX graph (docs/interop.md).
    Export(export::ExportArgs),
    /// Point-mass reference for a course's completion time: the fastest point-mass plan found (docs/planning.md).
    Plan(plan::PlanArgs),
    /// Write a self-contained HTML page that shows flights in 3D (play, scrub, telemetry).
    View(view::ViewArgs),
    /// Write a held-out course set (validation or test) for `flyonic eval --trajectories`.
    Courses(courses::CoursesArgs),
    /// Check (or --write) the results tables of README.md and results/README.md against results/index.toml.
    Results(results::ResultsArgs),
    /// Train a shipped result's recipe from scratch and evaluate it beside the shipped numbers.
    Reproduce(results::ReproduceArgs),
    /// Random search of PID gains for speed on the office track (docs/controller.md).
    #[command(hide = true)]
    TunePid(pid::TuneArgs),
}

/// Parse the arguments, run the subcommand, turn errors into a message and exit code 1.
pub fn main() -> ExitCode {
    restore_sigpipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Replay(a) => replay::run(a),
        Command::Parity(a) => parity::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Fly(a) => fly::run(a),
        Command::Train(a) => train::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Export(a) => export::run(a),
        Command::View(a) => view::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Courses(a) => courses::run(a),
        Command::Results(a) => results::run(a),
        Command::Reproduce(a) => results::reproduce(a),
        Command::TunePid(a) => pid::tune(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Rust ignores SIGPIPE, so printing into a closed pipe (`flyonic eval … | head -1`) would panic in
/// `println!`. Restoring the default makes the process end quietly there, like any Unix tool.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
