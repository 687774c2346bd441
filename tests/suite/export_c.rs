//! `flyonic export --format c` computes the Rust policy's deterministic action: the generated
//! source is compiled with gcc (`$CC` if set) together with a small driver, run on 10 000 random
//! and 1 000 recorded observations, and every action is compared with `Policy::act`
//! (deterministic) to |c − rust| ≤ 1e-5·max(1, |rust|).
//!
//! Policies: the shipped improved-recipe 3D and 2D checkpoints (normalisation on, tanh squash,
//! state-independent logσ), the faithful-recipe 2D one (no normalisation, no squash,
//! state-dependent logσ, so the head's μ rows must be picked out of the fused layer) and a
//! freshly initialised relu network with a clip squash (the branches no shipped policy uses).
//!
//! The C function takes `float` observations, so every observation is rounded to f32 first and
//! the Rust policy is given the same (rounded) numbers.

use flyonic::checkpoint::load_policy;
use flyonic::env::EnvChoice;
use flyonic::export::{c, ExportedPolicy};
use flyonic::policy::RunningMeanStd;
use flyonic::policy::{ActionSquash, Activation, ActorCritic, ActorCriticSpec, LogStdMode, Policy};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::process::Command;

const DRIVER: &str = r#"
#include <stdio.h>
#include "flyonic_policy.h"

/* Read float32 observations from argv[1], write float32 actions to argv[2]. */
int main(int argc, char **argv) {
    float obs[FLYONIC_POLICY_OBS_DIM], action[FLYONIC_POLICY_ACTION_DIM];
    FILE *in, *out;
    if (argc != 3) return 2;
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (!in || !out) return 3;
    while (fread(obs, sizeof obs, 1, in) == 1) {
        flyonic_policy(obs, action);
        if (fwrite(action, sizeof action, 1, out) != 1) return 4;
    }
    fclose(in);
    return fclose(out) != 0;
}
"#;

/// A fresh directory for one test's files.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-export-c-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Export `policy` to C in `dir`, compile it with the driver; returns the program.
fn compile(policy: &Policy, dir: &Path) -> PathBuf {
    let p = ExportedPolicy::from_policy(policy);
    c::write(&p, dir, "a test policy").unwrap();
    std::fs::write(dir.join("driver.c"), DRIVER).unwrap();
    let exe = dir.join("driver");
    let cc = std::env::var("CC").unwrap_or_else(|_| "gcc".into());
    let out = Command::new(&cc)
        .args([
            "-std=c99",
            "-pedantic",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-O2",
            "-o",
        ])
        .arg(&exe)
        .arg(dir.join("driver.c"))
        .arg(dir.join(c::SOURCE))
        .arg("-lm")
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{cc}` ({e}); install gcc or set CC"));
    assert!(
        out.status.success(),
        "{cc} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    exe
}

/// Run the compiled policy on f32 observations (row-major); returns the f32 actions.
fn run_c(exe: &Path, dir: &Path, obs: &[f32], (od, na): (usize, usize)) -> Vec<f32> {
    let (inp, outp) = (dir.join("obs.f32"), dir.join("actions.f32"));
    std::fs::write(
        &inp,
        obs.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>(),
    )
    .unwrap();
    let st = Command::new(exe).arg(&inp).arg(&outp).status().unwrap();
    assert!(st.success(), "the driver failed: {st}");
    let bytes = std::fs::read(&outp).unwrap();
    let a: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(a.len(), obs.len() / od * na, "one action per observation");
    a
}

/// The Rust deterministic actions, one observation at a time (as `flyonic eval` acts per env).
fn run_rust(policy: &mut Policy, obs: &[f32]) -> Vec<f64> {
    let (od, na) = (policy.obs_dim(), policy.action_dim());
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut out = vec![0.0; obs.len() / od * na];
    for (o, a) in obs.chunks_exact(od).zip(out.chunks_exact_mut(na)) {
        let o64: Vec<f64> = o.iter().map(|&x| x as f64).collect();
        policy.act(&o64, 1, true, &mut rng, a);
    }
    out
}

/// Compare every action; returns the largest `|c − rust| / max(1, |rust|)`.
fn compare(label: &str, c: &[f32], rust: &[f64]) -> f64 {
    assert_eq!(c.len(), rust.len(), "{label}: action counts");
    let mut worst = 0.0f64;
    for (i, (&a, &b)) in c.iter().zip(rust).enumerate() {
        assert!(b.is_finite(), "{label}: Rust action {i} is {b}");
        let err = (a as f64 - b).abs() / b.abs().max(1.0);
        assert!(
            err <= 1e-5,
            "{label}: action {i}: C {a} vs Rust {b} (relative {err:e})"
        );
        worst = worst.max(err);
    }
    eprintln!(
        "{label}: {} actions, max relative difference {worst:.2e}",
        c.len()
    );
    worst
}

/// 10 000 random observations: `μ + s·z`, `z ~ U(−12, 12)` with the policy's normalisation
/// (so some inputs reach the ±10 clip), `U(−3, 3)` without; rounded to f32.
fn random_obs(policy: &Policy, rows: usize, seed: u64) -> Vec<f32> {
    let od = policy.obs_dim();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs = Vec::with_capacity(rows * od);
    for _ in 0..rows {
        for j in 0..od {
            let x = match &policy.obs_norm {
                Some(s) => s.mean[j] + s.var[j].sqrt() * rng.random_range(-12.0..12.0),
                None => rng.random_range(-3.0..3.0),
            };
            obs.push(x as f32);
        }
    }
    obs
}

/// 1 000 observations of the policy flying its own training env (8 envs × 125 steps,
/// deterministic actions, auto-reset), rounded to f32.
fn recorded_obs(policy: &mut Policy, env: &toml::Table) -> Vec<f32> {
    let choice = EnvChoice::parse(env).unwrap();
    let n = 8;
    let mut venv = choice.make_vec_env(n, 7, 1).unwrap();
    let (od, na) = (venv.obs_dim(), venv.action_dim());
    let mut obs = vec![0.0; n * od];
    let mut act = vec![0.0; n * na];
    let (mut rew, mut done, mut trunc) = (vec![0.0; n], vec![false; n], vec![false; n]);
    venv.reset_all(&mut obs);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut out = Vec::with_capacity(1000 * od);
    for _ in 0..125 {
        out.extend(obs.iter().map(|&x| x as f32));
        policy.act(&obs, n, true, &mut rng, &mut act);
        venv.step(&act, &mut obs, &mut rew, &mut done, &mut trunc);
    }
    out
}

/// Export a shipped checkpoint, compile it and compare on random and recorded observations.
fn check_checkpoint(rel: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    let mut loaded = load_policy(&path).unwrap();
    let dir = scratch(&rel.replace('/', "_"));
    let exe = compile(&loaded.policy, &dir);
    let dims = (loaded.policy.obs_dim(), loaded.policy.action_dim());
    let random = random_obs(&loaded.policy, 10_000, 1);
    let recorded = recorded_obs(&mut loaded.policy, &loaded.config.env);
    assert_eq!(recorded.len(), 1000 * loaded.policy.obs_dim());
    for (label, obs) in [("random", &random), ("recorded", &recorded)] {
        let c = run_c(&exe, &dir, obs, dims);
        let rust = run_rust(&mut loaded.policy, obs);
        compare(&format!("{rel} {label}"), &c, &rust);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn quadrotor3d_improved_checkpoint() {
    check_checkpoint("results/quadrotor3d_slow_improved/checkpoint.safetensors");
}

#[test]
fn vtol2d_improved_checkpoint() {
    check_checkpoint("tests/data/vtol2d_slow_improved.safetensors");
}

#[test]
fn vtol2d_faithful_checkpoint_without_squash() {
    check_checkpoint("results/paper/vtol2d_slow/checkpoint.safetensors");
}

/// Relu trunk, clip squash with per-dimension bounds at the quartiles of the unsquashed actions
/// (so both bounds are hit and some actions pass unclipped), random normalisation statistics.
#[test]
fn relu_network_with_clip_squash() {
    let spec = ActorCriticSpec {
        obs_dim: 5,
        action_dim: 3,
        hidden: vec![16, 9, 7],
        activation: Activation::Relu,
        log_std: LogStdMode::StateDependent,
        log_std_init: 0.0,
        critic_extra: 0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let net = ActorCritic::<f32>::new(&spec, &mut rng).unwrap();
    let mut norm = RunningMeanStd::new(5);
    norm.mean = (0..5).map(|_| rng.random_range(-2.0..2.0)).collect();
    norm.var = (0..5).map(|_| rng.random_range(0.01..4.0)).collect();
    let mut raw = Policy::new(net.clone(), Some(norm.clone()), ActionSquash::None);
    let obs = random_obs(&raw, 10_000, 2);
    let u = run_rust(&mut raw, &obs);
    let quartile = |d: usize, q: usize| {
        let mut col: Vec<f64> = u.iter().skip(d).step_by(3).copied().collect();
        col.sort_by(f64::total_cmp);
        col[col.len() * q / 4]
    };
    let (low, high): (Vec<f64>, Vec<f64>) = (0..3).map(|d| (quartile(d, 1), quartile(d, 3))).unzip();
    assert!(low.iter().zip(&high).all(|(l, h)| l < h), "{low:?} {high:?}");
    let mut policy = Policy::new(net, Some(norm), ActionSquash::Clip { low, high });
    let dir = scratch("relu_clip");
    let exe = compile(&policy, &dir);
    let c = run_c(&exe, &dir, &obs, (5, 3));
    let rust = run_rust(&mut policy, &obs);
    compare("relu + clip", &c, &rust);
    let _ = std::fs::remove_dir_all(&dir);
}
