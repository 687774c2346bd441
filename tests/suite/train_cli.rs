//! `flyonic train` and `flyonic eval` end to end on the toy point-mass config.

use std::path::{Path, PathBuf};
use std::process::Command;

fn flyonic(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .args(args)
        .output()
        .expect("run flyonic")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn config() -> &'static str {
    concat!(env!("CARGO_MANIFEST_DIR"), "/configs/recipes/point_mass.toml")
}

#[test]
fn train_then_eval_with_json_and_trajectories() {
    let d = tmp("train");
    let out = d.join("run");
    let o = flyonic(&[
        "train",
        config(),
        "--out",
        out.to_str().unwrap(),
        "--steps",
        "1600",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "config.toml",
        "checkpoint.safetensors",
        "train.csv",
        "eval.csv",
        "plots/success_rate.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let ckpt = out.join("checkpoint.safetensors");
    let o = flyonic(&[
        "eval",
        ckpt.to_str().unwrap(),
        "--json",
        "--episodes",
        "16",
        "--deterministic",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in [
        "episodes",
        "success_rate",
        "avg_velocity",
        "avg_completion_time",
        "best_completion_time",
        "mean_return",
    ] {
        assert!(v.get(k).is_some(), "missing {k} in {v}");
    }
    assert_eq!(v["episodes"], 16);
    // Two courses: targets at distance 0.5 and 0.7 from the start, one episode each.
    let courses = d.join("courses.json");
    std::fs::write(
        &courses,
        "[[[0,0,0],[0.5,0,0],[1,0,0]], [[0,0,0],[-0.7,0,0],[-1,0,0]]]",
    )
    .unwrap();
    let o = flyonic(&[
        "eval",
        ckpt.to_str().unwrap(),
        "--json",
        "--trajectories",
        courses.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["episodes"], 2);
    // A policy for another env is refused, naming both.
    let e = flyonic(&["eval", ckpt.to_str().unwrap(), "--env", "quadrotor3d"]);
    let e = String::from_utf8_lossy(&e.stderr);
    assert!(e.contains("point_mass") && e.contains("quadrotor3d"), "{e}");
    // A second fresh run into the same directory is refused; --resume to a larger step count works.
    let o = flyonic(&["train", config(), "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--resume"));
    let o = flyonic(&[
        "train",
        config(),
        "--out",
        out.to_str().unwrap(),
        "--steps",
        "1700",
        "--resume",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn bad_inputs_are_clear_errors() {
    let d = tmp("bad");
    let write = |name: &str, text: &str| -> PathBuf {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let err = |args: &[&str]| {
        let o = flyonic(args);
        assert!(!o.status.success());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let p = write("unknown.toml", "[env]\nenv = \"point_mass\"\n[ppo]\ngama = 0.9\n");
    assert!(err(&["train", p.to_str().unwrap()]).contains("unknown field `gama`"));
    let p = write(
        "type.toml",
        "[env]\nenv = \"point_mass\"\n[ppo]\nepochs = \"four\"\n",
    );
    assert!(err(&["train", p.to_str().unwrap()]).contains("epochs"));
    let p = write(
        "range.toml",
        "[env]\nenv = \"point_mass\"\n[ppo]\nclip_range = -0.2\n",
    );
    let e = err(&["train", p.to_str().unwrap()]);
    assert!(e.contains("ppo.clip_range") && e.contains("-0.2"), "{e}");
    let p = write("garbage.safetensors", "not a checkpoint");
    assert!(err(&["eval", p.to_str().unwrap()]).contains("corrupt or truncated"));
    let missing = Path::new("/nonexistent/policy.safetensors");
    assert!(err(&["eval", missing.to_str().unwrap()]).contains("/nonexistent/policy.safetensors"));
    // An episode count beyond the limit is refused before anything is allocated (no capacity
    // overflow panic).
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/results/quadrotor3d_slow_improved/checkpoint.safetensors"
    );
    for k in ["0", "18446744073709551615"] {
        let e = err(&["eval", shipped, "--episodes", k]);
        assert!(
            e.contains("--episodes")
                && e.contains(k)
                && e.contains("1 to 10000000")
                && !e.contains("panicked"),
            "{e}"
        );
    }
}

#[test]
fn a_missing_init_from_checkpoint_names_the_key() {
    let d = tmp("init-from");
    let missing = d.join("no_such.safetensors");
    let o = flyonic(&[
        "train",
        config(),
        "--out",
        d.join("run").to_str().unwrap(),
        "--init-from",
        missing.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("train.init_from (or --init-from)"), "{err}");
    assert!(err.contains("no_such.safetensors"), "{err}");
}

/// `export --format checkpoint` keeps the policy alone: the copy is smaller, evaluates exactly as
/// the training checkpoint does, warm-starts weights with `train.init_load = "weights"`, and is
/// refused by name for a resume and for a warm start with ADAM's moments.
#[test]
fn a_policy_only_checkpoint_evaluates_alike_and_refuses_to_resume() {
    let d = tmp("policy-only");
    let run = d.join("run");
    let train = |cfg: &Path, out: &Path, extra: &[&str]| {
        let mut args = vec![
            "train",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        args.extend_from_slice(extra);
        flyonic(&args)
    };
    let o = train(Path::new(config()), &run, &["--steps", "1600"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let full = run.join("checkpoint.safetensors");
    let slim = d.join("policy.safetensors");
    let (full_s, slim_s) = (full.to_str().unwrap(), slim.to_str().unwrap());
    let o = flyonic(&["export", full_s, "--format", "checkpoint", "--out", slim_s]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let size = |p: &Path| std::fs::metadata(p).unwrap().len();
    assert!(size(&slim) < size(&full), "{} vs {}", size(&slim), size(&full));
    let eval = |p: &str| {
        let o = flyonic(&["eval", p, "--json", "--episodes", "16"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o.stdout
    };
    assert_eq!(eval(full_s), eval(slim_s));

    // Resuming a run whose checkpoint is the copy.
    std::fs::copy(&slim, &full).unwrap();
    let o = train(Path::new(config()), &run, &["--steps", "3200", "--resume"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("policy alone") && e.contains("resuming a run"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");

    // A warm start: ADAM's moments (the default) refused, the weights alone accepted.
    let warm = ["--steps", "800", "--init-from", slim_s];
    let o = train(Path::new(config()), &d.join("warm_adam"), &warm);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("policy alone") && e.contains("init_load"),
        "{e}"
    );
    let cfg = d.join("weights.toml");
    let text = format!("extends = \"{}\"\n[train]\ninit_load = \"weights\"\n", config());
    std::fs::write(&cfg, text).unwrap();
    let o = train(&cfg, &d.join("warm_weights"), &warm);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
