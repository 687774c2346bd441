//! The vectorised environment: every env follows its own seeded stream, so results do not depend
//! on the thread count or on how many other envs run; auto-reset hands out the next episode's
//! first observation; a NaN action ends only that env's episode and never leaks into `obs`.

use flyonic::env::config::EnvConfig;
use flyonic::env::{
    env_rng, make_vec_env, EndReason, Environment, EpisodeSummary, Quadrotor, Quadrotor3d, VecEnv,
    VecEnvironment,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The message of an expected error.
fn err<T>(r: flyonic::Result<T>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

/// Actions near hover with noise, so that episodes end in different ways and at different steps.
fn actions(rng: &mut ChaCha8Rng, n: usize, nan_at: Option<usize>) -> Vec<f64> {
    let mut a: Vec<f64> = (0..n * 4)
        .map(|_| 1.69 * (1.0 + rng.random_range(-0.15..0.15)))
        .collect();
    if let Some(i) = nan_at {
        a[i * 4 + 2] = f64::NAN;
    }
    a
}

struct Run {
    obs: Vec<Vec<f64>>,
    rewards: Vec<Vec<f64>>,
    dones: Vec<Vec<bool>>,
    finished: Vec<EpisodeSummary>,
}

fn run(venv: &mut dyn VecEnvironment, steps: usize, action_seed: u64, nan: Option<(usize, usize)>) -> Run {
    let n = venv.num_envs();
    let mut obs = vec![0.0; n * venv.obs_dim()];
    let (mut r, mut d, mut t) = (vec![0.0; n], vec![false; n], vec![false; n]);
    venv.reset_all(&mut obs);
    let mut out = Run {
        obs: vec![obs.clone()],
        rewards: vec![],
        dones: vec![],
        finished: vec![],
    };
    let mut arng = ChaCha8Rng::seed_from_u64(action_seed);
    for k in 0..steps {
        let nan_at = nan.filter(|(step, _)| *step == k).map(|(_, env)| env);
        let a = actions(&mut arng, n, nan_at);
        venv.step(&a, &mut obs, &mut r, &mut d, &mut t);
        assert!(
            obs.iter().all(|v| v.is_finite()),
            "non-finite observation at step {k}"
        );
        out.obs.push(obs.clone());
        out.rewards.push(r.clone());
        out.dones.push(d.clone());
    }
    venv.drain_finished(&mut out.finished);
    out
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let cfg = EnvConfig::quadrotor3d();
    let base = run(
        &mut VecEnv::<Quadrotor>::new(&cfg, 6, 42, 1).unwrap(),
        700,
        9,
        None,
    );
    assert!(
        base.finished.len() >= 6,
        "episodes ended: {}",
        base.finished.len()
    );
    for threads in [2, 3] {
        let other = run(
            &mut VecEnv::<Quadrotor>::new(&cfg, 6, 42, threads).unwrap(),
            700,
            9,
            None,
        );
        assert_eq!(other.obs, base.obs, "{threads} threads");
        assert_eq!(other.rewards, base.rewards);
        assert_eq!(other.dones, base.dones);
        assert_eq!(
            other.finished, base.finished,
            "summaries in env order within a step"
        );
    }
    // make_vec_env caps the threads for 6 envs (below MIN_ENVS_PER_THREAD) but gives the same result.
    let capped = run(make_vec_env(&cfg, 6, 42, 2).unwrap().as_mut(), 700, 9, None);
    assert_eq!(capped.obs, base.obs);
}

#[test]
fn env_i_depends_only_on_seed_and_i() {
    // Env i of a 3-env and of a 5-env vector draws the same courses: compare the first
    // observation (it holds w2 − x and w3 − w2) of the first three envs.
    let cfg = EnvConfig::quadrotor3d();
    let mut a = VecEnv::<Quadrotor>::new(&cfg, 3, 5, 1).unwrap();
    let mut b = VecEnv::<Quadrotor>::new(&cfg, 5, 5, 1).unwrap();
    let mut oa = vec![0.0; 3 * 21];
    let mut ob = vec![0.0; 5 * 21];
    a.reset_all(&mut oa);
    b.reset_all(&mut ob);
    assert_eq!(oa[..], ob[..3 * 21]);
    assert_ne!(oa[..21], oa[21..42], "different streams give different courses");
}

/// Auto-reset: env 0 of the vector equals a single env that is reset from the same stream
/// whenever its episode ends, step for step.
#[test]
fn auto_reset_matches_a_hand_driven_single_env() {
    let cfg = EnvConfig::quadrotor3d();
    let n = 2;
    let got = run(
        &mut VecEnv::<Quadrotor>::new(&cfg, n, 77, 1).unwrap(),
        1200,
        3,
        None,
    );
    let mut env = Quadrotor3d::new(&cfg).unwrap();
    let mut rng = env_rng(77, 0);
    let mut obs = env.reset(&mut rng).unwrap().to_vec();
    assert_eq!(obs[..], got.obs[0][..21]);
    let mut arng = ChaCha8Rng::seed_from_u64(3);
    let mut episodes = 0;
    for k in 0..1200 {
        let a = actions(&mut arng, n, None);
        let s = env.step(&a[0..4]).unwrap();
        let (reward, done) = (s.reward, s.done());
        obs = s.obs.to_vec();
        assert_eq!(reward, got.rewards[k][0], "reward of step {k}");
        assert_eq!(done, got.dones[k][0], "done of step {k}");
        if done {
            episodes += 1;
            obs = env.reset(&mut rng).unwrap().to_vec();
        }
        assert_eq!(obs[..], got.obs[k + 1][..21], "observation after step {k}");
    }
    assert!(episodes >= 2, "{episodes} episodes");
    let env0: Vec<_> = got.finished.iter().filter(|s| s.t_end > 0.0).collect();
    assert!(!env0.is_empty());
}

#[test]
fn a_nan_action_ends_only_that_episode() {
    let cfg = EnvConfig::quadrotor3d();
    let clean = run(&mut VecEnv::<Quadrotor>::new(&cfg, 4, 8, 1).unwrap(), 60, 1, None);
    let dirty = run(
        &mut VecEnv::<Quadrotor>::new(&cfg, 4, 8, 1).unwrap(),
        60,
        1,
        Some((10, 2)),
    );
    // Env 2 ends at step 10 with reward 0 and the reason recorded.
    assert!(dirty.dones[10][2] && dirty.rewards[10][2] == 0.0);
    let s = dirty
        .finished
        .iter()
        .find(|s| s.end_reason == Some(EndReason::InvalidAction))
        .unwrap();
    assert_eq!((s.length, s.success, s.truncated), (11, false, false));
    // The other envs are untouched.
    for k in 0..60 {
        for i in [0, 1, 3] {
            assert_eq!(dirty.rewards[k][i], clean.rewards[k][i]);
            assert_eq!(
                dirty.obs[k + 1][i * 21..(i + 1) * 21],
                clean.obs[k + 1][i * 21..(i + 1) * 21]
            );
        }
    }
    // Env 2's next observation is the first one of a fresh episode (the next course of its stream).
    let mut env = Quadrotor3d::new(&cfg).unwrap();
    let mut rng = env_rng(8, 2);
    env.reset(&mut rng).unwrap();
    let second = env.reset(&mut rng).unwrap().to_vec();
    assert_eq!(dirty.obs[11][2 * 21..3 * 21], second[..]);
}

#[test]
fn invalid_construction_is_an_error() {
    let cfg = EnvConfig::quadrotor3d();
    assert!(err(VecEnv::<Quadrotor>::new(&cfg, 0, 1, 1)).contains("n_envs"));
    assert!(err(VecEnv::<Quadrotor>::new(&cfg, 2, 1, 3)).contains("threads"));
    let bad = EnvConfig {
        r_tol: f64::NAN,
        ..cfg
    };
    assert!(err(make_vec_env(&bad, 2, 1, 1)).contains("r_tol"));
    // A vtol2d config on the quadrotor vehicle is refused with the env named.
    let e = err(VecEnv::<Quadrotor>::new(&EnvConfig::vtol2d(), 2, 1, 1));
    assert!(e.contains("vtol2d"), "{e}");
}

/// Every env of a flight vector env reports its own course beyond the observation, in env order:
/// on the office track after reset `w3 − w2 = (−8, −0.5, 0)` first and 8 targets left.
#[test]
fn a_flight_vec_env_reports_each_envs_course_ahead() {
    let mut env = make_vec_env(&EnvConfig::default_for(flyonic::env::EnvKind::Office), 3, 5, 1).unwrap();
    let mut obs = vec![0.0; 3 * env.obs_dim()];
    env.reset_all(&mut obs);
    let mut out = vec![f64::NAN; 3 * 4];
    assert!(env.course_ahead(1, &mut out));
    assert_eq!(out, [-8.0, -0.5, 0.0, 8.0].repeat(3));
}
