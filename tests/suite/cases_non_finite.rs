//! Non-finite values in case files (docs/cases.md, "Non-finite values") and bad cases that fail
//! alone: `"NaN"`, `"inf"`, `"-inf"` in `expected`, `"expected": null` as an input-only case, a
//! `null` inside `expected` as a failure of that case, and a replay that goes on after a bad case.

use flyonic::parity::cases::{self, CaseFile, FailureKind, Report, Tolerance};

fn replay(text: &str) -> Report {
    let file = CaseFile::from_json_str(text, "t.json").unwrap();
    let mut report = Report::new();
    cases::replay(&file, "t.json", &mut report).unwrap();
    report
}

/// `add_wind` with R_W = I and wind_W = 0 returns v_B unchanged (v_B + R_Wᵀ·0 = v_B), so the
/// expected value of the good cases below is their input.
const IDENTITY: &str = "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]";

#[test]
fn one_bad_case_fails_alone_and_the_replay_goes_on() {
    let text = format!(
        r#"{{"format": "flyonic-cases", "version": 1, "cases": [
        {{"id": "bad-length", "fn": "crazyflie_model", "input": {{"pwm": [1, 2, 3]}},
          "expected": {{"torque_B": [0, 0, 0], "force_B": [0, 0, 0]}}}},
        {{"id": "null-inside", "fn": "add_wind", "input": {{"v_B": [1, 2, 3], "R_W": {IDENTITY}, "wind_W": [0, 0, 0]}},
          "expected": {{"v_B": [1, null, 3]}}}},
        {{"id": "null-expected", "fn": "add_wind", "input": {{"v_B": [1, 2, 3], "R_W": {IDENTITY}, "wind_W": [0, 0, 0]}},
          "expected": null}},
        {{"id": "string-input", "fn": "add_wind", "input": {{"v_B": [1, "NaN", 3], "R_W": {IDENTITY}, "wind_W": [0, 0, 0]}},
          "expected": {{"v_B": [1, 2, 3]}}}},
        {{"id": "good", "fn": "add_wind", "input": {{"v_B": [1, 2, 3], "R_W": {IDENTITY}, "wind_W": [0, 0, 0]}},
          "expected": {{"v_B": [1, 2, 3]}}}}
        ]}}"#
    );
    let report = replay(&text);
    assert_eq!(report.cases(), 5);
    assert_eq!(report.failed(), 4, "{}", report.table(false));
    let by_id = |id: &str| report.failures.iter().find(|f| f.case_id == id);
    assert!(by_id("good").is_none(), "{}", report.table(false));
    for (id, field) in [
        ("bad-length", "input.pwm"),
        ("null-inside", "expected.v_B[1]"),
        ("string-input", "input.v_B[1]"),
    ] {
        let f = by_id(id).unwrap_or_else(|| panic!("{id} did not fail"));
        assert!(
            matches!(f.kind, FailureKind::Invalid { .. }),
            "{id}: {:?}",
            f.kind
        );
        let text = f.to_string();
        assert!(
            text.contains(&format!("case '{id}'")) && text.contains(field),
            "{text}"
        );
    }
    assert!(by_id("null-inside").unwrap().to_string().contains("null"));
    // `"expected": null` is an input-only case, exactly as if the key were absent.
    assert_eq!(by_id("null-expected").unwrap().kind, FailureKind::NoExpected);
    let table = report.table(false);
    assert!(table.contains("FAILED: 4 of 5"), "{table}");
}

#[test]
fn expected_null_reads_as_absent_and_is_written_without_it() {
    let text = format!(
        r#"{{"format": "flyonic-cases", "version": 1, "cases": [
        {{"id": "w", "fn": "add_wind", "input": {{"v_B": [1, 2, 3], "R_W": {IDENTITY}, "wind_W": [0, 0, 0]}}, "expected": null}}]}}"#
    );
    let file = CaseFile::from_json_str(&text, "t.json").unwrap();
    assert_eq!(file.cases[0].expected, None);
    assert!(!file.to_json_string().contains("expected"));
    // --emit fills it in like any input-only case.
    let filled = cases::emit(&file, Default::default()).unwrap();
    assert_eq!(
        filled.cases[0].expected.as_ref().unwrap()["v_B"],
        serde_json::json!([1.0, 2.0, 3.0])
    );
}

#[test]
fn non_finite_outputs_are_written_as_strings_and_read_back() {
    // v_B + R_Wᵀ·wind_W with R_W = I: 1e308 + 1e308 = 2e308 overflows to +∞, −1e308 − 1e308 to −∞,
    // 0 + 0 = 0.
    let text = format!(
        r#"{{"format": "flyonic-cases", "version": 1, "cases": [
        {{"id": "overflow", "fn": "add_wind",
          "input": {{"v_B": [1e308, -1e308, 0], "R_W": {IDENTITY}, "wind_W": [1e308, -1e308, 0]}}}}]}}"#
    );
    let file = CaseFile::from_json_str(&text, "t.json").unwrap();
    let filled = cases::emit(&file, Default::default()).unwrap();
    let json = filled.to_json_string();
    let back: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        back["cases"][0]["expected"]["v_B"],
        serde_json::json!(["inf", "-inf", 0.0]),
        "{json}"
    );
    // The written file reads back and replays: an expected ∞ matches the same ∞.
    let report = replay(&json);
    assert!(report.passed(false), "{}", report.table(false));
}

#[test]
fn a_non_finite_expected_value_matches_only_the_same_value() {
    let t = Tolerance {
        rtol: 1e-12,
        atol: 1e-15,
    };
    assert!(t.accepts(f64::NAN, f64::NAN));
    assert!(t.accepts(-f64::NAN, f64::NAN), "any NaN");
    assert!(t.accepts(f64::INFINITY, f64::INFINITY));
    assert!(t.accepts(f64::NEG_INFINITY, f64::NEG_INFINITY));
    assert!(!t.accepts(f64::NEG_INFINITY, f64::INFINITY));
    assert!(!t.accepts(f64::MAX, f64::INFINITY));
    assert!(!t.accepts(1.0, f64::NAN));
    assert!(!t.accepts(f64::INFINITY, f64::MAX));
    assert!(!t.accepts(f64::NAN, 1.0));

    // In a file: the strings, exactly spelled; a finite result against "NaN" is a mismatch.
    let case = |id: &str, want: &str| {
        format!(
            r#"{{"id": "{id}", "fn": "add_wind", "input": {{"v_B": [1, 2, 3], "R_W": {IDENTITY}, "wind_W": [0, 0, 0]}},
              "expected": {{"v_B": [1, 2, {want}]}}}}"#
        )
    };
    let text = format!(
        r#"{{"format": "flyonic-cases", "version": 1, "cases": [{}, {}, {}]}}"#,
        case("want-nan", "\"NaN\""),
        case("want-Infinity", "\"Infinity\""),
        case("want-3", "3")
    );
    let report = replay(&text);
    assert_eq!(report.failed(), 2, "{}", report.table(false));
    let kind = |id: &str| &report.failures.iter().find(|f| f.case_id == id).unwrap().kind;
    assert!(
        matches!(kind("want-nan"), FailureKind::Mismatch { field, .. } if field == "v_B[2]"),
        "{:?}",
        kind("want-nan")
    );
    assert!(
        matches!(kind("want-Infinity"), FailureKind::Invalid { message } if message.contains("\"inf\"")),
        "{:?}",
        kind("want-Infinity")
    );
}
