//! Every shipped training config in `configs/` parses and validates (unknown keys, wrong types and
//! out-of-range values would be errors).

use flyonic::config::TrainConfig;
use std::path::Path;

#[test]
fn every_shipped_config_parses_and_validates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let cfg = TrainConfig::from_toml_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        cfg.validate()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        n += 1;
    }
    assert!(n >= 8, "expected the shipped configs, found {n}");
}

/// The configs of the documented ablations (results/min_time_ablations/*/config.toml) parse and
/// validate too, so the commands in its README run as written.
#[test]
fn every_ablation_config_parses_and_validates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/min_time_ablations");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path().join("config.toml");
        if !path.exists() {
            continue;
        }
        let cfg = TrainConfig::from_toml_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        cfg.validate()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        n += 1;
    }
    assert_eq!(
        n, 30,
        "the thirty ablations of results/min_time_ablations/README.md"
    );
}
