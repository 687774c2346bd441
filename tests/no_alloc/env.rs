//! Stepping an environment — single or vectorised, resets and auto-resets included — does not
//! touch the heap once the first episode has run: a counting global allocator proves it.
//! (No test harness in this binary, so no other thread allocates concurrently.)

use flyonic::env::config::EnvConfig;
use flyonic::env::{
    env_rng, AutoReset, EpisodeSummary, Quadrotor, Quadrotor3d, VecEnv, VecEnvironment, Vtol2d,
};
use flyonic::env::{Environment, PlanarTailsitter};

fn env_steps_and_resets_do_not_allocate() {
    // Single Quadrotor3d: slightly uneven thrust so episodes end (tumble, off path or time).
    let mut q = Quadrotor3d::new(&EnvConfig::quadrotor3d()).unwrap();
    let mut rng = env_rng(1, 0);
    q.reset(&mut rng).unwrap();
    let run = |env: &mut Quadrotor3d, rng: &mut rand_chacha::ChaCha8Rng, steps: usize| {
        let mut episodes = 0;
        for i in 0..steps {
            let d = (i % 5) as f64 * 0.01;
            let s = env.step(&[1.70 + d, 1.70 - d, 1.71, 1.69]).unwrap();
            if s.done() {
                episodes += 1;
                env.reset(rng).unwrap();
            }
        }
        episodes
    };
    run(&mut q, &mut rng, 2000); // warm-up: the first episodes size every buffer
    let before = crate::counting::allocs();
    let episodes = run(&mut q, &mut rng, 20_000);
    assert_eq!(
        crate::counting::allocs() - before,
        0,
        "single Quadrotor3d, {episodes} episodes"
    );
    assert!(episodes > 5);

    // Single Vtol2d.
    let mut v = Vtol2d::new(&EnvConfig::vtol2d()).unwrap();
    v.reset(&mut rng).unwrap();
    for pass in 0..2 {
        let before = crate::counting::allocs();
        for i in 0..5000 {
            let s = v.step(&[0.74 + 0.01 * (i % 3) as f64, 0.73]).unwrap();
            if s.done() {
                v.reset(&mut rng).unwrap();
            }
        }
        if pass == 1 {
            assert_eq!(crate::counting::allocs() - before, 0, "single Vtol2d");
        }
    }

    // Vectorised, 1 and 2 threads, with auto-reset (both modes) and draining the summaries into a
    // reserved Vec; the infos and final observations the Python binding reads every step too.
    for (threads, mode) in [
        (1, AutoReset::SameStep),
        (2, AutoReset::SameStep),
        (2, AutoReset::NextStep),
    ] {
        let n = 4;
        let mut venv = VecEnv::<Quadrotor>::new(&EnvConfig::quadrotor3d(), n, 3, threads).unwrap();
        venv.set_autoreset(mode);
        let blank = q.info();
        let (mut infos, mut final_infos, mut final_obs) = (vec![blank; n], vec![blank; n], vec![0.0; n * 21]);
        let mut obs = vec![0.0; n * 21];
        let (mut r, mut d, mut t) = (vec![0.0; n], vec![false; n], vec![false; n]);
        let mut finished: Vec<EpisodeSummary> = Vec::with_capacity(64);
        let mut actions = vec![0.0; n * 4];
        venv.reset_all(&mut obs);
        let mut total = 0;
        for pass in 0..2 {
            let before = crate::counting::allocs();
            for i in 0..3000 {
                for (k, a) in actions.iter_mut().enumerate() {
                    *a = 1.69 + 0.02 * ((i + k) % 7) as f64 - 0.06;
                }
                venv.step(&actions, &mut obs, &mut r, &mut d, &mut t);
                venv.write_infos(&mut infos, &d, &mut final_obs, &mut final_infos);
                venv.drain_finished(&mut finished);
                total += finished.len();
                finished.clear();
            }
            if pass == 1 {
                assert_eq!(
                    crate::counting::allocs() - before,
                    0,
                    "VecEnv with {threads} thread(s), {mode:?}"
                );
            }
        }
        assert!(total > 4, "{total} episodes");
    }
    let _ = std::marker::PhantomData::<PlanarTailsitter>;
}

/// With every optional dynamics on (randomisation, noise, motor lag, a delay line), steps and
/// resets, single and vectorised, still do not allocate.
fn steps_and_resets_with_the_optional_dynamics_do_not_allocate() {
    let text = "[randomize]\nmass = { uniform = [0.8, 1.2] }\ninertia = { normal = [1.0, 0.05] }\n\
                thrust = { uniform = [0.9, 1.1] }\narm = 1.05\nrotor_torque = { uniform = [0.9, 1.1] }\n\
                rotation_damping = { uniform = [0.5, 2.0] }\ngravity = { normal = [1.0, 0.02] }\n\
                [noise]\nposition = 0.01\nvelocity = 0.01\nattitude = 0.01\nrate = 0.01\naction = 0.01\n\
                [motor]\ntime_constant = 0.05\n[delay]\nsteps = 2\n";
    let quad = EnvConfig::from_toml_str(&format!("env = \"quadrotor3d\"\n{text}"), "t").unwrap();
    let planar = text.replace("rotor_torque = { uniform = [0.9, 1.1] }\n", "");
    let planar = planar.replace("rotation_damping = { uniform = [0.5, 2.0] }\n", "");
    let vtol = EnvConfig::from_toml_str(&format!("env = \"vtol2d\"\n{planar}"), "t").unwrap();
    let mut rng = env_rng(2, 0);
    let mut q = Quadrotor3d::new(&quad).unwrap();
    let mut v = Vtol2d::new(&vtol).unwrap();
    q.reset(&mut rng).unwrap();
    v.reset(&mut rng).unwrap();
    for pass in 0..2 {
        let before = crate::counting::allocs();
        let mut episodes = 0;
        for i in 0..5000 {
            let d = (i % 5) as f64 * 0.01;
            if q.step(&[1.70 + d, 1.70 - d, 1.71, 1.69]).unwrap().done() {
                q.reset(&mut rng).unwrap();
                episodes += 1;
            }
            if v.step(&[0.74 + d, 0.73]).unwrap().done() {
                v.reset(&mut rng).unwrap();
            }
        }
        if pass == 1 {
            assert_eq!(
                crate::counting::allocs() - before,
                0,
                "single envs, optional dynamics"
            );
            assert!(episodes > 2, "{episodes}");
        }
    }
    let n = 4;
    let mut venv = VecEnv::<Quadrotor>::new(&quad, n, 3, 2).unwrap();
    let mut obs = vec![0.0; n * 21];
    let (mut r, mut d, mut t) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut finished: Vec<EpisodeSummary> = Vec::with_capacity(64);
    venv.reset_all(&mut obs);
    for pass in 0..2 {
        let before = crate::counting::allocs();
        for i in 0..3000 {
            let a = [1.66 + 0.02 * (i % 7) as f64; 16];
            venv.step(&a, &mut obs, &mut r, &mut d, &mut t);
            venv.drain_finished(&mut finished);
            finished.clear();
        }
        if pass == 1 {
            assert_eq!(crate::counting::allocs() - before, 0, "VecEnv, optional dynamics");
        }
    }
}

/// Every check of this file, in order (called by `main`).
pub fn run() {
    env_steps_and_resets_do_not_allocate();
    println!("env_steps_and_resets_do_not_allocate ... ok");
    steps_and_resets_with_the_optional_dynamics_do_not_allocate();
    println!("steps_and_resets_with_the_optional_dynamics_do_not_allocate ... ok");
}
