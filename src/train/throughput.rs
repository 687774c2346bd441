//! End-to-end training throughput: environment transitions per second of the PPO loop
//! (acting, environment steps and updates together), for `flyonic bench --what train`.
//!
//! The measured interval covers whole rollouts (`updates × rollout_steps` vector steps, each
//! ending in an update), after a warm-up rollout; periodic evaluation and checkpoint writing are
//! not included (with the paper's schedule they cost < 1 % of the time).

use crate::config::TrainConfig;
use crate::env::choice::EnvChoice;
use crate::train::learner::{Learner, PhaseTimes};
use crate::Result;
use std::time::Instant;

/// What to measure.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchOptions {
    /// The `[env]` table (default: `env = "quadrotor3d"`).
    pub env: toml::Table,
    /// Hidden widths (default the paper's 3D network, [256, 256]).
    pub hidden: Vec<usize>,
    /// Parallel environments (8).
    pub num_envs: usize,
    /// Threads (2).
    pub threads: usize,
    /// Measured rollouts, each followed by its update (3).
    pub updates: usize,
    /// Vector steps per rollout (1024).
    pub rollout_steps: usize,
}

impl Default for BenchOptions {
    fn default() -> Self {
        let mut env = toml::Table::new();
        env.insert("env".into(), toml::Value::String("quadrotor3d".into()));
        BenchOptions {
            env,
            hidden: vec![256, 256],
            num_envs: 8,
            threads: 2,
            updates: 3,
            rollout_steps: 1024,
        }
    }
}

/// Measured throughput.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    /// Environment kind.
    pub env_kind: String,
    /// Observation and action lengths.
    pub dims: (usize, usize),
    /// Network parameters.
    pub params: usize,
    /// Threads used.
    pub threads: usize,
    /// Transitions in the measured interval.
    pub transitions: u64,
    /// Its wall time (in s).
    pub seconds: f64,
    /// `transitions / seconds`.
    pub transitions_per_s: f64,
    /// Time per phase in the measured interval.
    pub times: PhaseTimes,
}

impl std::fmt::Display for BenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = &self.times;
        let total = self.seconds.max(1e-12);
        write!(
            f,
            "train {}: {:.0} transitions/s ({} transitions in {:.2} s; {} params, obs {}, actions {}, {} threads; \
             act {:.0}%, env {:.0}%, update {:.0}%)",
            self.env_kind,
            self.transitions_per_s,
            self.transitions,
            self.seconds,
            self.params,
            self.dims.0,
            self.dims.1,
            self.threads,
            100.0 * t.act.as_secs_f64() / total,
            100.0 * t.env.as_secs_f64() / total,
            100.0 * t.update.as_secs_f64() / total,
        )
    }
}

/// Run the measurement (module docs).
pub fn bench_training(opts: &BenchOptions) -> Result<BenchReport> {
    let mut cfg = TrainConfig {
        env: opts.env.clone(),
        threads: opts.threads,
        ..TrainConfig::default()
    };
    cfg.policy.hidden = opts.hidden.clone();
    cfg.ppo.num_envs = opts.num_envs;
    cfg.ppo.rollout_steps = opts.rollout_steps;
    cfg.validate()?;
    let choice = EnvChoice::parse(&cfg.env)?;
    let mut env = choice.make_vec_env(opts.num_envs, cfg.seed, cfg.threads)?;
    let (od, na) = (env.obs_dim(), env.action_dim());
    let mut learner = Learner::new(&cfg, od, na)?;
    let mut obs = vec![0.0; opts.num_envs * od];
    env.reset_all(&mut obs);
    // Warm-up: one full rollout and its update (page faults, pools, caches).
    while learner.updates < 1 {
        learner.step(env.as_mut(), &mut obs)?;
    }
    learner.times = PhaseTimes::default();
    let (s0, t0) = (learner.step, Instant::now());
    while learner.updates < 1 + opts.updates as u64 {
        learner.step(env.as_mut(), &mut obs)?;
    }
    let seconds = t0.elapsed().as_secs_f64();
    let transitions = (learner.step - s0) * opts.num_envs as u64;
    Ok(BenchReport {
        env_kind: choice.kind_name().into(),
        dims: (od, na),
        params: learner.net.num_params(),
        threads: cfg.threads,
        transitions,
        seconds,
        transitions_per_s: transitions as f64 / seconds,
        times: learner.times,
    })
}

/// Speed of the network passes alone (no environment), single-threaded.
#[derive(Clone, Debug, PartialEq)]
pub struct NetBenchReport {
    /// Parameters of actor + critic.
    pub params: usize,
    /// Acting on 8 observations (normalise, actor forward, sample, log-prob) (in µs).
    pub act_8_us: f64,
    /// PPO loss and gradient (actor and critic, forward and backward) for 2048 rows (in ms).
    pub loss_grad_2048_ms: f64,
    /// Its arithmetic rate (2 flops per multiply-add of the GEMMs) (in GFLOP/s).
    pub loss_grad_gflops: f64,
    /// One ADAM step over all parameters (in µs).
    pub adam_us: f64,
}

impl std::fmt::Display for NetBenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "networks ({} params, 1 thread): act on 8 envs {:.1} µs; loss+gradient on 2048 rows {:.2} ms \
             ({:.1} GFLOP/s); ADAM step {:.0} µs",
            self.params, self.act_8_us, self.loss_grad_2048_ms, self.loss_grad_gflops, self.adam_us
        )
    }
}

/// Time the network passes for an `obs_dim → hidden → action_dim` actor-critic.
pub fn bench_networks(obs_dim: usize, action_dim: usize, hidden: &[usize]) -> Result<NetBenchReport> {
    use crate::policy::{Acting, ActionSquash, ActorCritic, Adam};
    use crate::train::ppo::{loss_and_grad, Batch, LossParams, LossWorkspace};
    use rand::Rng;
    let mut cfg = TrainConfig::default();
    cfg.policy.hidden = hidden.to_vec();
    let net = ActorCritic::<f32>::new(
        &cfg.network_spec(obs_dim, action_dim),
        &mut crate::policy::streams::stream(1, 0),
    )?;
    let mut rng = crate::policy::streams::stream(2, 0);
    let rows = 2048;
    let obs: Vec<f64> = (0..rows * obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut acting = Acting::new(&net, 8);
    let mut actions = vec![0.0; 8 * action_dim];
    let reps = 2000;
    let t = Instant::now();
    for _ in 0..reps {
        acting.act(
            &net,
            None,
            &ActionSquash::None,
            &obs[..8 * obs_dim],
            8,
            false,
            &mut rng,
            &mut actions,
        );
    }
    let act_8_us = t.elapsed().as_secs_f64() * 1e6 / reps as f64;

    let x: Vec<f32> = obs.iter().map(|&v| v as f32).collect();
    let a: Vec<f32> = (0..rows * action_dim)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let lp: Vec<f32> = (0..rows).map(|_| rng.random_range(-5.0..-1.0)).collect();
    let adv: Vec<f32> = (0..rows).map(|_| rng.random_range(-1.0..1.0)).collect();
    let batch = Batch {
        obs: &x,
        critic_obs: &x,
        actions: &a,
        old_log_probs: &lp,
        advantages: &adv,
        returns: &adv,
        old_values: &adv,
        len: rows,
    };
    let hp = LossParams::from_config(&cfg);
    let mut ws = LossWorkspace::new(&net, rows);
    let mut g = vec![0.0f32; net.num_params()];
    loss_and_grad(&net, &batch, rows, &hp, &mut ws, &mut g);
    let reps = 20;
    let t = Instant::now();
    for _ in 0..reps {
        loss_and_grad(&net, &batch, rows, &hp, &mut ws, &mut g);
    }
    let lg = t.elapsed().as_secs_f64() / reps as f64;
    // Multiply-adds per row: forward Σ in·out over both nets, backward twice that minus the
    // input gradient of each first layer.
    let macs: usize = [net.actor(), net.critic()]
        .iter()
        .map(|m| {
            let f: usize = m.layers().iter().map(|l| l.in_dim * l.out_dim).sum();
            3 * f - m.layers()[0].in_dim * m.layers()[0].out_dim
        })
        .sum();
    let mut adam = Adam::<f32>::new(net.num_params(), 1e-4, 0.9, 0.999, 1e-8);
    let mut p = net.params.clone();
    let t = Instant::now();
    for _ in 0..100 {
        adam.step(&mut p, &g);
    }
    Ok(NetBenchReport {
        params: net.num_params(),
        act_8_us,
        loss_grad_2048_ms: lg * 1e3,
        loss_grad_gflops: 2.0 * (macs * rows) as f64 / lg / 1e9,
        adam_us: t.elapsed().as_secs_f64() * 1e6 / 100.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_benchmark_runs() {
        let mut env = toml::Table::new();
        env.insert("env".into(), "point_mass".into());
        let r = bench_training(&BenchOptions {
            env,
            hidden: vec![16],
            updates: 1,
            rollout_steps: 32,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(r.transitions, 32 * 8);
        assert!(r.transitions_per_s > 0.0 && r.to_string().contains("point_mass"));
    }

    /// `cargo test --release --lib bench_probe -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn bench_probe() {
        println!("{}", bench_networks(21, 4, &[256, 256]).unwrap());
        println!("{}", bench_networks(11, 2, &[128, 128]).unwrap());
        for threads in [1, 2] {
            let r = bench_training(&BenchOptions {
                threads,
                ..Default::default()
            })
            .unwrap();
            println!("{r}");
        }
    }
}
