//! `flyonic plan`: the point-mass reference for a course's completion time (docs/planning.md).

use flyonic::env::config::EnvConfig;
use flyonic::env::course::Course;
use flyonic::env::flight::{Trajectory, TrajectoryPoint};
use flyonic::env::{env_rng, make_env};
use flyonic::plan::model::max_thrust;
use flyonic::plan::{plan, CourseProblem, Plan, PointMass, SearchOptions};
use flyonic::{Error, Vec3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `flyonic plan`.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  flyonic plan office                         the office track: 2.600 s (104 steps of 0.025 s)
  flyonic plan quadrotor3d --seed 7           the course `flyonic fly --seed 7` flies
  flyonic plan my_env.toml --out runs/plan    also write plan.csv and plan.svg
  flyonic plan office --substeps 8            finer steps: towards the continuous-time point mass

What it computes: a point-mass reference. A point mass with the vehicle's largest collective
thrust (ẍ = u + g, |u| ≤ T_max/m), starting as the env starts and moved by the env's own update on
steps of dt/substeps, passes within r_tol of every target in order; the planner reports the fewest
steps its search finds such a plan for. The vehicle's centre of mass obeys the same update with the
same limit on its force, so the exact point-mass minimum would bound every flight from below, but
the search over the steps at which the targets are passed is local: the reported plan is feasible
and proves nothing about fewer steps, so a flight can in principle be faster (a gap below 1 in
`flyonic eval`). One target is exact; docs/planning.md tells how the rest is checked. For vtol2d
the wing's lift is not covered at all (a thrust-only reference).")]
pub struct PlanArgs {
    /// `office`, `quadrotor3d`, `vtol2d` (the faithful config) or an env TOML file (as `flyonic eval
    /// --env FILE`).
    #[arg(value_name = "COURSE")]
    course: String,
    /// For random-course envs: plan the course of this seed (the one `flyonic fly --seed S` flies).
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Planner steps per env step (1: the env's own step, the reference for its completion times).
    #[arg(long, value_name = "K", default_value_t = 1)]
    substeps: usize,
    /// Write DIR/plan.csv (one row per step) and DIR/plan.svg (path and speed).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

fn config(course: &str) -> flyonic::Result<EnvConfig> {
    let p = Path::new(course);
    if course.ends_with(".toml") || p.is_file() {
        return EnvConfig::from_toml_file(p);
    }
    match course {
        "office" => Ok(EnvConfig::office()),
        "quadrotor3d" => Ok(EnvConfig::quadrotor3d()),
        "vtol2d" => Ok(EnvConfig::vtol2d()),
        other => Err(Error::invalid(
            "COURSE",
            other,
            "must be office, quadrotor3d, vtol2d or an env TOML file",
        )),
    }
}

/// Run `flyonic plan`.
pub fn run(args: PlanArgs) -> flyonic::Result<ExitCode> {
    let cfg = config(&args.course)?;
    let mut env = make_env(&cfg)?;
    env.reset(&mut env_rng(args.seed, 0))?;
    let points = env.course().points().to_vec();
    let pm = PointMass::for_env(&cfg)?;
    let problem = CourseProblem::for_course(&cfg, &points, args.substeps)?;
    let started = std::time::Instant::now();
    let p = plan(&problem, &pm, &SearchOptions::default())?;
    let wall = started.elapsed().as_secs_f64();
    let (thrust, mass) = max_thrust(&cfg)?;
    let g = pm.gravity.norm();
    println!(
        "course                {} ({} targets counting the start, as the env and `fly` count them; seed {}, r_tol {} m)",
        args.course,
        problem.targets.len() + 1,
        args.seed,
        cfg.r_tol
    );
    println!("point mass            T_max {thrust:.6} N, m {mass} kg: a_max {:.4} m/s², g {g} m/s² (thrust/weight {:.3})", pm.accel_max, pm.accel_max / g);
    println!(
        "reference             {:.4} s = {} steps of {} s",
        p.time, p.steps, p.h
    );
    println!(
        "one step less         closest miss {:.4} m (r_tol {} m)",
        p.miss_one_step_less, cfg.r_tol
    );
    println!("peak speed            {:.3} m/s", p.peak_speed);
    println!("passages              target  step     t [s]  distance [m]");
    for (m, ((j, t), d)) in p
        .passage_steps
        .iter()
        .zip(&p.passage_times)
        .zip(&p.passage_distances)
        .enumerate()
    {
        // Target 1 is the start (passed at step 0), so the first one flown to is target 2.
        println!("                      {:>6}  {j:>4}  {t:>8.4}  {d:>12.4}", m + 2);
    }
    println!("search                {} inner solves, {wall:.2} s", p.solves);
    if let Some(dir) = &args.out {
        let (csv, svg) = (dir.join("plan.csv"), dir.join("plan.svg"));
        let traj = as_trajectory(&cfg, &points, &p, args.seed)?;
        let (csv_text, svg_text) = (to_csv(&p), flyonic::plot::trajectory::svg(&traj));
        flyonic::io::write_all_atomic(&[(&csv, csv_text.as_bytes()), (&svg, svg_text.as_bytes())])?;
        println!("wrote {}\nwrote {}", csv.display(), svg.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Targets passed up to step `k` (the start point counted, as the env's `reached`).
fn reached(p: &Plan, k: usize) -> usize {
    1 + p.passage_steps.iter().filter(|&&j| j <= k).count()
}

fn to_csv(p: &Plan) -> String {
    let mut s = String::from("step,t,x,y,z,vx,vy,vz,speed,ux,uy,uz,u_norm,reached\n");
    for (k, (x, v)) in p.positions.iter().zip(&p.velocities).enumerate() {
        let u = p.accelerations.get(k).copied().unwrap_or_else(Vec3::zeros);
        let _ = writeln!(
            s,
            "{k},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            k as f64 * p.h,
            x.x,
            x.y,
            x.z,
            v.x,
            v.y,
            v.z,
            v.norm(),
            u.x,
            u.y,
            u.z,
            u.norm(),
            reached(p, k)
        );
    }
    s
}

/// The plan in the shape of a flown episode, for the trajectory plot (identity attitude, the
/// thrust acceleration as the "action", no reward: the footer's return is 0).
fn as_trajectory(cfg: &EnvConfig, points: &[Vec3], p: &Plan, seed: u64) -> flyonic::Result<Trajectory> {
    let mut course = Course::default();
    course.load(points.len() - 1, points, "course")?;
    let arr = |v: &Vec3| [v.x, v.y, v.z];
    let eye = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let states = p
        .positions
        .iter()
        .zip(&p.velocities)
        .enumerate()
        .map(|(k, (x, v))| {
            let proj = course.project(x);
            TrajectoryPoint {
                step: k,
                t: k as f64 * p.h,
                x_w: arr(x),
                v_b: arr(v),
                v_w: arr(v),
                speed: v.norm(),
                omega_b: [0.0; 3],
                r_w: eye,
                action: if k == 0 {
                    Vec::new()
                } else {
                    arr(&p.accelerations[k - 1]).to_vec()
                },
                reward: 0.0,
                progress: course.progress(&proj),
                off_path: proj.distance,
                reached: reached(p, k),
            }
        });
    Ok(Trajectory {
        env: cfg.env,
        controller: format!("point-mass plan ({:.3} s)", p.time),
        action_names: ["u_x [m/s²]", "u_y [m/s²]", "u_z [m/s²]"]
            .map(String::from)
            .to_vec(),
        seed,
        dt: p.h,
        r_tol: cfg.r_tol,
        n_targets: points.len() - 1,
        waypoints: points.iter().map(arr).collect(),
        path_length: course.norm_way(),
        points: states.collect(),
        end: Some(flyonic::env::EndReason::Success),
        episode_return: 0.0,
        success: true,
        completion_time: Some(p.time),
        wing: cfg.wing,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn kinds_and_files() {
        use flyonic::env::kind::EnvKind;
        assert_eq!(super::config("office").unwrap().env, EnvKind::Office);
        assert!(super::config("mars").unwrap_err().to_string().contains("COURSE"));
    }
}
