//! `flyonic eval`.

use flyonic::checkpoint::load_policy;
use flyonic::env::EnvChoice;
use flyonic::eval::protocol::{
    check_episodes, check_policy_fits, env_table_for_kind, read_env_table, run_episodes, EvalMetrics,
};
use flyonic::policy::streams::{stream, STREAM_EVAL};
use flyonic::Error;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `flyonic eval`.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  flyonic eval runs/quadrotor3d_slow/checkpoint.safetensors
  flyonic eval runs/office_fast/checkpoint.safetensors --episodes 30 --json
  flyonic eval POLICY --env office --deterministic
  flyonic eval POLICY --trajectories courses.json     # [[[x,y,z], ...], ...]: one episode per course
  flyonic eval POLICY --reference ref.json           # gaps against full-model plans (python -m flyonic.min_time)
  flyonic eval --controller pid-tuned --env office    # the PID baseline (docs/controller.md)
  flyonic eval POLICY --robustness mass=0.8:1.2:9 --robustness-out robust/mass   # one-parameter sweep

Metrics (docs/training.md): success rate (every waypoint reached in order), average velocity of the
successful flights (path length / completion time), average and best completion time of the
successful flights, mean episode return, and the optimality gap: each success's completion time
over the point-mass reference of its course (`flyonic plan`, docs/planning.md: the fastest
point-mass plan its local search finds, not a proven bound, so a gap below 1 is possible; about 6 ms
for a 3-target course, 0.2–0.7 s for a 9-target one, on every core), mean and min. Without a success the
velocity and times are NaN (null in --json). The policy samples its actions, as in the original,
unless --deterministic.")]
pub struct EvalArgs {
    /// A checkpoint written by `flyonic train` (it records the env and config it was trained for).
    #[arg(value_name = "POLICY", required_unless_present = "controller")]
    policy: Option<PathBuf>,
    /// Evaluate a classical controller instead of a policy: `pid`, `pid-tuned` or `pid-notebook`
    /// (docs/controller.md) on `--env` (default quadrotor3d).
    #[arg(
        long,
        value_name = "NAME",
        conflicts_with = "policy",
        conflicts_with = "deterministic"
    )]
    controller: Option<String>,
    /// Evaluate on another environment: a kind (quadrotor3d, vtol2d, office, vtol3d, point_mass: its
    /// faithful env with the trained phase and observation layout (final_lookahead,
    /// lookahead_targets, velocity_frame) kept, or the run's evaluation env itself when that is of this kind) or an env
    /// TOML file. Default: the run's evaluation env (`[eval] env`, else the training
    /// env).
    #[arg(long, value_name = "KIND|FILE")]
    env: Option<String>,
    /// Test episodes (default: the training config's eval.episodes, 200; office 30).
    #[arg(long, value_name = "N")]
    episodes: Option<usize>,
    /// Seed of the test courses and the action noise (default: the config's eval.seed, the
    /// test set of the training run's evaluations).
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// JSON list of courses, each a list of N + 1 points [x, y, z] (the last one the dummy
    /// point); one episode per course.
    #[arg(long, value_name = "FILE")]
    trajectories: Option<PathBuf>,
    /// Minimum-time references of the full model (`python -m flyonic.min_time --out FILE`):
    /// fly the file's courses, one episode each, and report the gap against its reference times
    /// instead of the point-mass planner's (docs/planning.md, "The full model's limit").
    #[arg(long, value_name = "FILE", conflicts_with_all = ["trajectories", "episodes", "robustness"])]
    reference: Option<PathBuf>,
    /// Fly the mean action instead of sampling.
    #[arg(long)]
    deterministic: bool,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Robustness report: evaluate at every value of one model parameter, `NAME=LO:HI:COUNT` or
    /// `NAME=V1,V2,…` (e.g. `mass=0.8:1.2:9`; docs/training.md, Robustness report); prints CSV.
    #[arg(long, value_name = "SPEC", conflicts_with_all = ["trajectories", "json"])]
    robustness: Option<String>,
    /// With --robustness: also write PREFIX.csv and PREFIX.svg.
    #[arg(long, value_name = "PREFIX", requires = "robustness")]
    robustness_out: Option<PathBuf>,
}

/// The courses of `--trajectories FILE`: a JSON list of courses, each a list of N + 1 points
/// `[x, y, z]`; an empty list is an error.
pub fn read_courses(path: &Path) -> flyonic::Result<Vec<Vec<[f64; 3]>>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let courses: Vec<Vec<[f64; 3]>> = serde_json::from_str(&text).map_err(|e| Error::Parse {
        path: path.into(),
        message: format!("expected a JSON list of courses, each a list of [x, y, z] points: {e}"),
    })?;
    if courses.is_empty() {
        return Err(Error::invalid(
            "--trajectories",
            path.display(),
            "holds no course",
        ));
    }
    Ok(courses)
}

/// A course: its N + 1 points `[x, y, z]`, the last one the dummy point.
type Course = Vec<[f64; 3]>;

/// The courses of a `--reference` file and their reference times (none where no plan replayed).
pub struct References {
    courses: Vec<Course>,
    times: Vec<Option<f64>>,
}

/// A file of `flyonic.min_time`: `{"env", "courses": [{"course": [[x, y, z], …], "time": T}, …]}`
/// (a course without `time` had no plan that replayed); the env must be `kind`, the times finite
/// and positive.
pub fn read_references(path: &Path, kind: &str) -> flyonic::Result<References> {
    #[derive(serde::Deserialize)]
    struct Row {
        course: Vec<[f64; 3]>,
        time: Option<f64>,
    }
    #[derive(serde::Deserialize)]
    struct File {
        env: String,
        courses: Vec<Row>,
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let f: File = serde_json::from_str(&text).map_err(|e| Error::Parse {
        path: path.into(),
        message: format!("expected the JSON of `python -m flyonic.min_time` ({{\"env\", \"courses\": [{{\"course\", \"time\"}}, …]}}): {e}"),
    })?;
    if f.env != kind {
        return Err(Error::invalid(
            "--reference",
            path.display(),
            format!("holds references for env {}; the policy flies {kind}", f.env),
        ));
    }
    if f.courses.is_empty() {
        return Err(Error::invalid("--reference", path.display(), "holds no course"));
    }
    if let Some((i, t)) = f
        .courses
        .iter()
        .enumerate()
        .find_map(|(i, r)| r.time.filter(|t| !(t.is_finite() && *t > 0.0)).map(|t| (i, t)))
    {
        return Err(Error::invalid(
            format!("--reference {} courses[{i}].time", path.display()),
            t,
            "must be finite and > 0 (seconds)",
        ));
    }
    let (courses, times) = f.courses.into_iter().map(|r| (r.course, r.time)).unzip();
    Ok(References { courses, times })
}

fn num(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// `{"mean", "min", "reference": [...], "gap": [...]}` of `--json` (null for failed episodes).
pub(super) fn gap_json(g: &flyonic::plan::gap::Gaps) -> serde_json::Value {
    let list = |v: &[Option<f64>]| {
        v.iter()
            .map(|x| x.map_or(serde_json::Value::Null, num))
            .collect::<Vec<_>>()
    };
    serde_json::json!({
        "mean": num(g.mean),
        "min": num(g.min),
        "reference": list(&g.references),
        "gap": list(&g.gaps),
        "reference_kind": g.source.name(),
    })
}

/// The table's optimality-gap line.
pub(super) fn gap_line(g: &flyonic::plan::gap::Gaps) -> String {
    let c = |x: f64| flyonic::io::number_text::console(x, 4);
    let what = g.source.name().replace('_', "-");
    let reference = match g.references.iter().flatten().next() {
        Some(r) if g.planned == 1 => format!("{what} reference {r:.3} s"),
        _ => format!("{what} references of {} courses", g.planned),
    };
    format!(
        "optimality gap        mean {}, min {} (completion time / {reference})",
        c(g.mean),
        c(g.min)
    )
}

/// Run `flyonic eval`.
pub fn run(args: EvalArgs) -> flyonic::Result<ExitCode> {
    let (Some(policy), None) = (&args.policy, &args.controller) else {
        let a = super::pid::ControllerEval {
            env: args.env.as_deref(),
            episodes: args.episodes,
            seed: args.seed,
            trajectories: args.trajectories.as_deref(),
            json: args.json,
        };
        return super::pid::eval(args.controller.as_deref().unwrap_or("pid"), a);
    };
    let mut loaded = load_policy(policy)?;
    let cfg = &loaded.config;
    // The run's own evaluation env (`[eval] env` over `[env]`), the one its eval.csv measured.
    let mut table = cfg.eval_env_table();
    if let Some(e) = &args.env {
        let p = std::path::Path::new(e);
        table = if e.ends_with(".toml") || p.is_file() {
            read_env_table(p)?
        } else {
            env_table_for_kind(&cfg.eval_env_table(), e)
        };
    }
    let choice = EnvChoice::parse(&table)?;
    let seed = args.seed.unwrap_or(cfg.eval.seed);
    let n = cfg.ppo.num_envs;
    if let Some(spec) = &args.robustness {
        let opt = flyonic::eval::robustness::SweepOptions {
            episodes: args.episodes.unwrap_or(cfg.eval.episodes),
            seed,
            num_envs: n,
            threads: cfg.threads,
            deterministic: args.deterministic,
        };
        check_episodes("--episodes", opt.episodes)?;
        let out = args.robustness_out.as_deref();
        super::perturbations::run_robustness(&mut loaded.policy, &table, spec, &opt, out)?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut given = None;
    let references = match &args.reference {
        Some(path) => Some(read_references(path, choice.kind_name())?),
        None => None,
    };
    let (mut env, episodes) = match (&args.trajectories, &references) {
        (_, Some(r)) => {
            let env = choice.make_course_env(n, &r.courses)?;
            given = Some(r.courses.clone());
            (env, r.courses.len())
        }
        (Some(path), None) => {
            if args.episodes.is_some() {
                return Err(Error::invalid(
                    "--episodes",
                    args.episodes.unwrap_or(0),
                    "not allowed with --trajectories (one episode per course)",
                ));
            }
            let courses = read_courses(path)?;
            let k = courses.len();
            let env = choice.make_course_env(n, &courses)?;
            given = Some(courses);
            (env, k)
        }
        (None, None) => {
            let k = args.episodes.unwrap_or(cfg.eval.episodes);
            check_episodes("--episodes", k)?;
            (choice.make_vec_env(n, seed, cfg.threads)?, k)
        }
    };
    check_policy_fits(&loaded, policy, &choice, env.obs_dim(), env.action_dim())?;
    let mut rng = stream(seed, STREAM_EVAL);
    let eps = run_episodes(
        &mut loaded.policy,
        env.as_mut(),
        episodes,
        args.deterministic,
        &mut rng,
    )?;
    let m = EvalMetrics::from_episodes(&eps);
    let gap = match (&references, &given) {
        (Some(r), Some(courses)) => Some(flyonic::eval::protocol::optimality_gap_given(
            courses, &r.times, n, &eps,
        )?),
        _ => flyonic::eval::protocol::optimality_gap(&choice, given.as_deref(), n, seed, &eps)?,
    };
    if args.json {
        let mut o = serde_json::json!({
            "episodes": m.episodes,
            "success_rate": num(m.success_rate),
            "avg_velocity": num(m.avg_velocity),
            "avg_completion_time": num(m.avg_completion_time),
            "best_completion_time": num(m.best_completion_time),
            "mean_return": num(m.mean_return),
        });
        if let Some(g) = &gap {
            o["optimality_gap"] = gap_json(g);
        }
        if let Some(per) = super::perturbations::per_episode_json(&eps) {
            o["per_episode"] = per;
        }
        if let Some(ends) = flyonic::eval::protocol::end_reason_counts(&eps) {
            o["end_reasons"] = serde_json::json!(ends);
        }
        println!("{o}");
    } else {
        println!(
            "policy                {} ({}, step {})",
            policy.display(),
            loaded.env_kind,
            loaded.step
        );
        println!(
            "env                   {}, {} episodes, seed {seed}, {}",
            choice.kind_name(),
            m.episodes,
            if args.deterministic {
                "deterministic"
            } else {
                "stochastic"
            }
        );
        let c = |x: f64| flyonic::io::number_text::console(x, 4);
        println!("success rate          {}", c(m.success_rate));
        println!("avg velocity          {} m/s", c(m.avg_velocity));
        println!("avg completion time   {} s", c(m.avg_completion_time));
        println!("best completion time  {} s", c(m.best_completion_time));
        println!("mean return           {}", c(m.mean_return));
        if let Some(ends) = flyonic::eval::protocol::end_reason_counts(&eps) {
            let list: Vec<String> = ends.iter().map(|(k, n)| format!("{k} {n}")).collect();
            println!("episode ends          {}", list.join(", "));
        }
        if let Some(g) = &gap {
            println!("{}", gap_line(g));
        }
    }
    Ok(ExitCode::SUCCESS)
}
