//! `flyonic eval --robustness` and the per-episode record of randomised parameters in
//! `flyonic eval --json`, on a committed 3D policy (results/quadrotor3d_slow_improved).

use crate::run_flyonic;

const POLICY: &str = "results/quadrotor3d_slow_improved/checkpoint.safetensors";

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(stdout: &str) -> serde_json::Value {
    serde_json::from_str(stdout.trim()).unwrap()
}

#[test]
fn the_nominal_value_of_a_sweep_is_the_plain_evaluation_and_the_files_are_written() {
    let dir = temp_dir("robustness");
    let prefix = dir.join("mass");
    let base = ["eval", POLICY, "--episodes", "12", "--deterministic"];
    let (code, out, err) = run_flyonic(
        &[
            &base[..],
            &[
                "--robustness",
                "mass=0.5,1.0",
                "--robustness-out",
                prefix.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    assert_eq!(code, Some(0), "{err}");
    let rows: Vec<Vec<String>> = out
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows[0][..4], ["parameter", "value", "episodes", "success_rate"]);
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[1][..3], ["mass", "0.5", "12"]);
    // Mass × 1 draws nothing: the same courses and actions as `flyonic eval` itself.
    let (code, plain, err) = run_flyonic(&[&base[..], &["--json"]].concat());
    assert_eq!(code, Some(0), "{err}");
    let plain = json(&plain);
    assert!(
        plain.get("per_episode").is_none(),
        "no randomisation: output unchanged"
    );
    // The end-reason counts add up to the episodes, and successes to the success rate.
    let ends = plain["end_reasons"].as_object().unwrap();
    let total: u64 = ends.values().map(|v| v.as_u64().unwrap()).sum();
    assert_eq!(total, plain["episodes"].as_u64().unwrap());
    let successes = ends.get("success").and_then(|v| v.as_u64()).unwrap_or(0) as f64;
    assert_eq!(successes / total as f64, plain["success_rate"].as_f64().unwrap());
    let nominal = &rows[2];
    assert_eq!(nominal[..2], ["mass", "1"]);
    assert_eq!(
        nominal[3].parse::<f64>().unwrap(),
        plain["success_rate"].as_f64().unwrap()
    );
    assert_eq!(
        nominal[7].parse::<f64>().unwrap(),
        plain["mean_return"].as_f64().unwrap()
    );
    assert_eq!(
        std::fs::read_to_string(prefix.with_extension("csv")).unwrap(),
        out,
        "the CSV file is what was printed"
    );
    let svg = std::fs::read_to_string(prefix.with_extension("svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("Success rate over mass scale"));
    // A bad spec names the option.
    let (code, _, err) = run_flyonic(&[&base[..], &["--robustness", "mass=2:1:3"]].concat());
    assert_ne!(code, Some(0));
    assert!(err.contains("--robustness"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn eval_json_records_the_drawn_parameters_per_episode() {
    let dir = temp_dir("drawn");
    let env = dir.join("env.toml");
    std::fs::write(
        &env,
        "env = \"quadrotor3d\"\n[randomize]\nmass = { uniform = [0.8, 1.2] }\ngravity = { normal = [1.0, 0.02] }\n",
    )
    .unwrap();
    let (code, out, err) = run_flyonic(&[
        "eval",
        POLICY,
        "--episodes",
        "6",
        "--env",
        env.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let o = json(&out);
    let per = o["per_episode"].as_array().unwrap();
    assert_eq!(per.len(), 6);
    let succ = per.iter().filter(|e| e["success"] == true).count() as f64;
    assert_eq!(succ / 6.0, o["success_rate"].as_f64().unwrap());
    let mut masses = Vec::new();
    for e in per {
        let d = &e["drawn"];
        let m = d["mass"].as_f64().unwrap();
        assert!((0.8..1.2).contains(&m), "{m}");
        assert!((0.94..=1.06).contains(&d["gravity"].as_f64().unwrap()));
        assert_eq!(d["thrust"], 1.0);
        masses.push(m);
    }
    masses.dedup();
    assert_eq!(masses.len(), 6, "a fresh draw per episode");
    std::fs::remove_dir_all(dir).unwrap();
}
