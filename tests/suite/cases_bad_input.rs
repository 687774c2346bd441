//! Bad input to replay: every kind gives a clear error naming the case id and the field (or the
//! file, line and column for JSON syntax), never a panic.

use flyonic::parity::cases::{self, CaseFile, FailureKind, Report};

/// A file of a well-formed first case `cf-01` (its expected values are placeholders: every test
/// below stops at an error before comparing) followed by `case_body`.
fn file_with(case_body: &str) -> String {
    format!(
        r#"{{
  "format": "flyonic-cases",
  "version": 1,
  "source": "test",
  "cases": [
    {{"id": "cf-01", "fn": "crazyflie_model", "input": {{"pwm": [0, 0, 0, 0]}}, "expected": {{"torque_B": [0, 0, 0], "force_B": [0, 0, 0]}}}},
    {case_body}
  ]
}}"#
    )
}

/// Parse and replay; return the error text of the file, or the failures of the cases that could
/// not be read (the test fails if there is neither).
fn error_of(text: &str) -> String {
    let file = match CaseFile::from_json_str(text, "bad.json") {
        Ok(file) => file,
        Err(e) => return e.to_string(),
    };
    let mut report = Report::new();
    cases::replay(&file, "bad.json", &mut report).unwrap();
    let invalid: Vec<String> = report
        .failures
        .iter()
        .filter(|f| matches!(f.kind, FailureKind::Invalid { .. }))
        .map(|f| f.to_string())
        .collect();
    assert!(!invalid.is_empty(), "no error; report:\n{}", report.table(false));
    invalid.join("\n")
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "error message lacks {p:?}:\n{msg}");
    }
}

#[test]
fn malformed_json_names_file_line_and_column() {
    let text = file_with(r#"{"id": "cf-03", "fn": "crazyflie_model", "input": {"pwm": [1, 2, 3, 4]}"#); // missing }
    let msg = error_of(&text);
    assert_mentions(&msg, &["bad.json", "line 8", "column"]);
}

#[test]
fn nan_literal_names_line_column_and_case() {
    let text = file_with(r#"{"id": "cf-03", "fn": "crazyflie_model", "input": {"pwm": [1, NaN, 3, 4]}}"#);
    let msg = error_of(&text);
    assert_mentions(&msg, &["bad.json", "line 7", "column", "case 'cf-03'", "NaN"]);
}

#[test]
fn infinite_number_names_line_column_and_case() {
    let text = file_with(r#"{"id": "cf-03", "fn": "crazyflie_model", "input": {"pwm": [1, 1e999, 3, 4]}}"#);
    let msg = error_of(&text);
    assert_mentions(
        &msg,
        &["bad.json", "number out of range", "line 7", "case 'cf-03'"],
    );
    let text =
        file_with(r#"{"id": "cf-04", "fn": "crazyflie_model", "input": {"pwm": [1, Infinity, 3, 4]}}"#);
    assert_mentions(&error_of(&text), &["line 7", "case 'cf-04'", "Infinity"]);
}

#[test]
fn missing_field_names_case_and_field() {
    let text = file_with(r#"{"id": "cf-03", "fn": "crazyflie_model", "input": {}}"#);
    assert_mentions(
        &error_of(&text),
        &["bad.json", "case 'cf-03'", "input.pwm", "missing"],
    );
    let text = file_with(
        r#"{"id": "rb-1", "fn": "rigid_body_simple", "input": {"torque_B": [0,0,0], "force_B": [0,0,0],
            "x_W": [0,0,0], "v_B": [0,0,0], "R_W": [[1,0,0],[0,1,0],[0,0,1]], "omega_B": [0,0,0], "t": 0}}"#,
    );
    assert_mentions(&error_of(&text), &["case 'rb-1'", "input.dt", "missing"]);
    let text = file_with(r#"{"fn": "crazyflie_model", "input": {"pwm": [1, 2, 3, 4]}}"#);
    assert_mentions(&error_of(&text), &["cases[1].id", "missing"]);
    let text = file_with(r#"{"id": "cf-03", "input": {"pwm": [1, 2, 3, 4]}}"#);
    assert_mentions(&error_of(&text), &["case 'cf-03'", "fn", "missing"]);
}

#[test]
fn wrong_length_names_case_field_and_lengths() {
    let text = file_with(r#"{"id": "cf-03", "fn": "crazyflie_model", "input": {"pwm": [1, 2, 3]}}"#);
    assert_mentions(
        &error_of(&text),
        &["case 'cf-03'", "input.pwm", "expected 4 numbers, got 3"],
    );
    let text = file_with(
        r#"{"id": "wind-1", "fn": "add_wind", "input": {"v_B": [0,0,0], "R_W": [[1,0,0],[0,1],[0,0,1]], "wind_W": [0,0,0]}}"#,
    );
    assert_mentions(
        &error_of(&text),
        &["case 'wind-1'", "input.R_W[1]", "expected 3 numbers, got 2"],
    );
    let text = file_with(
        r#"{"id": "cf-05", "fn": "crazyflie_model", "input": {"pwm": [1, 2, 3, 4]}, "expected": {"torque_B": [0, 0], "force_B": [0, 0, 0]}}"#,
    );
    assert_mentions(
        &error_of(&text),
        &["case 'cf-05'", "expected.torque_B", "expected 3 numbers, got 2"],
    );
    let text = file_with(
        r#"{"id": "cp-1", "fn": "calculate_progress", "input": {"waypoints": [[0,0,0]], "x_W": [1,0,0]}}"#,
    );
    assert_mentions(
        &error_of(&text),
        &["case 'cp-1'", "input.waypoints", "at least 2"],
    );
}

#[test]
fn wrong_type_names_case_and_field() {
    let text = file_with(r#"{"id": "cf-03", "fn": "crazyflie_model", "input": {"pwm": [1, "2", 3, 4]}}"#);
    assert_mentions(
        &error_of(&text),
        &["case 'cf-03'", "input.pwm[1]", "expected a number, got a string"],
    );
    let text = file_with(r#"{"id": "cf-03", "fn": "crazyflie_model", "input": {"pwm": [1, null, 3, 4]}}"#);
    assert_mentions(&error_of(&text), &["case 'cf-03'", "input.pwm[1]", "got null"]);
    let text = file_with(r#"{"id": "cf-03", "fn": "crazyflie_model", "input": {"pwm": 5}}"#);
    assert_mentions(&error_of(&text), &["case 'cf-03'", "input.pwm", "got a number"]);
    let text = file_with(
        r#"{"id": "cp-2", "fn": "calculate_progress", "input": {"waypoints": [[0,0,0],[1,0,0]], "x_W": [0,0,0]}, "expected": {"segment": 1.5, "projected": [0,0,0], "progress": 0}}"#,
    );
    assert_mentions(&error_of(&text), &["case 'cp-2'", "expected.segment", "integer"]);
    let text = file_with(r#"{"id": "cf-03", "fn": "crazyflie_model", "input": [1, 2, 3, 4]}"#);
    assert_mentions(&error_of(&text), &["case 'cf-03'", "input", "JSON object"]);
}

#[test]
fn unknown_function_is_a_failure_naming_case_and_fn() {
    let text = r#"{"format": "flyonic-cases", "version": 1, "cases": [
        {"id": "x-1", "fn": "crazyflie_modle", "input": {"pwm": [1, 2, 3, 4]}}]}"#;
    let file = CaseFile::from_json_str(text, "bad.json").unwrap();
    let mut report = Report::new();
    cases::replay(&file, "bad.json", &mut report).unwrap();
    assert!(
        !report.passed(true),
        "an unknown function fails even with skip_unsupported"
    );
    assert_eq!(report.failures.len(), 1);
    assert_eq!(report.failures[0].kind, FailureKind::UnknownFunction);
    let table = report.table(true);
    assert_mentions(
        &table,
        &[
            "bad.json",
            "case 'x-1'",
            "fn: unknown function 'crazyflie_modle'",
            "crazyflie_model",
        ],
    );
    // --emit refuses it with an error naming the case and the field.
    let msg = cases::emit(&file_without_expected(&file), Default::default())
        .unwrap_err()
        .to_string();
    assert_mentions(&msg, &["case 'x-1'", "fn", "unknown function"]);
}

fn file_without_expected(file: &CaseFile) -> CaseFile {
    let mut f = file.clone();
    f.cases.iter_mut().for_each(|c| c.expected = None);
    f
}

#[test]
fn unknown_param_or_input_key_names_case_and_key() {
    let text = file_with(
        r#"{"id": "rb-2", "fn": "rigid_body_simple", "params": {"gravty": [0, 0, 0]}, "input": {"torque_B": [0,0,0]}}"#,
    );
    assert_mentions(
        &error_of(&text),
        &["case 'rb-2'", "params.gravty", "unknown key", "gravity"],
    );
    let text = file_with(
        r#"{"id": "cf-06", "fn": "crazyflie_model", "params": {"coefficients": "fixed"}, "input": {"pwm": [1,2,3,4]}}"#,
    );
    assert_mentions(
        &error_of(&text),
        &[
            "case 'cf-06'",
            "params.coefficients",
            "\"corrected\"",
            "\"uncorrected\"",
        ],
    );
    let text =
        file_with(r#"{"id": "cf-07", "fn": "crazyflie_model", "input": {"pwm": [1,2,3,4], "R_W": 1}}"#);
    assert_mentions(&error_of(&text), &["case 'cf-07'", "input.R_W", "unknown key"]);
    let text = file_with(
        r#"{"id": "cf-08", "fn": "crazyflie_model", "input": {"pwm": [1,2,3,4]}, "expected": {"thrust": [0, 0, 0]}}"#,
    );
    assert_mentions(
        &error_of(&text),
        &["case 'cf-08'", "expected.thrust", "not an output"],
    );
}

#[test]
fn bad_file_structure_is_named() {
    let msg = error_of(r#"{"format": "flyonic-cases", "version": 2, "cases": []}"#);
    assert_mentions(&msg, &["bad.json", "version"]);
    let msg = error_of(r#"{"format": "other", "version": 1, "cases": []}"#);
    assert_mentions(&msg, &["bad.json", "format"]);
    let dup = file_with(r#"{"id": "cf-01", "fn": "crazyflie_model", "input": {"pwm": [1,2,3,4]}}"#);
    assert_mentions(&error_of(&dup), &["case 'cf-01'", "unique"]);
    let tol = file_with(
        r#"{"id": "cf-09", "fn": "crazyflie_model", "input": {"pwm": [1,2,3,4]}, "tolerance": {"rtol": -1}}"#,
    );
    assert_mentions(&error_of(&tol), &["case 'cf-09'", "tolerance.rtol", ">= 0"]);
}

#[test]
fn cli_reports_bad_input_without_panicking() {
    let dir = std::env::temp_dir().join(format!("flyonic-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("nan.json");
    std::fs::write(
        &path,
        file_with(r#"{"id": "cf-03", "fn": "crazyflie_model", "input": {"pwm": [1, NaN, 3, 4]}}"#),
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .args(["replay", path.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_mentions(&stderr, &["error:", "nan.json", "line 7", "case 'cf-03'"]);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let missing = dir.join("does-not-exist.json");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .args(["replay", missing.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_mentions(&String::from_utf8_lossy(&out.stderr), &["does-not-exist.json"]);
    std::fs::remove_dir_all(&dir).unwrap();
}
