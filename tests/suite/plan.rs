//! `flyonic plan` and the point-mass bound (src/plan, docs/planning.md).

use super::run_flyonic;
use flyonic::env::EnvConfig;
use flyonic::plan::feasibility::Feasibility;
use flyonic::plan::{plan, CourseProblem, Plan, PointMass, SearchOptions};
use flyonic::Vec3;

const G: Vec3 = Vec3::new(0.0, 0.0, -9.81);

fn problem(targets: &[Vec3], r_tol: f64, h: f64) -> CourseProblem {
    CourseProblem {
        start: Vec3::zeros(),
        velocity: Vec3::zeros(),
        targets: targets.to_vec(),
        r_tol,
        h,
    }
}

fn crazyflie() -> PointMass {
    PointMass::for_env(&EnvConfig::office()).unwrap()
}

/// One target from rest, by hand. From rest the displacement after n env steps is
/// `h²·Σ_{k<n} (n − k)(u_k + g)`, so the reachable positions form the ball of centre
/// `g·h²n(n+1)/2` and radius `a_max·h²n(n+1)/2` (all u_k equal and along the wanted direction
/// reach its rim). The fewest steps are the smallest n with
/// `‖w − g·s/2‖ ≤ a_max·s/2 + r_tol`, `s = h²·n(n+1)`; in continuous time `s = t²`.
fn steps_by_hand(w: Vec3, a: f64, r: f64, h: f64) -> usize {
    (1..)
        .find(|&n| {
            let s = h * h * (n * (n + 1)) as f64;
            (w - G * (s / 2.0)).norm() <= a * s / 2.0 + r
        })
        .unwrap()
}

#[test]
fn one_target_matches_the_hand_derivation() {
    let pm = crazyflie();
    let a = pm.accel_max;
    let h = 0.025;
    for (w, r) in [
        (Vec3::new(5.0, 0.0, 0.0), 0.5),
        (Vec3::new(0.0, -12.0, 0.0), 0.3),
        (Vec3::new(0.0, 0.0, 4.0), 0.5),
        (Vec3::new(0.0, 0.0, -3.0), 1.0),
        (Vec3::new(2.0, 1.0, 6.0), 0.2),
    ] {
        let p = plan(&problem(&[w], r, h), &pm, &SearchOptions::default()).unwrap();
        assert_eq!(p.steps, steps_by_hand(w, a, r, h), "{w:?} r {r}");
        // The continuous time t_c solves the same condition with s = t²; the Euler step covers
        // s = t(t + h) ≥ t², so t_c − h ≤ n·h ≤ t_c + h (h of tolerance).
        let d = w.norm();
        if w.z == 0.0 {
            // Horizontal: ending on the axis (the nearest point of the ball) needs
            // t = √(2(d − r)/a_h), a_h = √(a_max² − g²); sinking within the ball is faster still:
            // ‖(d, 0, g t²/2)‖ = a_max t²/2 + r.
            let a_h = (a * a - 9.81 * 9.81).sqrt();
            let t_axis = (2.0 * (d - r) / a_h).sqrt();
            // (a² − g²)/4·s² + r·a·s + r² − d² = 0 for s = t²: the positive root.
            let (qa, qb, qc) = ((a * a - 9.81 * 9.81) / 4.0, r * a, r * r - d * d);
            let t_c = ((-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa)).sqrt();
            assert!(t_c < t_axis && t_axis - t_c < 0.01 * t_axis, "{t_c} {t_axis}");
            assert!((p.time - t_c).abs() <= h && (p.time - t_axis).abs() <= h + 0.01 * t_axis);
        }
        if w.x == 0.0 && w.y == 0.0 && w.z > 0.0 {
            // Straight up: t = √(2(d − r)/(a_max − g)).
            let t_c = (2.0 * (d - r) / (a - 9.81)).sqrt();
            assert!((p.time - t_c).abs() <= h, "{} {t_c}", p.time);
        }
        check_constraints(&problem(&[w], r, h), &pm, &p);
    }
}

/// Recompute the states from the accelerations by the env's update and check every constraint.
fn check_constraints(prob: &CourseProblem, pm: &PointMass, p: &Plan) {
    assert_eq!(p.accelerations.len(), p.steps);
    assert!((p.time - p.steps as f64 * prob.h).abs() < 1e-12);
    let (mut x, mut v) = (prob.start, prob.velocity);
    let mut xs = vec![x];
    for u in &p.accelerations {
        assert!(u.norm() <= pm.accel_max * (1.0 + 1e-12), "{}", u.norm());
        if pm.planar {
            assert_eq!(u.y, 0.0);
        }
        v += (u + pm.gravity) * prob.h;
        x += v * prob.h;
        xs.push(x);
    }
    assert_eq!(*p.passage_steps.last().unwrap(), p.steps);
    assert!(p.passage_steps.windows(2).all(|w| w[0] < w[1]) && p.passage_steps[0] >= 1);
    for (&j, t) in p.passage_steps.iter().zip(&prob.targets) {
        assert!((xs[j] - t).norm() < prob.r_tol, "{j}: {}", (xs[j] - t).norm());
    }
    assert!(p.miss_one_step_less >= prob.r_tol * (1.0 - 1e-9));
}

fn office_problem(substeps: usize) -> CourseProblem {
    CourseProblem::for_course(
        &EnvConfig::office(),
        &flyonic::sim::path::office_track(),
        substeps,
    )
    .unwrap()
}

/// The reference lap (tests/data/office_min_time_lap.csv): 107 env steps of the full vehicle,
/// found by an independent minimum-time optimisation and replayed through the env.
fn reference_lap() -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/office_min_time_lap.csv"
    ))
    .unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn office_bound_is_a_few_percent_below_the_vehicle_optimum_and_below_the_reference_lap() {
    let pm = crazyflie();
    let prob = office_problem(1);
    let p = plan(&prob, &pm, &SearchOptions::default()).unwrap();
    check_constraints(&prob, &pm, &p);
    let lap = reference_lap();
    let lap_time = lap.last().unwrap()[1];
    assert_eq!(lap.len() - 1, 107);
    assert!((lap_time - 2.675).abs() < 1e-9);
    // Within a few percent below the full vehicle's continuous optimum 2.658 s, never above the lap.
    assert!(
        p.time <= lap_time && p.time < 2.658 && p.time > 0.96 * 2.658,
        "{}",
        p.time
    );
    // The lap itself is a point-mass trajectory of the same model: its accelerations
    // (v_{k+1} − v_k)/Δt minus g stay within a_max, its positions follow x_{k+1} = x_k + Δt·v_{k+1},
    // and it reaches the targets in order. (The CSV holds 9 significant digits.)
    let dt = 0.025;
    let targets = &prob.targets;
    for w in lap.windows(2) {
        let (x0, x1) = (
            Vec3::new(w[0][2], w[0][3], w[0][4]),
            Vec3::new(w[1][2], w[1][3], w[1][4]),
        );
        let (v0, v1) = (
            Vec3::new(w[0][5], w[0][6], w[0][7]),
            Vec3::new(w[1][5], w[1][6], w[1][7]),
        );
        let u = (v1 - v0) / dt - G;
        assert!(u.norm() <= pm.accel_max * (1.0 + 1e-5), "{}", u.norm());
        assert!((x1 - x0 - v1 * dt).norm() < 1e-6);
        let reached = w[1][16] as usize;
        if reached > w[0][16] as usize {
            assert!((x1 - targets[reached - 2]).norm() < 0.5);
        }
    }
    assert_eq!(lap.last().unwrap()[16] as usize, 9);
}

#[test]
fn finer_steps_approach_the_continuous_point_mass_time() {
    // The independent continuous-time point-mass optimum is 2.604 s; on h = Δt/2 the bound lies
    // within h of it, and below the vehicle's 2.658 s.
    let pm = crazyflie();
    let p = plan(&office_problem(2), &pm, &SearchOptions::default()).unwrap();
    assert!(
        (p.time - 2.604).abs() <= 0.0125 + 1e-9 && p.time < 2.658,
        "{}",
        p.time
    );
    check_constraints(&office_problem(2), &pm, &p);
}

#[test]
fn a_larger_r_tol_never_gives_a_longer_bound() {
    let pm = crazyflie();
    let targets = [
        Vec3::new(3.0, 1.0, 1.5),
        Vec3::new(5.0, -2.0, 2.5),
        Vec3::new(4.0, -5.0, 4.0),
    ];
    let mut last = f64::INFINITY;
    for r in [0.2, 0.35, 0.5, 0.8, 1.2] {
        let p = plan(&problem(&targets, r, 0.025), &pm, &SearchOptions::default()).unwrap();
        assert!(p.time <= last, "r_tol {r}: {} after {last}", p.time);
        last = p.time;
    }
}

#[test]
fn no_passage_steps_work_with_one_step_less() {
    // Two targets: every j_1 < n − 1 for n − 1 steps is certified infeasible or at least no
    // better than r_tol, so the search's local choice of passages is the global one here.
    let pm = crazyflie();
    let prob = problem(&[Vec3::new(3.0, 1.0, 1.0), Vec3::new(5.0, -2.0, 2.0)], 0.5, 0.025);
    let p = plan(&prob, &pm, &SearchOptions::default()).unwrap();
    let n = p.steps - 1;
    let mut f = Feasibility::new(&prob, &pm);
    for j in 1..n {
        f.set_passages(&[j, n]);
        let b = f.solve(prob.r_tol, 1e-7, 200_000);
        assert!(b.lower <= b.upper + 1e-12);
        assert!(b.upper >= prob.r_tol, "j_1 = {j}: {b:?}");
    }
}

#[test]
fn bad_input_is_refused_with_the_field() {
    let pm = crazyflie();
    let opts = SearchOptions::default();
    let cases: [(CourseProblem, &str); 4] = [
        (problem(&[], 0.5, 0.025), "targets"),
        (
            problem(&[Vec3::new(f64::NAN, 0.0, 0.0)], 0.5, 0.025),
            "targets[0][0]",
        ),
        (problem(&[Vec3::new(1.0, 0.0, 0.0)], 0.0, 0.025), "r_tol"),
        (problem(&[Vec3::new(1.0, 0.0, 0.0)], -1.0, 0.025), "r_tol"),
    ];
    for (prob, field) in cases {
        let e = plan(&prob, &pm, &opts).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
    let two = [Vec3::zeros(), Vec3::new(1.0, 0.0, 0.0)];
    let e = CourseProblem::for_course(&EnvConfig::office(), &two, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("course") && e.contains("2 points"), "{e}");
    let e = PointMass::new(5.0, G, false).unwrap_err().to_string();
    assert!(e.contains("accel_max") && e.contains("cannot lift off"), "{e}");
}

fn temp_toml(name: &str, text: &str) -> std::path::PathBuf {
    let p = std::env::temp_dir().join(format!("flyonic-plan-{}-{name}.toml", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn cli_prints_the_bound_writes_files_and_refuses_bad_courses() {
    let out = std::env::temp_dir().join(format!("flyonic-plan-out-{}", std::process::id()));
    let (code, stdout, stderr) = run_flyonic(&["plan", "office", "--out", out.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{stderr}");
    let line = stdout.lines().find(|l| l.starts_with("reference")).unwrap();
    let t: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(t <= 2.675 && t > 0.96 * 2.658, "{line}");
    let csv = std::fs::read_to_string(out.join("plan.csv")).unwrap();
    // Header plus the reset state plus one row per step.
    assert_eq!(csv.lines().count(), 2 + (t / 0.025).round() as usize);
    assert!(std::fs::read_to_string(out.join("plan.svg"))
        .unwrap()
        .starts_with("<svg"));
    std::fs::remove_dir_all(&out).unwrap();
    // A random course: the seed picks the course `flyonic fly --seed` flies.
    let (code, a, _) = run_flyonic(&["plan", "quadrotor3d", "--seed", "3"]);
    let (_, b, _) = run_flyonic(&["plan", "quadrotor3d", "--seed", "4"]);
    assert_eq!(code, Some(0));
    assert!(a.contains("seed 3") && a.lines().nth(2) != b.lines().nth(2));
    for (name, text, needle) in [
        (
            "weak",
            "env = \"quadrotor3d\"\ngravity = [0.0, 0.0, -30.0]\n",
            "cannot lift off",
        ),
        (
            "one",
            "env = \"quadrotor3d\"\nnum_waypoints = 1\n",
            "num_waypoints",
        ),
        ("rtol", "env = \"office\"\nr_tol = 0.0\n", "r_tol"),
    ] {
        let f = temp_toml(name, text);
        let (code, _, stderr) = run_flyonic(&["plan", f.to_str().unwrap()]);
        std::fs::remove_file(&f).unwrap();
        assert_eq!(code, Some(1), "{name}");
        assert!(stderr.contains(needle), "{name}: {stderr}");
    }
}

#[test]
fn eval_reports_the_gap_of_each_success() {
    let (code, stdout, stderr) = run_flyonic(&[
        "eval",
        "results/office_fast_min_time_stage6/checkpoint.safetensors",
        "--deterministic",
        "--episodes",
        "2",
        "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let o: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let g = &o["optimality_gap"];
    let t = o["avg_completion_time"].as_f64().unwrap();
    let bound = g["reference"][0].as_f64().unwrap();
    assert!(bound <= t && bound <= 2.675);
    assert!((g["gap"][0].as_f64().unwrap() - t / bound).abs() < 1e-12);
    assert!((g["mean"].as_f64().unwrap() - t / bound).abs() < 1e-12);
}

#[test]
fn eval_of_the_pid_baseline_reports_its_gap_too() {
    // The controller path reports the same gap as a policy's: its completion time over the
    // office bound, which lies between 0.96 × the independent 2.658 s optimum and the 2.675 s
    // reference lap.
    let (code, stdout, stderr) = run_flyonic(&[
        "eval",
        "--controller",
        "pid-tuned",
        "--env",
        "office",
        "--episodes",
        "1",
        "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let o: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let g = &o["optimality_gap"];
    let t = o["avg_completion_time"].as_f64().unwrap();
    let bound = g["reference"][0].as_f64().unwrap();
    assert!((0.96 * 2.658..=2.675).contains(&bound), "{g}");
    assert!((g["gap"][0].as_f64().unwrap() - t / bound).abs() < 1e-12, "{g}");
    assert!((g["mean"].as_f64().unwrap() - t / bound).abs() < 1e-12, "{g}");
}

#[test]
fn eval_matches_given_courses_to_their_episodes() {
    // Three courses of different lengths on more envs than courses: the report pairs each episode
    // with its own course (a mismatch of path lengths would be refused).
    let courses = serde_json::json!([
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.5, 1.5],
            [2.0, -0.5, 3.0],
            [2.5, 0.0, 4.0],
            [3.0, 0.0, 5.0]
        ],
        [
            [0.0, 0.0, 0.0],
            [-1.5, 1.0, 1.0],
            [-2.5, 2.5, 2.0],
            [-2.0, 4.0, 3.5],
            [-2.0, 5.0, 4.0]
        ],
        [
            [0.0, 0.0, 0.0],
            [0.5, -2.0, 2.0],
            [2.0, -3.0, 4.5],
            [4.0, -3.5, 5.5],
            [5.0, -4.0, 6.0]
        ]
    ]);
    let f = std::env::temp_dir().join(format!("flyonic-plan-courses-{}.json", std::process::id()));
    std::fs::write(&f, courses.to_string()).unwrap();
    let (code, stdout, stderr) = run_flyonic(&[
        "eval",
        "results/quadrotor3d_fast_min_time_stage8/checkpoint.safetensors",
        "--deterministic",
        "--trajectories",
        f.to_str().unwrap(),
        "--json",
    ]);
    std::fs::remove_file(&f).unwrap();
    assert_eq!(code, Some(0), "{stderr}");
    let o: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let bounds = o["optimality_gap"]["reference"].as_array().unwrap();
    assert_eq!(bounds.len(), 3);
    for b in bounds.iter().filter_map(|b| b.as_f64()) {
        assert!(b > 0.5 && b < 3.0, "{b}");
    }
}

/// The horizontal training courses of the world-velocity generalist, as its README evaluates them
/// (`flyonic eval … --env FILE`).
const HORIZONTAL: &str = "env = \"office\"\nphase = \"fast\"\nfinal_lookahead = \"straight\"\n\
                          lookahead_targets = 3\nvelocity_frame = \"world\"\n\
                          [waypoints]\ngenerator = \"horizontal\"\n";

/// The flight of the world-velocity generalist (deterministic) on `course`: the centre of mass
/// `(x_k, v_k)` after every step (world frame) and whether every target was reached.
fn generalist_flight(cfg: &EnvConfig, course: &[Vec3]) -> (Vec<(Vec3, Vec3)>, bool) {
    use rand::SeedableRng;
    let ck = flyonic::checkpoint::Checkpoint::read(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/results/office_generalisation_one_run_world_velocity/checkpoint.safetensors"
    )))
    .unwrap();
    let mut policy = ck.policy().unwrap();
    let mut env = flyonic::env::make_env(cfg).unwrap();
    let mut obs = env.reset_with_waypoints(course).unwrap().to_vec();
    let state = |b: &flyonic::sim::integrate::RigidBodyState| (b.x_w, b.r_w * b.v_b);
    let mut states = vec![state(env.body())];
    let mut action = vec![0.0; 4];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    loop {
        policy.act(&obs, 1, true, &mut rng, &mut action);
        let s = env.step(&action).unwrap();
        let (done, end) = (s.done(), s.info.end);
        obs = s.obs.to_vec();
        states.push(state(env.body()));
        if done {
            return (states, end == Some(flyonic::env::EndReason::Success));
        }
    }
}

/// Issue 26's counterexample: episode 147 of the deterministic evaluation on the horizontal
/// courses (32 envs, seed 1000003: env 23's second course). The generalist flies it in 159 env
/// steps, and its centre of mass is a point-mass sequence (`u_k = (v_{k+1} − v_k)/Δt − g` within
/// a_max, `x_{k+1} = x_k + Δt·v_{k+1}`), so the point-mass minimum is at most 159 steps. The
/// planner said 162 (gap 0.981) and reported its successful probe with 161 steps as a "closest
/// miss" of 0.49935 m < r_tol = 0.5 m: its bisection had declared step counts infeasible that
/// were not. Now a successful probe is taken and the probe repeated; the search is still local,
/// so its value is called a reference, not a bound (`the_plan_is_called_a_reference_not_a_bound`).
#[test]
fn a_flown_lap_is_never_faster_than_the_reference_of_its_course() {
    let cfg = EnvConfig::from_toml_str(HORIZONTAL, "horizontal").unwrap();
    let course = flyonic::plan::gap::episode_courses(&cfg, 32, 1_000_003, 200)
        .unwrap()
        .swap_remove(147);
    let pm = PointMass::for_env(&cfg).unwrap();
    let prob = CourseProblem::for_course(&cfg, &course, 1).unwrap();
    let p = plan(&prob, &pm, &SearchOptions::default()).unwrap();
    // The plan is feasible and the probe with one step fewer found nothing (≥ r_tol).
    check_constraints(&prob, &pm, &p);
    let (states, success) = generalist_flight(&cfg, &course);
    let steps = states.len() - 1;
    assert!(success && steps == 159, "{steps} steps, success {success}");
    let dt = cfg.dt;
    let mut peak: f64 = 0.0;
    for w in states.windows(2) {
        let ((x0, v0), (x1, v1)) = (w[0], w[1]);
        assert!(
            (x1 - x0 - v1 * dt).norm() < 1e-12,
            "{}",
            (x1 - x0 - v1 * dt).norm()
        );
        peak = peak.max(((v1 - v0) / dt - pm.gravity).norm());
    }
    // 22.43 m/s² (issue 26) against a_max = 22.816 m/s².
    assert!((peak - 22.43).abs() < 0.01 && peak < pm.accel_max, "{peak}");
    assert!(
        p.steps <= steps,
        "reference {} steps above the flown {steps}",
        p.steps
    );
}

/// The planner's value is the time of a point-mass plan its local search found (above a flown lap
/// once, `a_flown_lap_is_never_faster_than_the_reference_of_its_course`), so neither the CLI nor
/// the docs call it a bound or say that no policy can finish faster.
#[test]
fn the_plan_is_called_a_reference_not_a_bound() {
    let claims = [
        "lower bound",
        "point-mass bound",
        "no policy",
        "as fast as physically possible",
        "\"bound\"",
    ];
    let mut texts: Vec<(String, String)> = Vec::new();
    for args in [
        &["plan", "--help"][..],
        &["plan", "office"][..],
        &["eval", "--help"][..],
        &["--help"][..],
    ] {
        let (code, stdout, stderr) = run_flyonic(args);
        assert_eq!(code, Some(0), "{args:?}: {stderr}");
        texts.push((format!("flyonic {}", args.join(" ")), stdout));
    }
    let root = env!("CARGO_MANIFEST_DIR");
    let mut files = vec![
        "README.md".to_string(),
        "docs/README.md".into(),
        "docs/planning.md".into(),
        "docs/training.md".into(),
        "docs/python.md".into(),
        "python/flyonic/evaluation.py".into(),
    ];
    for e in std::fs::read_dir(format!("{root}/results")).unwrap() {
        let readme = e.unwrap().path().join("README.md");
        if readme.is_file() {
            files.push(readme.strip_prefix(root).unwrap().display().to_string());
        }
    }
    for f in files {
        texts.push((f.clone(), std::fs::read_to_string(format!("{root}/{f}")).unwrap()));
    }
    for (name, text) in &texts {
        let flat = text.replace('\n', " ").replace("  ", " ").to_lowercase();
        for c in claims {
            assert!(!flat.contains(c), "{name} says {c:?}");
        }
    }
    let (_, plan_out) = &texts[1];
    assert!(
        plan_out.lines().any(|l| l.starts_with("reference ")),
        "{plan_out}"
    );
}

/// `eval --reference FILE` flies the file's courses and divides by its times: a course with a
/// time gets `t_end / time`, one without none; a file for another env, a bad time or a success
/// whose course has no entry are refused by name.
#[test]
fn eval_divides_by_the_given_full_model_references() {
    let cfg = EnvConfig::vtol3d();
    let mut env = flyonic::env::make_env(&cfg).unwrap();
    let mut courses = Vec::new();
    for seed in [4u64, 5] {
        env.reset(&mut flyonic::env::env_rng(seed, 0)).unwrap();
        let pts: Vec<[f64; 3]> = env.course().points().iter().map(|p| [p.x, p.y, p.z]).collect();
        courses.push(pts);
    }
    let file = |name: &str, env: &str, times: [Option<f64>; 2]| {
        let rows: Vec<serde_json::Value> = courses
            .iter()
            .zip(times)
            .map(|(c, t)| match t {
                Some(t) => serde_json::json!({"course": c, "time": t}),
                None => serde_json::json!({"course": c}),
            })
            .collect();
        temp_toml(
            name,
            &serde_json::json!({"env": env, "courses": rows}).to_string(),
        )
    };
    let policy = "results/vtol3d/checkpoint.safetensors";
    let f = file("ref.json", "vtol3d", [Some(2.5), None]);
    let (code, stdout, stderr) = run_flyonic(&[
        "eval",
        policy,
        "--reference",
        f.to_str().unwrap(),
        "--deterministic",
        "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let o: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(o["episodes"], 2);
    let g = &o["optimality_gap"];
    assert_eq!(g["reference_kind"], "full_model");
    assert_eq!(g["reference"][0], 2.5);
    assert!(g["reference"][1].is_null() && g["gap"][1].is_null(), "{g}");
    // The gap times the reference is the episode's completion time: whole env steps, at least
    // the best of the two.
    let t0 = g["gap"][0].as_f64().unwrap() * 2.5;
    assert!(((t0 / 0.025) - (t0 / 0.025).round()).abs() < 1e-9, "{t0}");
    assert!(t0 >= o["best_completion_time"].as_f64().unwrap() - 1e-12, "{t0}");
    let (_, table, _) = run_flyonic(&[
        "eval",
        policy,
        "--reference",
        f.to_str().unwrap(),
        "--deterministic",
    ]);
    assert!(table.contains("full-model reference 2.500 s"), "{table}");

    let other = file("other.json", "vtol2d", [Some(2.5), Some(2.5)]);
    let (code, _, e) = run_flyonic(&["eval", policy, "--reference", other.to_str().unwrap()]);
    assert!(
        code != Some(0) && e.contains("--reference") && e.contains("vtol2d"),
        "{e}"
    );
    let bad = file("bad.json", "vtol3d", [Some(-1.0), Some(2.5)]);
    let (code, _, e) = run_flyonic(&["eval", policy, "--reference", bad.to_str().unwrap()]);
    assert!(
        code != Some(0) && e.contains("courses[0].time") && e.contains("-1"),
        "{e}"
    );
    let (code, _, e) = run_flyonic(&[
        "eval",
        policy,
        "--reference",
        f.to_str().unwrap(),
        "--episodes",
        "3",
    ]);
    assert!(code != Some(0) && e.contains("--episodes"), "{e}");
}
