//! `flyonic fly`: one episode with a simple controller or a trained policy; writes the trajectory
//! as CSV and JSON and a plot as SVG.

use flyonic::control::PidPreset;
use flyonic::env::config::{EnvConfig, Phase};
use flyonic::env::flight::Trajectory;
use flyonic::env::kind::EnvKind;
use flyonic::env::EnvChoice;
use flyonic::env::{env_rng, flight, make_env, Controller, HoverController, RandomController};
use flyonic::eval::protocol::{check_layout_fits, env_table_for_kind};
use flyonic::eval::splits::Splits;
use flyonic::eval::PolicyController;
use flyonic::Error;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `flyonic fly`.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  flyonic fly --env quadrotor3d --controller hover --out runs/hover
  flyonic fly --env vtol2d --controller random --seed 7 --out runs/vtol-random
  flyonic fly --config my_env.toml --controller hover --out runs/custom
  flyonic fly --controller runs/quickstart/checkpoint.safetensors --deterministic --out runs/policy
                                                    (a trained checkpoint, flown in its own env)
  flyonic fly --controller runs/quickstart/checkpoint.safetensors --env office --out runs/policy-office
  flyonic fly --controller results/office_generalisation_one_run_world_velocity/checkpoint.safetensors \
      --reference tests/data/office_min_time_lap.csv --out runs/splits
                                                    (split times against the minimum-time lap)

Writes DIR/trajectory.csv (one row per step), DIR/trajectory.json (course, every state, summary),
DIR/trajectory.svg (top and side view of the path with the waypoints and their r_tol circles,
speed over time) and DIR/splits.csv (when each target was reached; with --reference, the time
lost or gained against it segment by segment), and prints the split times.")]
pub struct FlyArgs {
    /// Environment (its faithful default config; with a policy file the trained reward phase and
    /// observation layout are kept, and the run's evaluation env is flown when it is of this
    /// kind). Default: quadrotor3d, or the run's evaluation env of a policy.
    #[arg(long, value_enum, conflicts_with = "config")]
    env: Option<EnvKind>,
    /// Environment config file (TOML, see docs/environments.md); its `env` key picks the env.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override the reward phase of the config.
    #[arg(long, value_enum)]
    phase: Option<Phase>,
    /// `hover` (constant hover thrust), `random` (uniform in the declared action space), `pid`,
    /// `pid-tuned` or `pid-notebook` (the Crazyflie cascade, docs/controller.md) or the path of a
    /// trained policy file (flown in its run's evaluation env, the one `flyonic eval` flies,
    /// unless --env or --config).
    #[arg(long, value_name = "hover|random|pid|pid-tuned|PATH", default_value = "hover")]
    controller: String,
    /// Seed of the waypoint draw (env stream 0) and of the controller's noise.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Output directory (created if needed).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Stop after this many steps even if the episode has not ended.
    #[arg(long, value_name = "N", default_value_t = 100_000)]
    max_steps: usize,
    /// With a policy file: act with the mean action instead of sampling (the original samples).
    #[arg(long)]
    deterministic: bool,
    /// Also write DIR/trajectory.html, the 3D viewer page of the flight (see `flyonic view`).
    #[arg(long)]
    html: bool,
    /// A flight of the same course to compare split times with: a `trajectory.json` of `flyonic
    /// fly` or a CSV with `t` and `reached` columns (docs/viewer.md, "Input"), such as
    /// tests/data/office_min_time_lap.csv, the minimum-time office lap.
    #[arg(long, value_name = "FILE")]
    reference: Option<PathBuf>,
}

/// Run `flyonic fly`.
pub fn run(args: FlyArgs) -> flyonic::Result<ExitCode> {
    let given = args
        .config
        .as_deref()
        .map(EnvConfig::from_toml_file)
        .transpose()?;
    let (mut cfg, policy) = match args.controller.as_str() {
        "hover" | "random" | "pid" | "pid-tuned" | "pid-notebook" => (
            given.unwrap_or_else(|| EnvConfig::default_for(args.env.unwrap_or(EnvKind::Quadrotor3d))),
            None,
        ),
        path => {
            let (controller, cfg) = load_policy(Path::new(path), &args, given)?;
            (cfg, Some(controller))
        }
    };
    if let Some(p) = args.phase {
        cfg.phase = p;
    }
    let reference = args
        .reference
        .as_deref()
        .map(|p| Reference::read(p, &cfg))
        .transpose()?;
    let mut env = make_env(&cfg)?;
    let spec = env.spec();
    let mut controller: Box<dyn Controller> = match policy {
        Some(p) => Box::new(p),
        None if args.controller == "hover" => Box::new(HoverController::for_config(&cfg)?),
        None if args.controller.starts_with("pid") => {
            Box::new(PidPreset::parse("--controller", &args.controller)?.controller_for(&cfg)?)
        }
        None => Box::new(RandomController::with_rng(
            spec.action_space.clone(),
            env_rng(args.seed, 1),
        )),
    };
    let mut rng = env_rng(args.seed, 0);
    let traj = flight::fly(
        env.as_mut(),
        controller.as_mut(),
        &mut rng,
        args.seed,
        args.max_steps,
    )?;
    let splits = {
        let t: Vec<f64> = traj.points.iter().map(|p| p.t).collect();
        let reached: Vec<usize> = traj.points.iter().map(|p| p.reached).collect();
        let speed: Vec<f64> = traj.points.iter().map(|p| p.speed).collect();
        Splits::from_samples("the flight", &t, &reached, Some(&speed))?
    };
    if let Some(r) = &reference {
        r.check_course(&traj)?;
    }
    let reference = reference.map(|r| r.splits);
    let mut files = flyonic::plot::trajectory::write_flight_files(&traj, &args.out)?;
    let splits_csv = args.out.join("splits.csv");
    flyonic::io::write_atomic(&splits_csv, splits.to_csv(reference.as_ref()).as_bytes())?;
    files.push(splits_csv);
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
    print!("{}", splits.table(reference.as_ref()));
    for f in &files {
        println!("wrote {}", f.display());
    }
    if args.html {
        println!(
            "wrote {}",
            super::view::page_for_flight(&files[1], cfg.coefficients)?.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `--reference`: its split times, with the waypoints it flew when the file records them.
struct Reference {
    path: PathBuf,
    splits: Splits,
    waypoints: Option<Vec<[f64; 3]>>,
}

impl Reference {
    /// Read a flight JSON or a CSV with a `reached` column.
    fn read(path: &Path, cfg: &EnvConfig) -> flyonic::Result<Self> {
        let (flight, course) = flyonic::view::load::flight_file(path, "reference", cfg.coefficients)?;
        let reached = flight.reached.as_deref().ok_or_else(|| {
            Error::invalid(
                "--reference",
                path.display(),
                "needs a `reached` column (targets reached so far, the start counted) to give split times",
            )
        })?;
        let what = path.display().to_string();
        Ok(Reference {
            path: path.to_path_buf(),
            splits: Splits::from_samples(&what, &flight.t, reached, Some(&flight.speed))?,
            waypoints: course.map(|c| c.waypoints),
        })
    }

    /// Refuse a reference of another course (when it records one) or with more targets.
    fn check_course(&self, traj: &Trajectory) -> flyonic::Result<()> {
        let same = |w: &Vec<[f64; 3]>| {
            w.len() == traj.waypoints.len()
                && w.iter()
                    .flatten()
                    .zip(traj.waypoints.iter().flatten())
                    .all(|(a, b)| (a - b).abs() <= 1e-9)
        };
        if self.waypoints.as_ref().is_some_and(|w| !same(w)) {
            return Err(Error::invalid(
                "--reference",
                self.path.display(),
                "flies another course than this flight (its waypoints differ)",
            ));
        }
        if self.splits.splits.len() > traj.n_targets {
            return Err(Error::invalid(
                "--reference",
                format!(
                    "{} ({} targets reached)",
                    self.path.display(),
                    self.splits.splits.len()
                ),
                format!("at most this course's {} targets", traj.n_targets),
            ));
        }
        Ok(())
    }
}

/// A trained policy as controller, and the env config to fly: `--config` if given, else the faithful
/// default of `--env` with the policy's reward phase and observation layout (its run's evaluation
/// env when that is of the kind `--env` names), else the run's evaluation env (`[eval] env` over
/// `[env]`, as `flyonic eval` flies by default). The env must have
/// the policy's observation and action sizes, `lookahead_targets` and `velocity_frame`.
fn load_policy(
    path: &Path,
    args: &FlyArgs,
    given: Option<EnvConfig>,
) -> flyonic::Result<(PolicyController, EnvConfig)> {
    if !path.exists() {
        return Err(Error::invalid(
            "--controller",
            path.display(),
            "must be `hover`, `random` or the path of a trained policy file (no such file)",
        ));
    }
    let (controller, loaded) = PolicyController::load(path, args.seed, args.deterministic)?;
    // The run's evaluation env (`[eval] env` over `[env]`, without training devices), the one
    // `flyonic eval` flies by default; `--env KIND` picks from it as `flyonic eval --env KIND` does.
    let own = loaded.config.eval_env_table();
    let table = match (&given, args.env) {
        (Some(_), _) => None,
        (None, Some(kind)) => Some(env_table_for_kind(&own, kind.name())),
        (None, None) => Some(own),
    };
    let cfg = match (given, table.map(|t| EnvChoice::parse(&t)).transpose()?) {
        (Some(c), _) => c,
        (None, Some(EnvChoice::Flight(c))) => *c,
        (None, other) => {
            return Err(Error::invalid(
                "--controller",
                path.display(),
                format!(
                    "the policy was trained on `{}`, which `flyonic fly` cannot fly; pass --env or --config",
                    other.map_or("?", |o| o.kind_name())
                ),
            ))
        }
    };
    let spec = make_env(&cfg)?.spec();
    let (obs, act) = (loaded.policy.obs_dim(), loaded.policy.action_dim());
    if (obs, act) != (spec.obs_dim(), spec.action_dim()) {
        return Err(Error::invalid(
            "--controller",
            path.display(),
            format!(
                "the policy maps {obs} observations to {act} actions, but {} has {} and {}",
                cfg.env.name(),
                spec.obs_dim(),
                spec.action_dim()
            ),
        ));
    }
    // The sizes fit; the number of targets shown must too.
    check_layout_fits(&loaded, path, &EnvChoice::Flight(Box::new(cfg.clone())))?;
    Ok((controller, cfg))
}
