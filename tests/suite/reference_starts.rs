//! Reference-state initialisation (`reference_starts`, docs/environments.md): the replayed lap is
//! the env's own flight under the lap's actions, a reset on it continues that flight bit for bit,
//! resets use it with the configured probability, and bad settings are errors naming the key.
//! The lap is tests/data/office_min_time_lap.csv, found outside the project (a 107-step
//! minimum-time lap of the office track); its recorded positions are an independent check.

use flyonic::env::config::EnvConfig;
use flyonic::env::{env_rng, EndReason, Environment, Quadrotor3d};

const LAP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/office_min_time_lap.csv");

fn office_with(probability: f64, actions: &str) -> String {
    format!(
        "env = \"office\"\nphase = \"fast\"\nreference_starts = {{ actions = \"{actions}\", probability = {probability:?} }}\n"
    )
}

fn cfg(probability: f64) -> EnvConfig {
    EnvConfig::from_toml_str(&office_with(probability, LAP), "test").unwrap()
}

/// The lap's rows: step, t, x, y, z, …, action1_next…action4_next (columns 12–15), reached.
fn lap_rows() -> Vec<Vec<f64>> {
    std::fs::read_to_string(LAP)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn err<T>(r: flyonic::Result<T>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_replayed_lap_is_the_recorded_flight() {
    let env = Quadrotor3d::new(&cfg(1.0)).unwrap();
    let rows = lap_rows();
    let lap = env.reference_lap();
    // 107 actions, one state before each; the state after the last one completes the course.
    assert_eq!(lap.len(), 107);
    for (k, (s, row)) in lap.iter().zip(&rows).enumerate() {
        assert_eq!(s.steps, k);
        assert!(
            (s.body.t - 0.025 * k as f64).abs() < 1e-12,
            "t at {k}: {}",
            s.body.t
        );
        // The CSV keeps 9 significant digits of the optimiser's positions.
        for i in 0..3 {
            assert!((s.body.x_w[i] - row[2 + i]).abs() < 2e-6, "x[{i}] at step {k}");
        }
        // `reached` counts the start point, as `next` does.
        assert_eq!(s.next, row[16] as usize, "next target at step {k}");
    }
    assert!(lap.windows(2).all(|w| w[1].progress >= w[0].progress - 0.5));
}

#[test]
fn a_reset_on_the_lap_continues_its_flight_bit_for_bit() {
    let rows = lap_rows();
    let actions: Vec<[f64; 4]> = rows[..107].iter().map(|r| [r[12], r[13], r[14], r[15]]).collect();
    // The flight from the track's start: observation, info and reward at every step.
    let mut plain =
        Quadrotor3d::new(&EnvConfig::from_toml_str("env = \"office\"\nphase = \"fast\"", "t").unwrap())
            .unwrap();
    plain.reset(&mut env_rng(0, 0)).unwrap();
    let mut obs = vec![plain.obs().to_vec()];
    let mut times = vec![plain.current_info().t];
    let mut rewards = Vec::new();
    for a in &actions {
        let s = plain.step(a).unwrap();
        rewards.push(s.reward);
        if s.terminated {
            assert_eq!(s.info.end, Some(EndReason::Success));
        }
        obs.push(plain.obs().to_vec());
        times.push(plain.current_info().t);
    }
    assert!((plain.current_info().t - 2.675).abs() < 1e-9);
    // Probability 1: every reset is on the lap, at some step k; the observation is the one after
    // k steps, and flying the lap's remaining actions gives the same rewards and the same end.
    let mut env = Quadrotor3d::new(&cfg(1.0)).unwrap();
    let mut rng = env_rng(3, 0);
    let mut seen = std::collections::BTreeSet::new();
    for _ in 0..40 {
        env.reset(&mut rng).unwrap();
        let info = env.current_info();
        let k = info.steps;
        seen.insert(k);
        assert_eq!(env.obs(), &obs[k][..], "observation at step {k}");
        assert_eq!(info.t, times[k]);
        assert_eq!(info.reached, rows[k][16] as usize);
        for (j, a) in actions[k..].iter().enumerate() {
            let s = env.step(a).unwrap();
            assert_eq!(s.reward, rewards[k + j], "reward of step {} from {k}", k + j + 1);
            if k + j + 1 == 107 {
                assert_eq!(s.info.end, Some(EndReason::Success));
            }
        }
        assert_eq!(env.current_info().t, plain.current_info().t);
    }
    assert!(seen.len() > 20, "40 uniform draws over 107 states: {seen:?}");
}

#[test]
fn resets_use_the_lap_with_the_configured_probability() {
    let mut env = Quadrotor3d::new(&cfg(0.25)).unwrap();
    let mut rng = env_rng(11, 0);
    let n = 2000;
    let on_lap = (0..n)
        .filter(|_| {
            env.reset(&mut rng).unwrap();
            env.current_info().steps > 0 || env.state().v_b.norm() > 0.0
        })
        .count();
    // A lap start at step 0 is the track's start, so the count is Binomial(n, 0.25·106/107):
    // mean 495, sd 19.3; ±5 sd.
    let mean = n as f64 * 0.25 * 106.0 / 107.0;
    assert!(
        (on_lap as f64 - mean).abs() < 5.0 * (mean * 0.75).sqrt(),
        "{on_lap}"
    );
}

#[test]
fn bad_reference_starts_are_errors_naming_the_key() {
    let e = err(EnvConfig::from_toml_str(&office_with(0.0, LAP), "t").and_then(|c| Quadrotor3d::new(&c)));
    assert!(
        e.contains("reference_starts.probability") && e.contains("(0, 1]"),
        "{e}"
    );
    let e = err(EnvConfig::from_toml_str(
        &format!("env = \"quadrotor3d\"\nreference_starts = {{ actions = \"{LAP}\", probability = 0.5 }}"),
        "t",
    )
    .and_then(|c| Quadrotor3d::new(&c)));
    assert!(
        e.contains("reference_starts") && e.contains("fixed course"),
        "{e}"
    );
    let e = err(
        EnvConfig::from_toml_str(&format!("{}[delay]\nsteps = 1\n", office_with(0.5, LAP)), "t")
            .and_then(|c| Quadrotor3d::new(&c)),
    );
    assert!(e.contains("reference_starts") && e.contains("[delay]"), "{e}");
    let e = err(Quadrotor3d::new(&cfg_at(0.5, "/nonexistent/lap.csv")));
    assert!(e.contains("/nonexistent/lap.csv"), "{e}");
    // A lap that does not fly the course: rotors off, the vehicle falls through the floor.
    let dir = std::env::temp_dir().join(format!("flyonic_ref_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fall = dir.join("fall.csv");
    let mut text = String::from("action_0,action_1,action_2,action_3\n");
    text.push_str(&"0,0,0,0\n".repeat(200));
    std::fs::write(&fall, text).unwrap();
    let e = err(Quadrotor3d::new(&cfg_at(0.5, fall.to_str().unwrap())));
    assert!(
        e.contains("reference_starts.actions") && e.contains("crashed"),
        "{e}"
    );
    let short = dir.join("short.csv");
    std::fs::write(&short, "action_0,action_1,action_2,action_3\n1,1,1,1\n").unwrap();
    let e = err(Quadrotor3d::new(&cfg_at(0.5, short.to_str().unwrap())));
    assert!(e.contains("reach 1 of the 9 targets"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn cfg_at(probability: f64, actions: &str) -> EnvConfig {
    EnvConfig::from_toml_str(&office_with(probability, actions), "test").unwrap()
}

#[test]
fn evaluations_fly_from_the_real_start() {
    // A training config whose env uses reference starts: its evaluation env (the periodic
    // evaluation, `flyonic eval`, Python's evaluate) and the env `flyonic fly` rebuilds drop them.
    let text = format!(
        "[env]\n{}",
        office_with(0.5, LAP)
            .lines()
            .map(|l| format!("{l}\n"))
            .collect::<String>()
    );
    let cfg = flyonic::config::TrainConfig::from_toml_str(&text, std::path::Path::new("t.toml")).unwrap();
    assert!(cfg.env.contains_key("reference_starts"));
    assert!(!cfg.eval_env_table().contains_key("reference_starts"));
    let flown = flyonic::config::curriculum::without_training_devices(cfg.env.clone());
    assert!(!flown.contains_key("reference_starts") && flown.get("env") == cfg.env.get("env"));
}
