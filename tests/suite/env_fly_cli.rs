//! `flyonic fly` writes a trajectory (CSV, JSON) and a plot (SVG) for every env and controller,
//! and refuses a controller it cannot load with a clear message.

/// `flyonic fly ARGS…`: success, stdout, stderr.
fn fly(args: &[&str]) -> (bool, String, String) {
    let (code, out, err) = crate::run_flyonic(&[&["fly"], args].concat());
    (code == Some(0), out, err)
}

#[test]
fn fly_writes_trajectory_and_plot() {
    let base = std::env::temp_dir().join(format!("flyonic-fly-{}", std::process::id()));
    for (env, controller) in [
        ("quadrotor3d", "hover"),
        ("vtol2d", "random"),
        ("office", "random"),
    ] {
        let dir = base.join(format!("{env}-{controller}"));
        let (ok, stdout, stderr) = fly(&[
            "--env",
            env,
            "--controller",
            controller,
            "--seed",
            "4",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(ok, "{stderr}");
        assert!(stdout.contains(env) && stdout.contains("steps"), "{stdout}");
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("trajectory.json")).unwrap()).unwrap();
        let points = json["points"].as_array().unwrap();
        let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
        // Header + one row per point (the reset state first).
        assert_eq!(csv.lines().count(), points.len() + 1);
        assert!(csv.starts_with("step,t,x,y,z,"));
        assert_eq!(json["env"], env);
        assert!(
            json["end"].is_string(),
            "every default episode ends: {}",
            json["end"]
        );
        let svg = std::fs::read_to_string(dir.join("trajectory.svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        let panels = if env == "vtol2d" { 2 } else { 3 };
        assert_eq!(svg.matches("<clipPath").count(), panels);
    }
    // Hover in 3D runs to the time limit: 480 steps.
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(base.join("quadrotor3d-hover/trajectory.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["points"].as_array().unwrap().len(), 481);
    assert_eq!(json["end"], "time_limit");
    std::fs::remove_dir_all(&base).unwrap();
}

#[test]
fn fly_rejects_unknown_controllers() {
    let dir = std::env::temp_dir().join(format!("flyonic-fly-bad-{}", std::process::id()));
    let (ok, _, stderr) = fly(&[
        "--controller",
        "no/such/policy.safetensors",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("--controller") && stderr.contains("no such file"),
        "{stderr}"
    );
    let (ok, _, stderr) = fly(&["--controller", "Cargo.toml", "--out", dir.to_str().unwrap()]);
    assert!(!ok, "a file that is not a policy is refused: {stderr}");
    assert!(!dir.exists());
}

/// `--env` with a trained policy flies that env (the policy's reward phase kept), refuses one of
/// another size, and is refused together with `--config`.
#[test]
fn fly_honours_env_for_a_policy() {
    let d = std::env::temp_dir().join(format!("flyonic-fly-env-{}", std::process::id()));
    let policy = "results/quadrotor3d_slow_improved/checkpoint.safetensors";
    let json = |dir: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("trajectory.json")).unwrap()).unwrap()
    };
    // Without --env: the env it was trained on.
    let (ok, stdout, stderr) = fly(&["--controller", policy, "--out", d.join("own").to_str().unwrap()]);
    assert!(ok, "{stderr}");
    assert!(stdout.starts_with("quadrotor3d"), "{stdout}");
    assert_eq!(json(&d.join("own"))["env"], "quadrotor3d");
    // --env office: the office track (9 targets), with the policy's (slow) phase.
    let (ok, stdout, stderr) = fly(&[
        "--controller",
        policy,
        "--env",
        "office",
        "--max-steps",
        "50",
        "--out",
        d.join("office").to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.starts_with("office"), "{stdout}");
    let j = json(&d.join("office"));
    assert_eq!(j["env"], "office");
    assert_eq!(j["n_targets"], 9, "the office track's nine targets");
    // --env vtol2d: another observation and action size, refused like eval refuses it.
    let (ok, _, stderr) = fly(&[
        "--controller",
        policy,
        "--env",
        "vtol2d",
        "--out",
        d.join("v").to_str().unwrap(),
    ]);
    assert!(!ok);
    for n in ["--controller", "21 observations to 4 actions", "vtol2d"] {
        assert!(stderr.contains(n), "{n:?} missing in: {stderr}");
    }
    // --env and --config together are refused instead of ignoring one.
    let (ok, _, stderr) = fly(&[
        "--env",
        "office",
        "--config",
        "Cargo.toml",
        "--out",
        d.join("c").to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("--env") && stderr.contains("--config"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A policy of the generalisation protocol trains on horizontal courses in an `office` env and is
/// evaluated on the office track (`[eval] env`): `flyonic fly` without `--env` and `flyonic eval`
/// and `fly` with `--env office` all fly the office track, the run's evaluation env.
#[test]
fn env_office_flies_the_runs_evaluation_env() {
    let d = std::env::temp_dir().join(format!("flyonic-fly-evalenv-{}", std::process::id()));
    let policy = "results/office_generalisation_one_run_world_velocity/checkpoint.safetensors";
    for (name, extra) in [("own", &[][..]), ("office", &["--env", "office"][..])] {
        let dir = d.join(name);
        let args = [
            &["--controller", policy, "--deterministic", "--max-steps", "20"][..],
            extra,
            &["--out", dir.to_str().unwrap()],
        ]
        .concat();
        let (ok, _, stderr) = fly(&args);
        assert!(ok, "{stderr}");
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("trajectory.json")).unwrap()).unwrap();
        assert_eq!(j["waypoints"][1], serde_json::json!([7.0, 1.5, 0.4]), "{name}");
    }
    let (code, out, err) = crate::run_flyonic(&[
        "eval",
        policy,
        "--env",
        "office",
        "--deterministic",
        "--episodes",
        "1",
        "--json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let bound = j["optimality_gap"]["reference"][0].as_f64().unwrap();
    assert!(
        (bound - 2.600).abs() < 0.01,
        "the office track's bound, got {bound}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// `--reference`: split times against the minimum-time office lap. The reference's instants are
/// the steps at which the lap's own `reached` column (recorded outside this project) counts up,
/// and the flight's are where its `trajectory.csv` does; the last cumulative loss is the
/// completion time minus the lap's 2.675 s.
#[test]
fn reference_gives_split_times_against_the_minimum_time_lap() {
    let d = std::env::temp_dir().join(format!("flyonic-fly-splits-{}", std::process::id()));
    let policy = "results/office_generalisation_one_run_world_velocity/checkpoint.safetensors";
    let lap = "tests/data/office_min_time_lap.csv";
    let out = d.join("splits");
    let (ok, stdout, stderr) = fly(&[
        "--controller",
        policy,
        "--deterministic",
        "--reference",
        lap,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("cumulative loss [ms]"), "{stdout}");
    let count_up_steps = |text: &str| -> Vec<f64> {
        let mut rows = text.lines();
        let header: Vec<&str> = rows.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (t, reached) = (col("t"), col("reached"));
        let mut seen = 0;
        let mut out = Vec::new();
        for r in rows {
            let cells: Vec<&str> = r.split(',').collect();
            let n: usize = cells[reached].parse().unwrap();
            while seen < n {
                out.push(cells[t].parse().unwrap());
                seen += 1;
            }
        }
        out
    };
    let lap_t = count_up_steps(&std::fs::read_to_string(lap).unwrap());
    let steps: Vec<f64> = lap_t.iter().map(|t| (t / 0.025_f64).round()).collect();
    assert_eq!(steps, vec![0.0, 29.0, 36.0, 57.0, 67.0, 79.0, 88.0, 96.0, 107.0]);
    let flight_t = count_up_steps(&std::fs::read_to_string(out.join("trajectory.csv")).unwrap());
    let splits = std::fs::read_to_string(out.join("splits.csv")).unwrap();
    let rows: Vec<Vec<f64>> = splits
        .lines()
        .skip(1)
        .map(|r| r.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect())
        .collect();
    assert_eq!(rows.len(), 9, "{splits}");
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], (k + 1) as f64);
        assert!((row[1] - flight_t[k]).abs() < 1e-9, "{splits}");
        assert!((row[4] - lap_t[k]).abs() < 1e-9, "{splits}");
        assert!((row[8] - (flight_t[k] - lap_t[k])).abs() < 1e-9, "{splits}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("trajectory.json")).unwrap()).unwrap();
    let completion = j["completion_time"].as_f64().unwrap();
    assert!((rows[8][8] - (completion - 2.675)).abs() < 1e-9, "{splits}");

    // A reference of another course is refused, and so is one without a `reached` column.
    let hover = d.join("hover");
    let (ok, _, stderr) = fly(&["--out", hover.to_str().unwrap(), "--max-steps", "3"]);
    assert!(ok, "{stderr}");
    let other = hover.join("trajectory.json");
    let (ok, _, stderr) = fly(&[
        "--controller",
        policy,
        "--reference",
        other.to_str().unwrap(),
        "--out",
        d.join("x").to_str().unwrap(),
    ]);
    assert!(
        !ok && stderr.contains("--reference") && stderr.contains("another course"),
        "{stderr}"
    );
    let bare = d.join("bare.csv");
    std::fs::write(&bare, "t,x,y,z\n0,0,0,0\n0.025,0,0,0\n").unwrap();
    let (ok, _, stderr) = fly(&[
        "--env",
        "office",
        "--reference",
        bare.to_str().unwrap(),
        "--out",
        d.join("y").to_str().unwrap(),
    ]);
    assert!(!ok && stderr.contains("`reached` column"), "{stderr}");
    std::fs::remove_dir_all(&d).unwrap();
}
