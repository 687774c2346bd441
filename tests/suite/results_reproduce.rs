//! The shipped `results/` stay true: every final checkpoint, evaluated as its
//! `eval_final_deterministic.json` was, gives the recorded metrics. This is a regression check of
//! documented numbers (they were written by earlier builds of this code), not a correctness test,
//! and it holds bit for bit only on a CPU like the one that recorded them (the policy's f32
//! products pick AVX2/FMA kernels at run time), so it is not part of `cargo test`:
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

fn runs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|d| d.join("eval_final_deterministic.json").exists())
        .collect();
    dirs.sort();
    dirs
}

#[test]
#[ignore = "compares with files recorded on the project machine; run by hand with --ignored"]
fn every_final_checkpoint_gives_its_recorded_metrics() {
    let dirs = runs();
    assert!(dirs.len() >= 4, "{dirs:?}");
    for d in dirs {
        let want: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("eval_final_deterministic.json")).unwrap())
                .unwrap();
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
