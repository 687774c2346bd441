//! The shipped `results/` stay true: every final checkpoint that results/index.toml names for a
//! check, evaluated as its `eval_final_deterministic.json` was, gives the recorded metrics; the
//! tables generated from the index are the checked-in ones. This is a regression check of
//! documented numbers (they were written by earlier builds of this code), not a correctness test,
//! and it holds bit for bit only on a CPU like the one that recorded them (the policy's f32
//! products pick AVX2/FMA kernels at run time), so those re-evaluations are not part of `cargo test`:
//! `cargo test --release --test suite results_reproduce -- --ignored`.
//!
//! The recorded files come from builds whose rotation update used the original's quotient form
//! of Rodrigues' coefficients. With the default series the success rates, velocities and times are
//! the same and the mean return may move after the tenth digit; with
//! `rotation_coefficients = "quotient"` the output is the recorded file byte for byte.

use std::path::{Path, PathBuf};
use std::process::Command;

fn eval(checkpoint: &Path, extra: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .arg("eval")
        .arg(checkpoint)
        .args(["--deterministic", "--json"])
        .args(extra)
        .output()
        .expect("run flyonic");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// The `[[result]]` entries of results/index.toml.
fn index() -> Vec<toml::Value> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/index.toml");
    let index: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    index["result"].as_array().unwrap().clone()
}

/// The run directories and evaluation files results/index.toml names for re-evaluation (`check`).
fn runs() -> Vec<(PathBuf, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    index()
        .iter()
        .filter_map(|e| {
            let check = e.get("check")?.as_str()?.to_string();
            Some((root.join(e["dir"].as_str().unwrap()), check))
        })
        .collect()
}

/// The generated tables of README.md and results/README.md are those of results/index.toml, and
/// each entry's metrics are those recorded in the file it names (`flyonic results` checks both).
#[test]
fn the_results_tables_and_metrics_agree_with_the_index() {
    let (code, _, err) = crate::run_flyonic(&["results"]);
    assert_eq!(code, Some(0), "{err}");
}

/// The top-level `--help` quotes the office lap of the index's `office` entry.
#[test]
fn the_help_quotes_the_office_lap_of_the_index() {
    let office = index()
        .into_iter()
        .find(|e| e["name"].as_str() == Some("office"))
        .unwrap();
    let lap = format!("{:.3} s", office["time"].as_float().unwrap());
    let (code, out, err) = crate::run_flyonic(&["--help"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains(&format!("office track in {lap}")), "{lap}: {out}");
}

#[test]
#[ignore = "compares with files recorded on the project machine; run by hand with --ignored"]
fn every_final_checkpoint_gives_its_recorded_metrics() {
    let runs = runs();
    assert!(runs.len() >= 4, "{runs:?}");
    for (d, check) in runs {
        let want: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join(check)).unwrap()).unwrap();
        let got: serde_json::Value =
            serde_json::from_str(&eval(&d.join("checkpoint.safetensors"), &[])).unwrap();
        for key in [
            "episodes",
            "success_rate",
            "avg_velocity",
            "avg_completion_time",
            "best_completion_time",
        ] {
            assert_eq!(got[key], want[key], "{}: {key}", d.display());
        }
        let (g, w) = (
            got["mean_return"].as_f64().unwrap(),
            want["mean_return"].as_f64().unwrap(),
        );
        assert!(
            (g - w).abs() <= 1e-9 * w.abs(),
            "{}: mean_return {g} vs {w}",
            d.display()
        );
    }
}

#[test]
#[ignore = "compares with files recorded on the project machine; run by hand with --ignored"]
fn quotient_coefficients_repeat_a_recorded_evaluation_byte_for_byte() {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/quadrotor3d_slow_improved");
    // The run's [env] table (its config.toml) plus the key.
    let config: toml::Table = std::fs::read_to_string(d.join("config.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let mut table = config["env"].as_table().unwrap().clone();
    table.insert("rotation_coefficients".into(), "quotient".into());
    let env = std::env::temp_dir().join(format!("flyonic-results-{}.toml", std::process::id()));
    std::fs::write(&env, toml::to_string(&table).unwrap()).unwrap();
    let got = eval(
        &d.join("checkpoint.safetensors"),
        &["--env", env.to_str().unwrap()],
    );
    let want = std::fs::read_to_string(d.join("eval_final_deterministic.json")).unwrap();
    // The recorded file predates the optimality gap and the end-reason counts; every other key
    // must print the same bytes.
    let mut got: serde_json::Value = serde_json::from_str(&got).unwrap();
    got.as_object_mut().unwrap().remove("optimality_gap");
    got.as_object_mut().unwrap().remove("end_reasons");
    assert_eq!(got.to_string(), want.trim());
    let _ = std::fs::remove_file(env);
}

/// `flyonic reproduce NAME` trains the entry's recipe and prints its evaluation beside the shipped
/// row; a name that is not in the index, or an entry without a recipe, is refused by name.
#[test]
fn reproduce_trains_the_recipe_and_prints_the_shipped_row() {
    let out = std::env::temp_dir().join(format!("flyonic-reproduce-{}", std::process::id()));
    let (code, stdout, err) = crate::run_flyonic(&[
        "reproduce",
        "point_mass",
        "--steps",
        "640",
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(stdout.contains("success rate"), "{stdout}");
    assert!(
        stdout.contains("shipped (results/index.toml, point_mass: results/point_mass/eval_final_deterministic.json): success 100.0 %"),
        "{stdout}"
    );
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(
        config.contains("seed = 3") && config.contains("total_steps = 640"),
        "{config}"
    );
    std::fs::remove_dir_all(&out).unwrap();
    let (code, _, err) = crate::run_flyonic(&["reproduce", "no_such_result"]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("no_such_result") && err.contains("point_mass"),
        "{err}"
    );
    let (code, _, err) = crate::run_flyonic(&["reproduce", "pid_office"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("no recipe"), "{err}");
}
