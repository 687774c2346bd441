//! Every integration test of the crate in one binary (one link instead of one per file); each
//! file of this folder is a module named after its subject. The allocation checks are the
//! other binary, `no_alloc`, since they need their own global allocator and no test harness.
//!
//! Run one subject with a filter: `cargo test --test suite env_api::`.

mod architecture;
mod bad_input_config;
mod cases_bad_input;
mod cases_julia_harness;
mod cases_non_finite;
mod cases_roundtrip;
mod configs_parse;
mod course_sets;
mod curriculum;
mod env_api;
mod env_bench;
mod env_dynamics;
mod env_fly_cli;
mod env_rollout_cases;
mod env_vec;
mod eval_robustness;
mod export_c;
mod export_forged;
mod export_onnx;
mod integrators;
mod no_spec_citations;
mod number_format;
mod output_paths;
mod paper_reproduction;
mod params_toml;
mod parity_docs;
mod physics_spec_values;
mod pid_controller;
mod plan;
mod plots;
mod ppo_transcription;
mod quick_default;
mod reference_starts;
mod replay_validation;
mod results_reproduce;
mod resume_flight;
mod rotation_coefficients;
mod run_dir_safety;
mod train_cli;
mod viewer;

/// `flyonic ARGS…` run from the crate root: exit code, stdout and stderr.
pub fn run_flyonic(args: &[&str]) -> (Option<i32>, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run the flyonic binary");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The leaves of a TOML value by dotted path (`env.phase`, `policy.hidden`); arrays are leaves.
pub fn toml_leaves(v: &toml::Value) -> std::collections::BTreeMap<String, toml::Value> {
    fn walk(prefix: &str, v: &toml::Value, out: &mut std::collections::BTreeMap<String, toml::Value>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, v, out);
                }
            }
            _ => {
                out.insert(prefix.to_string(), v.clone());
            }
        }
    }
    let mut out = std::collections::BTreeMap::new();
    walk("", v, &mut out);
    out
}
