//! `flyonic eval --controller pid|pid-tuned|pid-notebook` and the hidden `flyonic tune-pid`.

use flyonic::config::TrainConfig;
use flyonic::control::tune::{random_search, SearchSpace};
use flyonic::control::{fly_episodes, PidPreset};
use flyonic::env::config::EnvConfig;
use flyonic::env::EnvChoice;
use flyonic::eval::protocol::EvalMetrics;
use flyonic::Error;
use std::path::Path;
use std::process::ExitCode;

/// What `flyonic eval --controller` was given besides the controller.
pub struct ControllerEval<'a> {
    /// `--env`: a kind or an env TOML file (default quadrotor3d).
    pub env: Option<&'a str>,
    /// `--episodes` (default 200).
    pub episodes: Option<usize>,
    /// `--seed` (default the training configs' eval seed, 1000003).
    pub seed: Option<u64>,
    /// `--trajectories`: a JSON list of courses.
    pub trajectories: Option<&'a Path>,
    /// `--json`.
    pub json: bool,
}

/// The flight env of `--env` (a kind name or an env TOML file; default quadrotor3d).
fn flight_config(env: Option<&str>) -> flyonic::Result<EnvConfig> {
    let e = env.unwrap_or("quadrotor3d");
    let cfg = if e.ends_with(".toml") || Path::new(e).is_file() {
        EnvConfig::from_toml_file(Path::new(e))?
    } else {
        EnvConfig::from_toml_str(&format!("env = {e:?}"), "--env")?
    };
    if cfg.env.is_quadrotor() {
        Ok(cfg)
    } else {
        Err(Error::invalid(
            "--env",
            cfg.env.name(),
            "the PID controller flies quadrotor3d or office",
        ))
    }
}

/// Run `flyonic eval --controller NAME`: the paper's metrics of a PID preset on the courses a
/// policy evaluation with the same env, seed and episode count flies (8 envs, as the configs).
pub fn eval(name: &str, a: ControllerEval<'_>) -> flyonic::Result<ExitCode> {
    let preset = PidPreset::parse("--controller", name)?;
    let cfg = flight_config(a.env)?;
    let defaults = TrainConfig::default();
    let seed = a.seed.unwrap_or(defaults.eval.seed);
    let n = defaults.ppo.num_envs;
    let choice = EnvChoice::Flight(Box::new(cfg.clone()));
    let mut given = None;
    let (mut env, episodes) = match a.trajectories {
        Some(path) => {
            if let Some(k) = a.episodes {
                return Err(Error::invalid(
                    "--episodes",
                    k,
                    "not allowed with --trajectories (one episode per course)",
                ));
            }
            let courses = super::eval::read_courses(path)?;
            let k = courses.len();
            let env = choice.make_course_env(n, &courses)?;
            given = Some(courses);
            (env, k)
        }
        None => (
            choice.make_vec_env(n, seed, defaults.threads)?,
            a.episodes.unwrap_or(defaults.eval.episodes),
        ),
    };
    if episodes == 0 {
        return Err(Error::invalid("--episodes", episodes, "must be ≥ 1"));
    }
    let controller = preset.controller_for(&cfg)?;
    let eps = fly_episodes(&controller, env.as_mut(), episodes)?;
    let m = EvalMetrics::from_episodes(&eps);
    let gap = flyonic::eval::protocol::optimality_gap(&choice, given.as_deref(), n, seed, &eps)?;
    let value = |x: f64| {
        if x.is_finite() {
            serde_json::json!(x)
        } else {
            serde_json::Value::Null
        }
    };
    if a.json {
        let mut o = serde_json::json!({
            "controller": name,
            "env": cfg.env.name(),
            "seed": seed,
            "episodes": m.episodes,
            "success_rate": value(m.success_rate),
            "avg_velocity": value(m.avg_velocity),
            "avg_completion_time": value(m.avg_completion_time),
            "best_completion_time": value(m.best_completion_time),
            "mean_return": value(m.mean_return),
        });
        if let Some(ends) = flyonic::eval::protocol::end_reason_counts(&eps) {
            o["end_reasons"] = serde_json::json!(ends);
        }
        if let Some(g) = &gap {
            o["optimality_gap"] = super::eval::gap_json(g);
        }
        println!("{o}");
    } else {
        println!("controller            {} ({})", name, controller_line(preset));
        println!(
            "env                   {}, {} episodes, seed {seed}",
            cfg.env.name(),
            m.episodes
        );
        println!(
            "success {:.4} · avg velocity {:.4} m/s · avg time {:.4} s · best time {:.4} s · return {:.4}",
            m.success_rate, m.avg_velocity, m.avg_completion_time, m.best_completion_time, m.mean_return
        );
        if let Some(g) = &gap {
            println!("{}", super::eval::gap_line(g));
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn controller_line(p: PidPreset) -> String {
    format!("look-ahead {} m, see docs/controller.md", p.lookahead())
}

/// Arguments of the hidden `flyonic tune-pid`.
#[derive(clap::Args)]
pub struct TuneArgs {
    /// Candidates to fly (each one office lap).
    #[arg(long, default_value_t = 400)]
    evaluations: usize,
    /// Seed of the search.
    #[arg(long, default_value_t = 3)]
    seed: u64,
}

/// Run `flyonic tune-pid`: the seeded random search of `controller::tune` on the office track;
/// prints every improvement and the best candidate as JSON.
pub fn tune(args: TuneArgs) -> flyonic::Result<ExitCode> {
    let office = EnvConfig::office();
    let best = random_search(
        &office,
        &SearchSpace::default(),
        args.evaluations,
        args.seed,
        |k, c, lap| {
            println!("{k:4}  {lap}  {}", serde_json::to_string(c).unwrap_or_default());
        },
    )?;
    println!(
        "best: {}",
        serde_json::to_string_pretty(&best).unwrap_or_default()
    );
    Ok(ExitCode::SUCCESS)
}
