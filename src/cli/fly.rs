//! `flyonic fly`: one episode with a simple controller (or, later, a trained policy); writes the
//! trajectory as CSV and JSON and a plot as SVG.

use flyonic::env::config::{EnvConfig, EnvKind, Phase};
use flyonic::env::{env_rng, make_env, rollout, Controller, HoverController, RandomController};
use flyonic::Error;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `flyonic fly`.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  flyonic fly --env quadrotor3d --controller hover --out runs/hover
  flyonic fly --env vtol2d --controller random --seed 7 --out runs/vtol-random
  flyonic fly --config my_env.toml --controller hover --out runs/custom

Writes DIR/trajectory.csv (one row per step), DIR/trajectory.json (course, every state, summary)
and DIR/trajectory.svg (top and side view of the path with the waypoints and their r_tol circles,
speed over time).")]
pub struct FlyArgs {
    /// Environment (its faithful default config). Ignored when --config is given.
    #[arg(long, value_enum, default_value_t = EnvKind::Quadrotor3d)]
    env: EnvKind,
    /// Environment config file (TOML, see docs/environments.md); its `env` key picks the env.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override the reward phase of the config.
    #[arg(long, value_enum)]
    phase: Option<Phase>,
    /// `hover` (constant hover thrust), `random` (uniform in the declared action space) or the
    /// path of a trained policy file.
    #[arg(long, value_name = "hover|random|PATH", default_value = "hover")]
    controller: String,
    /// Seed of the waypoint draw (env stream 0) and of the random controller (stream 1).
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Output directory (created if needed).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Stop after this many steps even if the episode has not ended.
    #[arg(long, value_name = "N", default_value_t = 100_000)]
    max_steps: usize,
}

/// Run `flyonic fly`.
pub fn run(args: FlyArgs) -> flyonic::Result<ExitCode> {
    let mut cfg = match &args.config {
        Some(path) => EnvConfig::from_toml_file(path)?,
        None => EnvConfig::default_for(args.env),
    };
    if let Some(p) = args.phase {
        cfg.phase = p;
    }
    let mut env = make_env(&cfg)?;
    let spec = env.spec();
    let mut controller: Box<dyn Controller> = match args.controller.as_str() {
        "hover" => Box::new(HoverController::for_config(&cfg)?),
        "random" => Box::new(RandomController::with_rng(
            spec.action_space.clone(),
            env_rng(args.seed, 1),
        )),
        path => return Err(policy_not_available(path)),
    };
    let mut rng = env_rng(args.seed, 0);
    let traj = rollout::fly(
        env.as_mut(),
        controller.as_mut(),
        &mut rng,
        args.seed,
        args.max_steps,
    )?;
    let files = traj.write_files(&args.out)?;
    let steps = traj.points.len() - 1;
    println!(
        "{} · {} · seed {}: {steps} steps, t = {:.3} s, end: {}, reached {}/{}, return {:.4}{}",
        cfg.env.name(),
        traj.controller,
        args.seed,
        traj.points.last().map_or(0.0, |p| p.t),
        traj.end.map_or("max steps".into(), |r| r.to_string()),
        traj.points.last().map_or(1, |p| p.reached),
        traj.n_targets,
        traj.episode_return,
        traj.completion_time
            .map_or(String::new(), |t| format!(", completion time {t:.3} s")),
    );
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// A policy file as controller. The trainer's loader (`flyonic::trainer::load_policy_controller`)
/// plugs in here once it exists.
fn policy_not_available(path: &str) -> Error {
    let exists = std::path::Path::new(path).exists();
    Error::invalid(
        "--controller",
        path,
        if exists {
            "flying a trained policy file is not available yet (the trainer's policy loader is not \
             part of this build); use `hover` or `random`"
        } else {
            "must be `hover`, `random` or the path of a trained policy file (no such file)"
        },
    )
}
