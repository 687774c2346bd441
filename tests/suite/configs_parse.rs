//! The shipped training configs in `configs/`: every one parses and validates (unknown keys, wrong
//! types and out-of-range values would be errors), the recipes train from scratch, each experiment
//! is its recipe with the keys it sets changed and nothing else, and `configs/README.md` names
//! every file.

use flyonic::config::TrainConfig;
use std::path::{Path, PathBuf};

fn configs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("configs")
}

/// The `.toml` files of `configs/<folder>`, sorted.
fn configs(folder: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(configs_dir().join(folder))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml"))
        .collect();
    out.sort();
    out
}

fn load(path: &Path) -> TrainConfig {
    let cfg = TrainConfig::from_toml_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    cfg.validate()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    cfg
}

fn leaves(cfg: &TrainConfig) -> std::collections::BTreeMap<String, toml::Value> {
    crate::toml_leaves(&toml::Value::try_from(cfg).unwrap())
}

#[test]
fn every_shipped_config_parses_and_validates() {
    for (folder, at_least) in [("paper", 9), ("recipes", 7), ("experiments", 1)] {
        let files = configs(folder);
        assert!(
            files.len() >= at_least,
            "configs/{folder}: expected at least {at_least} configs, found {files:?}"
        );
        for path in files {
            load(&path);
        }
    }
    // Every config is in one of the three folders.
    assert_eq!(configs(""), Vec::<PathBuf>::new(), "configs/*.toml");
}

/// A recipe trains from scratch in one run: no `train.init_from`, and no value names a path in
/// `results/` or `runs/`.
#[test]
fn recipes_start_from_scratch() {
    for path in configs("recipes") {
        let cfg = load(&path);
        assert_eq!(cfg.train.init_from, None, "{}", path.display());
        for (key, value) in leaves(&cfg) {
            let text = value.to_string();
            assert!(
                !text.contains("results/") && !text.contains("runs/"),
                "{}: {key} = {text} points into results/ or runs/",
                path.display()
            );
        }
    }
}

/// `path` is `extends = "…"` (a file in `base_dir`) plus the keys it changes: its resolved config
/// differs from the base's exactly under those keys, and each of them changes the value.
fn assert_differs_only_in_the_keys_it_sets(path: &Path, base_dir: &Path) {
    let name = path.display();
    let mut written: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    let base = match written.remove("extends") {
        Some(toml::Value::String(s)) => path.parent().unwrap().join(s),
        other => panic!("{name}: extends = {other:?}, expected the path of a config"),
    };
    assert_eq!(
        base.canonicalize().unwrap().parent(),
        Some(base_dir.canonicalize().unwrap().as_path()),
        "{name}: extends {} is not in {}",
        base.display(),
        base_dir.display()
    );
    let set: Vec<String> = crate::toml_leaves(&toml::Value::Table(written))
        .into_keys()
        .collect();
    assert!(!set.is_empty(), "{name} changes nothing");
    let (recipe, experiment) = (leaves(&load(&base)), leaves(&load(path)));
    let keys: std::collections::BTreeSet<&String> = recipe.keys().chain(experiment.keys()).collect();
    for k in keys {
        if recipe.get(k) != experiment.get(k) {
            assert!(
                set.iter().any(|w| k == w || k.starts_with(&format!("{w}."))),
                "{name}: `{k}` differs from {} but the file does not set it",
                base.display()
            );
        }
    }
    for w in &set {
        assert_ne!(
            recipe.get(w),
            experiment.get(w),
            "{name}: `{w}` is set to the base's own value"
        );
    }
}

/// An experiment is `extends = "../recipes/NAME.toml"` plus the keys it changes.
#[test]
fn experiments_differ_from_their_recipe_only_in_the_keys_they_set() {
    for path in configs("experiments") {
        assert_differs_only_in_the_keys_it_sets(&path, &configs_dir().join("recipes"));
    }
}

/// A variant of the faithful 3D slow phase (configs/paper/variants/, issue of the open questions)
/// is `extends = "../quadrotor3d_slow.toml"` plus its one key or its stated combination.
#[test]
fn paper_variants_differ_from_the_faithful_config_only_in_their_keys() {
    let variants = configs("paper/variants");
    assert!(variants.len() >= 5, "{variants:?}");
    for path in variants {
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.contains(r#"extends = "../quadrotor3d_slow.toml""#),
            "{}",
            path.display()
        );
        assert_differs_only_in_the_keys_it_sets(&path, &configs_dir().join("paper"));
    }
}

/// configs/README.md names every config file (its table says which file makes what).
#[test]
fn the_configs_readme_names_every_config() {
    let readme = std::fs::read_to_string(configs_dir().join("README.md")).unwrap();
    for folder in ["paper", "paper/variants", "recipes", "experiments"] {
        for path in configs(folder) {
            let rel = format!("{folder}/{}", path.file_name().unwrap().to_str().unwrap());
            assert!(readme.contains(&rel), "configs/README.md does not name {rel}");
        }
    }
}

/// Every recipe and experiment starts training: the phases' environments can take over from one
/// another (or restart), which only a run checks (`flyonic train … --steps 2`).
#[test]
fn every_recipe_and_experiment_starts_training() {
    let dir = std::env::temp_dir().join(format!("flyonic-configs-start-{}", std::process::id()));
    for path in configs("recipes").into_iter().chain(configs("experiments")) {
        let out = dir.join(path.file_stem().unwrap());
        let (code, _, err) = crate::run_flyonic(&[
            "train",
            path.to_str().unwrap(),
            "--steps",
            "2",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, Some(0), "{}: {err}", path.display());
    }
    std::fs::remove_dir_all(dir).unwrap();
}
