//! The quick default (`flyonic train` without a CONFIG, configs/recipes/quickstart.toml) still learns to fly:
//! a short run at a loose threshold. How fast it flies is the benchmark's business (`flyonic bench
//! time-to-fly`, docs/performance.md), not a timed test's.

use flyonic::config::TrainConfig;
use flyonic::env::choice::EnvChoice;
use flyonic::env::controller::HoverController;
use flyonic::train::{train, Silent, TrainOptions};

#[test]
fn the_action_range_is_centred_on_the_hover_command() {
    let b = TrainConfig::builtin();
    let EnvChoice::Flight(env) = EnvChoice::parse(&b.env).unwrap() else {
        panic!("the quick default flies the 3D quadrotor");
    };
    let hover = HoverController::for_config(&env).unwrap().action().to_vec();
    for (i, h) in hover.iter().enumerate() {
        let mid = (b.policy.action_low[i] + b.policy.action_high[i]) / 2.0;
        assert!((mid - h).abs() < 1e-12, "motor {i}: middle {mid}, hover {h}");
    }
}

#[test]
fn the_quick_default_flies_after_a_short_run() {
    // 50 k vector steps = 3.2 M transitions, ~15 CPU-seconds: seeds 11–15 of the recipe fly 20–48 %
    // of the test courses there (docs/training.md, "The quick default"); 0 % before it learnt.
    let mut cfg = TrainConfig::builtin();
    cfg.train.total_steps = 50_000;
    cfg.train.checkpoint_every = 50_000;
    cfg.eval.every = 50_000;
    let out = std::env::temp_dir().join(format!("flyonic-quick-default-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = TrainOptions {
        out_dir: out.clone(),
        ..Default::default()
    };
    let summary = train(&cfg, &opts, &mut Silent).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    let (step, m) = summary.last_eval.expect("an evaluation at the end");
    assert_eq!((step, m.episodes), (50_000, 200));
    assert!(
        m.success_rate >= 0.05 && m.mean_return > 40.0,
        "success {} and mean return {} after 50 k vector steps",
        m.success_rate,
        m.mean_return
    );
}

#[test]
fn bench_time_to_fly_names_a_bad_flag() {
    for (args, flag) in [
        (vec!["bench", "time-to-fly", "--target", "1.5"], "--target"),
        (vec!["bench", "time-to-fly", "--cap-cpu-s", "0"], "--cap-cpu-s"),
        (vec!["bench", "time-to-fly", "--seeds", "0"], "--seeds"),
        (
            vec![
                "bench",
                "time-to-fly",
                "--first-seed",
                "18446744073709551615",
                "--seeds",
                "2",
            ],
            "--first-seed",
        ),
    ] {
        let (code, _, err) = crate::run_flyonic(&args);
        assert_eq!(
            code,
            Some(if flag == "--seeds" { 2 } else { 1 }),
            "{args:?}: {err}"
        );
        assert!(err.contains(flag), "{args:?}: {err}");
    }
}
