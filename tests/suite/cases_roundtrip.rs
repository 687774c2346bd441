//! An input-only file of random cases of every function round-trips: write → read is exact,
//! `--emit` fills in `expected` without touching any input, and replaying the result passes.
//! Also drives the `flyonic` binary once for `replay validation/*.json` and for `--emit`.

use flyonic::parity::cases::{self, CaseFile, EmitOptions, Function, Report};
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flyonic-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn random_file_round_trips_through_emit_and_replay() {
    let inputs = cases::random_cases(15, 42);
    // random_cases draws the single-call functions; env_rollout and crazyflie_pid_rollout cases
    // come with include_rollouts.
    let n_fns = Function::ALL
        .iter()
        .filter(|f| f.is_supported() && !matches!(f, Function::EnvRollout | Function::CrazyfliePidRollout))
        .count();
    assert_eq!(inputs.cases.len(), 15 * n_fns);
    assert!(inputs.cases.iter().all(|c| c.expected.is_none()));

    // Text round trip: every f64 comes back bit for bit (shortest round-trip printing).
    let text = inputs.to_json_string();
    let back = CaseFile::from_json_str(&text, "random.json").unwrap();
    assert_eq!(back, inputs);
    assert_eq!(back.to_json_string(), text);

    // Emit through a file (atomic write) and read it back.
    let dir = temp_dir("roundtrip");
    let path = dir.join("filled.json");
    let filled = cases::emit(&back, EmitOptions::default()).unwrap();
    filled.write_atomic(&path).unwrap();
    let filled_back = CaseFile::read(&path).unwrap();
    assert_eq!(filled_back, filled);
    assert_eq!(
        filled_back.extra["input_source"],
        serde_json::json!(inputs.source.clone().unwrap())
    );
    assert!(filled_back.source.as_deref().unwrap().starts_with("flyonic-rs"));
    for (a, b) in inputs.cases.iter().zip(&filled_back.cases) {
        assert_eq!(
            (&a.id, &a.fn_name, &a.params, &a.input),
            (&b.id, &b.fn_name, &b.params, &b.input)
        );
        assert!(b.expected.is_some(), "case '{}' not filled", b.id);
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "no temporary file left: {leftovers:?}");

    let mut report = Report::new();
    cases::replay(&filled_back, "filled.json", &mut report).unwrap();
    assert!(report.passed(false), "\n{}", report.table(false));
    assert_eq!(report.cases(), inputs.cases.len());
    // Same implementation on both sides: the errors are exactly zero.
    assert!(
        report.rows.iter().all(|r| r.max_abs == 0.0),
        "\n{}",
        report.table(false)
    );

    // --emit never overwrites expected values.
    let msg = cases::emit(&filled_back, EmitOptions::default())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("never overwrites"), "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// validation/inputs/random.json is the input-only file for the Julia recorder (julia/record.jl);
/// it must be what the generator draws, and it must round-trip through emit and replay.
#[test]
fn committed_random_inputs_match_the_generator_and_round_trip() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("validation/inputs/random.json");
    let file = CaseFile::read(&path).unwrap();
    assert!(
        file == cases::random_cases(20, 1),
        "validation/inputs/random.json is stale; regenerate it with `flyonic parity --write-inputs \
         validation/inputs/random.json --cases 20 --seed 1 --gravity mixed --coefficients mixed --upstream-sets`"
    );
    let mut fns: Vec<&str> = file.cases.iter().map(|c| c.fn_name.as_str()).collect();
    fns.dedup();
    let supported: Vec<&str> = Function::ALL
        .iter()
        .filter(|f| f.is_supported() && !matches!(f, Function::EnvRollout | Function::CrazyfliePidRollout))
        .map(|f| f.name())
        .collect();
    assert_eq!(fns, supported, "random cases of every function");
    let filled = cases::emit(&file, EmitOptions::default()).unwrap();
    let mut report = Report::new();
    cases::replay(&filled, "random.json", &mut report).unwrap();
    assert!(report.passed(false), "\n{}", report.table(false));
}

#[test]
fn env_rollout_cases_are_unsupported_until_implemented() {
    if Function::EnvRollout.is_supported() {
        return;
    }
    let text = r#"{"format": "flyonic-cases", "version": 1, "source": "test", "cases": [
        {"id": "r1", "fn": "env_rollout", "params": {"env": "quadrotor3d"},
         "input": {"waypoints": [[0,0,0],[1,1,1],[2,2,2]], "actions": [[0,0,0,0]]}}]}"#;
    let file = CaseFile::from_json_str(text, "rollout.json").unwrap();
    let mut report = Report::new();
    cases::replay(&file, "rollout.json", &mut report).unwrap();
    assert!(!report.passed(false));
    assert!(report.passed(true));
    assert!(report
        .table(false)
        .contains("UNSUPPORTED rollout.json: case 'r1' (env_rollout)"));
    assert!(cases::emit(&file, EmitOptions::default()).is_err());
    let kept = cases::emit(
        &file,
        EmitOptions {
            skip_unsupported: true,
        },
    )
    .unwrap();
    assert!(kept.cases[0].expected.is_none());
}

use crate::run_flyonic as flyonic;

#[test]
fn cli_replays_validation_directory() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("validation");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| p.display().to_string())
        .collect();
    files.sort();
    let mut args = vec!["replay"];
    args.extend(files.iter().map(String::as_str));
    let (code, stdout, stderr) = flyonic(&args);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.contains("max abs err") && stdout.contains("ok:"),
        "{stdout}"
    );
    assert!(stdout.contains("rigid_body_simple"), "{stdout}");
}

#[test]
fn cli_emit_then_replay() {
    let dir = temp_dir("cli-emit");
    let inputs = dir.join("inputs.json");
    let filled = dir.join("filled.json");
    let (i, f) = (inputs.to_str().unwrap(), filled.to_str().unwrap());
    let mixed = ["--gravity", "mixed", "--coefficients", "mixed", "--upstream-sets"];
    let mut args = vec!["parity", "--write-inputs", i, "--cases", "5", "--seed", "9"];
    args.extend(mixed);
    let (code, stdout, stderr) = flyonic(&args);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        CaseFile::read(&inputs).unwrap() == cases::random_cases(5, 9),
        "not random_cases(5, 9)"
    );

    // Replaying an input-only file fails: nothing to compare.
    let (code, stdout, _) = flyonic(&["replay", i]);
    assert_eq!(code, Some(1));
    assert!(stdout.contains("expected: missing"), "{stdout}");

    let (code, stdout, stderr) = flyonic(&["replay", "--emit", f, i]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    let (code, stdout, stderr) = flyonic(&["replay", f]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(stdout.contains("ok: 35 of 35 cases passed"), "{stdout}");

    // A tampered value makes replay exit 1 and name the case and field.
    let mut file = CaseFile::read(&filled).unwrap();
    let case = file.cases.iter_mut().find(|c| c.fn_name == "add_wind").unwrap();
    let id = case.id.clone();
    let v = case.expected.as_mut().unwrap().get_mut("v_B").unwrap();
    v[1] = serde_json::json!(v[1].as_f64().unwrap() + 1e-6);
    file.write_atomic(&filled).unwrap();
    let (code, stdout, _) = flyonic(&["replay", f]);
    assert_eq!(code, Some(1));
    assert!(
        stdout.contains(&format!("case '{id}' (add_wind): v_B[1]: got")),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn cli_parity_without_julia_explains_what_to_do() {
    if cfg!(feature = "julia") {
        return;
    }
    let (code, _, stderr) = flyonic(&["parity", "--flyonic", "."]);
    assert_eq!(code, Some(1));
    assert!(
        stderr.contains("--features julia") && stderr.contains("record.jl"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// A replay that compared nothing fails: an empty report (every case of `flyonic parity` dropped
/// as not comparable with the checkout) and one of unsupported cases only, even when skipped.
#[test]
fn a_report_that_compared_nothing_fails() {
    let empty = Report::new();
    assert!(!empty.passed(false) && !empty.passed(true));
    assert!(
        empty.table(false).contains("FAILED: no case was compared"),
        "{}",
        empty.table(false)
    );
    let mut only = Report::new();
    only.record(
        "f.json",
        "r1",
        cases::CaseOutcome::unsupported(Function::EnvRollout),
    );
    assert!(!only.passed(true));
    assert!(
        only.table(true).contains("FAILED: no case was compared"),
        "{}",
        only.table(true)
    );
}
