//! Exact resume of the flight environments: a [`VecEnv`] restored from its saved state (through a
//! JSON string, as in a checkpoint) continues bit for bit — auto-resets and the next courses
//! drawn from each env's RNG stream included, with any thread count — and `flyonic train
//! --resume` of a quadrotor3d run writes the same metrics files as an uninterrupted run.
//! Mismatched states are refused with errors naming what differs, leaving the env unchanged.

use flyonic::config::TrainConfig;
use flyonic::env::config::EnvConfig;
use flyonic::env::{PlanarTailsitter, Quadrotor, VecEnv, VecEnvironment, Vehicle};
use flyonic::train::{train, TrainObserver, TrainOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// The message of an expected error.
fn err<T>(r: flyonic::Result<T>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

/// What `m` steps produced, step by step.
#[derive(Debug, PartialEq)]
struct Trace {
    obs: Vec<Vec<f64>>,
    rewards: Vec<Vec<f64>>,
    dones: Vec<Vec<bool>>,
    truncated: Vec<Vec<bool>>,
    /// (return, length, t_end, path length, end reason) of every finished episode.
    finished: Vec<(f64, usize, f64, f64, String)>,
}

/// `hover · (1 + U(−noise, noise))` per action entry: episodes end in various ways and steps.
fn actions(rng: &mut ChaCha8Rng, len: usize, hover: &[f64], noise: f64) -> Vec<f64> {
    (0..len)
        .map(|k| hover[k % hover.len()] * (1.0 + rng.random_range(-noise..noise)))
        .collect()
}

fn step_n(
    env: &mut dyn VecEnvironment,
    obs: &mut [f64],
    rng: &mut ChaCha8Rng,
    hover: &[f64],
    steps: usize,
) -> Trace {
    let n = env.num_envs();
    let (mut r, mut d, mut t) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut out = Trace {
        obs: vec![],
        rewards: vec![],
        dones: vec![],
        truncated: vec![],
        finished: vec![],
    };
    let mut fin = Vec::new();
    for _ in 0..steps {
        let a = actions(rng, n * env.action_dim(), hover, 0.15);
        env.step(&a, obs, &mut r, &mut d, &mut t);
        out.obs.push(obs.to_vec());
        out.rewards.push(r.clone());
        out.dones.push(d.clone());
        out.truncated.push(t.clone());
        fin.clear();
        env.drain_finished(&mut fin);
        out.finished.extend(fin.iter().map(|s| {
            (
                s.episode_return,
                s.length,
                s.t_end,
                s.path_length,
                format!("{:?}", s.end_reason),
            )
        }));
    }
    out
}

/// Step `k`, save (to a JSON string and back), step `m` more; a fresh `VecEnv` of the same config
/// (other seed, other thread counts) loads the state and repeats the `m` steps with the same
/// actions: every observation, reward, flag and episode summary must be bit-identical.
fn resume_is_exact<V: Vehicle>(cfg: &EnvConfig, n: usize, hover: &[f64], k: usize, m: usize) {
    let mut a = VecEnv::<V>::new(cfg, n, 11, 2).unwrap();
    let mut obs = vec![0.0; n * V::OBS_DIM];
    a.reset_all(&mut obs);
    let mut arng = ChaCha8Rng::seed_from_u64(42);
    step_n(&mut a, &mut obs, &mut arng, hover, k);
    let text = serde_json::to_string(&a.save_state().expect("flight envs save their state")).unwrap();
    let (obs_at_save, rng_at_save) = (obs.clone(), arng.clone());
    let expect = step_n(&mut a, &mut obs, &mut arng, hover, m);
    assert!(
        expect.finished.len() >= n,
        "only {} episodes ended in the {m} steps after the save; the test needs auto-resets",
        expect.finished.len()
    );
    let state: serde_json::Value = serde_json::from_str(&text).unwrap();
    for threads in [1, 3] {
        let mut b = VecEnv::<V>::new(cfg, n, 999, threads).unwrap();
        b.load_state(&state).unwrap();
        let (mut ob, mut rb) = (obs_at_save.clone(), rng_at_save.clone());
        let got = step_n(&mut b, &mut ob, &mut rb, hover, m);
        assert_eq!(got, expect, "{} thread(s)", threads);
        // The restored env saves the same state as the original at the same point.
        assert_eq!(
            serde_json::to_string(&b.save_state().unwrap()).unwrap(),
            serde_json::to_string(&a.save_state().unwrap()).unwrap()
        );
    }
}

#[test]
fn quadrotor3d_vec_env_resumes_bit_for_bit() {
    // Crazyflie hover ≈ 1.69 per motor (env_vec.rs); ±15 % noise tumbles it within a few hundred steps.
    resume_is_exact::<Quadrotor>(&EnvConfig::quadrotor3d(), 5, &[1.69], 137, 1500);
}

#[test]
fn office_vec_env_resumes_bit_for_bit() {
    resume_is_exact::<Quadrotor>(&EnvConfig::office(), 3, &[1.69], 50, 1000);
}

#[test]
fn vtol2d_vec_env_resumes_bit_for_bit() {
    // Tailsitter near hover (tests/no_alloc/env.rs): [0.74, 0.73].
    resume_is_exact::<PlanarTailsitter>(&EnvConfig::vtol2d(), 4, &[0.74, 0.73], 61, 1500);
}

#[test]
fn mismatched_states_are_refused_and_leave_the_env_unchanged() {
    let q_cfg = EnvConfig::quadrotor3d();
    let mut q = VecEnv::<Quadrotor>::new(&q_cfg, 4, 1, 2).unwrap();
    let mut obs = vec![0.0; 4 * 21];
    q.reset_all(&mut obs);
    let mut arng = ChaCha8Rng::seed_from_u64(3);
    step_n(&mut q, &mut obs, &mut arng, &[1.69], 20);
    let before = q.save_state().unwrap();

    let mut v = VecEnv::<PlanarTailsitter>::new(&EnvConfig::vtol2d(), 4, 1, 1).unwrap();
    let e = err(q.load_state(&v.save_state().unwrap()));
    assert!(e.contains("vtol2d") && e.contains("quadrotor3d"), "{e}");
    let e = err(v.load_state(&before));
    assert!(e.contains("vtol2d") && e.contains("quadrotor3d"), "{e}");

    let office = VecEnv::<Quadrotor>::new(&EnvConfig::office(), 4, 1, 1).unwrap();
    let e = err(q.load_state(&office.save_state().unwrap()));
    assert!(e.contains("office") && e.contains("quadrotor3d"), "{e}");

    let five = VecEnv::<Quadrotor>::new(&q_cfg, 5, 1, 1).unwrap();
    let e = err(q.load_state(&five.save_state().unwrap()));
    assert!(e.contains("5 envs") && e.contains("has 4 envs"), "{e}");

    // Another waypoint count (same kind) is refused, naming the env and the field.
    let mut more = q_cfg.clone();
    more.num_waypoints += 1;
    let other = VecEnv::<Quadrotor>::new(&more, 4, 1, 1).unwrap();
    let e = err(q.load_state(&other.save_state().unwrap()));
    assert!(e.contains("env_state.envs[0].episode.num_waypoints"), "{e}");

    // One broken env among valid ones: refused, and no env is changed.
    let mut broken = before.clone();
    broken["envs"][2]["episode"]["cur"] = serde_json::json!(7);
    let e = err(q.load_state(&broken));
    assert!(
        e.contains("env_state.envs[2].episode.cur") && e.contains('7'),
        "{e}"
    );
    let mut broken = before.clone();
    broken["envs"][3]["episode"]["course"]["next"] = serde_json::json!(0);
    let e = err(q.load_state(&broken));
    assert!(e.contains("env_state.envs[3].episode.course.next"), "{e}");
    // A running episode with every target reached (next = N) would index past the targets.
    let mut broken = before.clone();
    broken["envs"][1]["episode"]["status"] = serde_json::json!("running");
    broken["envs"][1]["episode"]["course"]["next"] = serde_json::json!(4);
    let e = err(q.load_state(&broken));
    assert!(
        e.contains("env_state.envs[1].episode.course.next") && e.contains("running"),
        "{e}"
    );

    // Not a flight state at all (the toy env's, garbage): a parse error, not a panic.
    let toy = flyonic::env::vec::point_mass::PointMassVec::new(&Default::default(), 4, 1);
    let e = err(q.load_state(&toy.save_state().unwrap()));
    assert!(e.contains("flight environment state does not parse"), "{e}");
    let e = err(q.load_state(&serde_json::json!([1, 2, 3])));
    assert!(e.contains("does not parse"), "{e}");
    let mut wrong_version = before.clone();
    wrong_version["version"] = serde_json::json!(99);
    assert!(err(q.load_state(&wrong_version)).contains("v99"));

    assert_eq!(
        q.save_state().unwrap(),
        before,
        "a refused state must not change the env"
    );
}

// ---------------------------------------------------------------------------------------------
// End to end: `train` then `train --resume`.

fn tiny(total: u64) -> TrainConfig {
    let text = r#"
seed = 3
threads = 1

[env]
env = "quadrotor3d"
phase = "slow"

[policy]
hidden = [16, 16]

[ppo]
num_envs = 4
rollout_steps = 32

[train]
total_steps = 320
checkpoint_every = 100

[eval]
every = 80
episodes = 4
"#;
    let mut c = TrainConfig::from_toml_str(text, Path::new("tiny_quadrotor3d.toml")).unwrap();
    c.train.total_steps = total;
    c
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-resume-flight-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn read(d: &Path, f: &str) -> String {
    std::fs::read_to_string(d.join(f)).unwrap()
}

/// Records the messages of a run.
#[derive(Default)]
struct Messages(Vec<String>);

impl TrainObserver for Messages {
    fn on_message(&mut self, msg: &str) {
        self.0.push(msg.to_string());
    }
}

#[test]
fn interrupted_and_resumed_quadrotor3d_training_writes_identical_metrics() {
    interrupted_and_resumed_training_writes_identical_metrics(&tiny, "plain");
}

/// The same with a privileged critic (`policy.critic_course`, normalised course inputs): its
/// statistics and the rollout's critic inputs are in the checkpoint, so the resume is exact too.
#[test]
fn interrupted_and_resumed_training_with_a_privileged_critic_writes_identical_metrics() {
    let with_critic = |total| {
        let mut c = tiny(total);
        c.policy.critic_course = 2;
        c.policy.obs_norm = true;
        c
    };
    interrupted_and_resumed_training_writes_identical_metrics(&with_critic, "critic");
}

fn interrupted_and_resumed_training_writes_identical_metrics(tiny: &dyn Fn(u64) -> TrainConfig, tag: &str) {
    let a = dir(&format!("{tag}-a"));
    let opts = |d: &Path, resume: bool| TrainOptions {
        out_dir: d.to_path_buf(),
        resume,
        ..Default::default()
    };
    let sa = train(&tiny(320), &opts(&a, false), &mut Messages::default()).unwrap();
    assert_eq!(sa.steps, 320);

    // Stop at 160: a multiple of eval.every (so both runs evaluate at the same steps) in the middle
    // of a rollout (updates at 33, 65, …, 161, so 31 steps of the next one are in the buffer).
    let b = dir(&format!("{tag}-b"));
    let s1 = train(&tiny(160), &opts(&b, false), &mut Messages::default()).unwrap();
    assert_eq!(s1.steps, 160);
    // Resume with `threads = 2` (allowed to change). make_vec_env caps the env threads at
    // n_envs / 64, so both runs step their 4 envs on one thread; `resume_is_exact` covers
    // resuming on another thread count.
    let mut rest = tiny(320);
    rest.threads = 2;
    let mut msgs = Messages::default();
    let s2 = train(&rest, &opts(&b, true), &mut msgs).unwrap();
    assert_eq!(s2.steps, 320);
    assert!(
        !msgs
            .0
            .iter()
            .any(|m| m.contains("fresh episodes") || m.contains("does not parse")),
        "the flight env state and the run state should restore: {:?}",
        msgs.0
    );
    assert!(msgs.0.iter().any(|m| m.contains("resumed")), "{:?}", msgs.0);

    let train_a = read(&a, "train.csv");
    assert_eq!(
        train_a.lines().count(),
        1 + 9,
        "header + updates at 33, 65, …, 289"
    );
    // Episodes end during training (so the restored episodes and RNG streams matter).
    let episodes: f64 = train_a
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse::<f64>().unwrap())
        .sum();
    assert!(episodes > 0.0, "no episode ended:\n{train_a}");
    assert_eq!(train_a, read(&b, "train.csv"), "train.csv differs after resume");
    let eval_a = read(&a, "eval.csv");
    assert_eq!(eval_a.lines().count(), 1 + 4, "evaluations at 80, 160, 240, 320");
    assert_eq!(eval_a, read(&b, "eval.csv"), "eval.csv differs after resume");
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}
