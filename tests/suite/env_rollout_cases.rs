//! `env_rollout` cases: random input-only rollouts round-trip through `--emit` and replay, the
//! flyonic binary replays validation/rollout_*.json, and malformed rollout cases are errors
//! that name the case and the field.

use flyonic::parity::cases::{self, CaseFile, EmitOptions, Function, RandomOptions, Report};
use std::process::Command;

fn rollouts_only(n: usize, seed: u64, opt: RandomOptions) -> CaseFile {
    let mut file = cases::random_cases_with(
        n,
        seed,
        &RandomOptions {
            include_rollouts: true,
            ..opt
        },
    );
    file.cases.retain(|c| c.fn_name == "env_rollout");
    file
}

#[test]
fn random_rollouts_round_trip_through_emit_and_replay() {
    let inputs = rollouts_only(30, 4, RandomOptions::mixed());
    assert_eq!(inputs.cases.len(), 30);
    let envs: Vec<String> = inputs
        .cases
        .iter()
        .map(|c| c.params.as_ref().unwrap()["env"].as_str().unwrap().to_string())
        .collect();
    for e in ["quadrotor3d", "vtol2d", "office"] {
        assert!(envs.iter().any(|x| x == e), "{e} drawn");
    }
    let text = inputs.to_json_string();
    let back = CaseFile::from_json_str(&text, "rollouts.json").unwrap();
    assert_eq!(back, inputs);
    let filled = cases::emit(&back, EmitOptions::default()).unwrap();
    // Emitted values survive the text round trip bit for bit and replay with zero error.
    let again = CaseFile::from_json_str(&filled.to_json_string(), "filled.json").unwrap();
    let mut report = Report::new();
    cases::replay(&again, "filled.json", &mut report).unwrap();
    assert!(report.passed(false), "\n{}", report.table(false));
    assert!(
        report.rows.iter().all(|r| r.max_abs == 0.0),
        "\n{}",
        report.table(false)
    );
    // Some rollouts end early (done) and some run through all their actions.
    let lens: Vec<(usize, usize)> = again
        .cases
        .iter()
        .map(|c| {
            let e = c.expected.as_ref().unwrap();
            (
                e["rewards"].as_array().unwrap().len(),
                c.input["actions"].as_array().unwrap().len(),
            )
        })
        .collect();
    assert!(
        lens.iter().any(|(r, a)| r < a) && lens.iter().any(|(r, a)| r == a),
        "{lens:?}"
    );
    assert!(Function::EnvRollout.is_supported());
}

#[test]
fn the_generator_is_seeded_and_respects_fixed_switches() {
    let opt = RandomOptions {
        gravity: Some([0.0, 0.0, 0.0]),
        coefficients: Some(flyonic::sim::params::Coefficients::Corrected),
        ..RandomOptions::mixed()
    };
    let a = rollouts_only(10, 9, opt);
    assert_eq!(a, rollouts_only(10, 9, opt));
    for c in &a.cases {
        let p = c.params.as_ref().unwrap();
        assert_eq!(p["gravity"], serde_json::json!([0.0, 0.0, 0.0]), "{}", c.id);
        if p["env"] != "vtol2d" {
            assert_eq!(p["coefficients"], "corrected", "{}", c.id);
        }
    }
}

fn replay_text(text: &str) -> String {
    let file = CaseFile::from_json_str(text, "bad.json").unwrap();
    let mut report = Report::new();
    match cases::replay(&file, "bad.json", &mut report) {
        Ok(()) => format!("no error:\n{}", report.table(false)),
        Err(e) => e.to_string(),
    }
}

#[test]
fn malformed_rollout_cases_name_the_field() {
    let wrap = |params: &str, input: &str| {
        format!(
            r#"{{"format": "flyonic-cases", "version": 1, "source": "t", "cases": [
            {{"id": "r1", "fn": "env_rollout", "params": {params}, "input": {input},
              "expected": {{"observations": [], "rewards": [], "dones": [], "t_end": 0, "reached": []}}}}]}}"#
        )
    };
    let w = r#""waypoints": [[0,0,0],[0,0,1],[0,0,2]]"#;
    let cases = [
        (wrap("{}", &format!("{{{w}, \"actions\": []}}")), "params.env"),
        (
            wrap(r#"{"env": "plane"}"#, &format!("{{{w}, \"actions\": []}}")),
            "params.env",
        ),
        (
            wrap(
                r#"{"env": "quadrotor3d", "bogus": 1}"#,
                &format!("{{{w}, \"actions\": []}}"),
            ),
            "bogus",
        ),
        (
            wrap(
                r#"{"env": "quadrotor3d"}"#,
                &format!("{{{w}, \"actions\": [[1, 1, 1]]}}"),
            ),
            "input.actions",
        ),
        (
            wrap(
                r#"{"env": "vtol2d"}"#,
                &format!("{{{w}, \"actions\": [[1, 1, 1, 1]]}}"),
            ),
            "input.actions",
        ),
        (
            wrap(r#"{"env": "quadrotor3d"}"#, r#"{"actions": []}"#),
            "input.waypoints",
        ),
        (
            wrap(
                r#"{"env": "quadrotor3d"}"#,
                r#"{"waypoints": [[0,0,0],[0,0,1]], "actions": []}"#,
            ),
            "input.waypoints",
        ),
        (
            wrap(
                r#"{"env": "quadrotor3d"}"#,
                r#"{"waypoints": [[0,0,0],[0,0,1],[0,0,1]], "actions": []}"#,
            ),
            "zero-length",
        ),
        (
            wrap(
                r#"{"env": "quadrotor3d", "r_tol": -1}"#,
                &format!("{{{w}, \"actions\": []}}"),
            ),
            "params.r_tol",
        ),
        (
            wrap(
                r#"{"env": "quadrotor3d", "phase": "medium"}"#,
                &format!("{{{w}, \"actions\": []}}"),
            ),
            "params.phase",
        ),
    ];
    for (text, needle) in cases {
        let e = replay_text(&text);
        assert!(e.contains("case 'r1'") && e.contains(needle), "{needle}: {e}");
    }
}

#[test]
fn the_binary_replays_the_rollout_validation_files_and_emits() {
    let root = env!("CARGO_MANIFEST_DIR");
    let files: Vec<String> = std::fs::read_dir(format!("{root}/validation"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with("rollout_") && n.ends_with(".json"))
        .map(|n| format!("validation/{n}"))
        .collect();
    assert!(files.len() >= 5, "{files:?}");
    let out = Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .arg("replay")
        .args(&files)
        .current_dir(root)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("env_rollout"), "{stdout}");

    let dir = std::env::temp_dir().join(format!("flyonic-env-emit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("in.json");
    rollouts_only(5, 2, RandomOptions::mixed())
        .write_atomic(&input)
        .unwrap();
    let filled = dir.join("out.json");
    let status = Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .args(["replay", "--emit"])
        .arg(&filled)
        .arg(&input)
        .current_dir(root)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let back = CaseFile::read(&filled).unwrap();
    assert!(back.cases.iter().all(|c| c.expected.is_some()));
    let replayed = Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .arg("replay")
        .arg(&filled)
        .output()
        .unwrap();
    assert!(
        replayed.status.success(),
        "{}",
        String::from_utf8_lossy(&replayed.stdout)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
