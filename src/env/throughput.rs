//! Environment throughput, behind `flyonic bench` (numbers in `docs/performance.md`).
//!
//! Every measurement flies the Crazyflie near hover with actions that change every step (so
//! nothing is hoisted out of the loop); episodes end on the time limit (480 steps) or earlier and
//! are reset, so the reset cost (drawing a course) is included.

use crate::env::config::EnvConfig;
use crate::env::quadrotor3d::{Quadrotor, Quadrotor3d};
use crate::env::vec::waypoint::{env_rng, VecEnv};
use crate::env::vec::{EpisodeSummary, VecEnvironment};
use crate::env::vehicle::Vehicle;
use crate::error::Result;
use crate::sim::throughput::Throughput;
use std::hint::black_box;
use std::time::Instant;

fn hover_actions(cfg: &EnvConfig) -> Result<f64> {
    Ok(Quadrotor::from_config(cfg)?.hover_action(crate::env::controller::gravity_magnitude(cfg)))
}

/// Seven action patterns around hover, `d = j·0.002`, cycled through step by step.
fn patterns(base: f64) -> [[f64; 4]; 7] {
    std::array::from_fn(|j| {
        let d = j as f64 * 0.002;
        [base + d, base - d, base + 0.5 * d, base - 0.5 * d]
    })
}

/// `steps` steps of one Quadrotor3d on the calling thread through the single-env path with its
/// checks ([`crate::env::Environment::step`]: action check, physics, waypoint test, progress,
/// observation, termination, reward, info), resetting when an episode ends.
pub fn quadrotor3d_single(cfg: &EnvConfig, steps: u64) -> Result<Throughput> {
    use crate::env::environment::Environment;
    let mut env = Quadrotor3d::new(cfg)?;
    let mut rng = env_rng(0, 0);
    let pat = patterns(hover_actions(cfg)?);
    env.reset(&mut rng)?;
    let t0 = Instant::now();
    let mut acc = 0.0;
    let mut j = 0;
    for _ in 0..steps {
        j = if j == 6 { 0 } else { j + 1 };
        let s = env.step(black_box(&pat[j]))?;
        acc += s.reward;
        if s.done() {
            env.reset(&mut rng)?;
        }
    }
    black_box(acc);
    Ok(Throughput {
        steps,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// `steps_per_env` vector steps of `n_envs` Quadrotor3d envs on exactly `threads` threads
/// ([`VecEnv::new`]); counts transitions (`n_envs · steps_per_env`).
pub fn quadrotor3d_vec(
    cfg: &EnvConfig,
    n_envs: usize,
    threads: usize,
    steps_per_env: u64,
) -> Result<Throughput> {
    let mut venv = VecEnv::<Quadrotor>::new(cfg, n_envs, 0, threads)?;
    let pat = patterns(hover_actions(cfg)?);
    let mut obs = vec![0.0; n_envs * Quadrotor::OBS_DIM];
    let mut actions = vec![0.0; n_envs * Quadrotor::ACTION_DIM];
    let mut rewards = vec![0.0; n_envs];
    let mut dones = vec![false; n_envs];
    let mut truncated = vec![false; n_envs];
    let mut finished: Vec<EpisodeSummary> = Vec::new();
    venv.reset_all(&mut obs);
    let t0 = Instant::now();
    let mut j = 0;
    for i in 0..steps_per_env {
        for a in actions.chunks_exact_mut(4) {
            j = if j == 6 { 0 } else { j + 1 };
            a.copy_from_slice(&pat[j]);
        }
        venv.step(&actions, &mut obs, &mut rewards, &mut dones, &mut truncated);
        if i % 1024 == 1023 {
            venv.drain_finished(&mut finished);
            finished.clear();
        }
    }
    black_box(&obs);
    Ok(Throughput {
        steps: steps_per_env * n_envs as u64,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The standard set: single env (1 core), then 8 envs on 1 and on 2 threads, on the default
/// Quadrotor3d config. Returns `(label, throughput)` pairs.
pub fn standard(steps: u64) -> Result<Vec<(String, Throughput)>> {
    let cfg = EnvConfig::quadrotor3d();
    // Warm-up (page in, frequency ramp).
    quadrotor3d_single(&cfg, steps / 10)?;
    let mut out = vec![(
        "env      Quadrotor3d single env (Environment::step)  1 thread ".to_string(),
        quadrotor3d_single(&cfg, steps)?,
    )];
    for threads in [1, 2] {
        out.push((
            format!(
                "env      Quadrotor3d 8 envs (VecEnv)                 {threads} thread{}",
                if threads == 1 { " " } else { "s" }
            ),
            quadrotor3d_vec(&cfg, 8, threads, steps / 8)?,
        ));
    }
    Ok(out)
}
