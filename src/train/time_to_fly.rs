//! Time to fly: how many transitions, CPU-seconds and wall seconds a training recipe needs until
//! its policy flies the test courses (`flyonic bench time-to-fly`, docs/performance.md).
//!
//! For each seed the recipe runs as `flyonic train` would run it (its own evaluation cadence,
//! courses and checkpoints, all paid for). Whenever a periodic evaluation reaches the target
//! success rate, the policy it measured is confirmed on the run's test set under the paper's
//! protocol (`eval.episodes` courses of `eval.seed`, as `flyonic eval CHECKPOINT` flies them; with
//! a curriculum, the last phase's evaluation env), once with stochastic actions and once
//! deterministically. The seed has flown when both reach the target; otherwise training goes on.
//! A seed whose process CPU time passes the cap stops there, "not reached", with the best success
//! rate its periodic evaluations saw.
//!
//! CPU time is the process's user + system time ([`process_cpu_seconds`], every thread,
//! evaluations, confirmations and checkpoints included), so the seeds run one after the other in
//! one process and each is charged the difference.

use crate::config::plan::RunPlan;
use crate::config::TrainConfig;
use crate::env::choice::EnvChoice;
use crate::eval::protocol::{evaluate, EvalMetrics};
use crate::policy::streams::{stream, STREAM_EVAL};
use crate::policy::Policy;
use crate::train::{train, TrainObserver, TrainOptions};
use crate::{Error, Result};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The quick default of `flyonic train` before issue #29 (the improved 3D slow-phase recipe of
/// `results/quadrotor3d_slow_improved`, evaluated every 50 k vector steps): the baseline that
/// `flyonic bench time-to-fly --baseline` runs beside the current one.
pub const BASELINE_TOML: &str = include_str!("time_to_fly_baseline.toml");

/// The baseline recipe ([`BASELINE_TOML`]).
pub fn baseline_config() -> Result<TrainConfig> {
    TrainConfig::from_toml_str(
        BASELINE_TOML,
        std::path::Path::new("<built-in time-to-fly baseline>"),
    )
}

/// User + system CPU time of this process so far (in s), every thread included.
pub fn process_cpu_seconds() -> f64 {
    // SAFETY: getrusage writes into the zeroed struct it is given and reads nothing else.
    let usage = unsafe {
        let mut u: libc::rusage = std::mem::zeroed();
        libc::getrusage(libc::RUSAGE_SELF, &mut u);
        u
    };
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    secs(usage.ru_utime) + secs(usage.ru_stime)
}

/// What to run.
#[derive(Clone, Debug)]
pub struct TimeToFlyOptions {
    /// The success rate to reach, in (0, 1].
    pub target: f64,
    /// CPU-seconds after which a seed stops as "not reached" (> 0).
    pub cap_cpu_s: f64,
    /// Where each seed's run is written (one subdirectory per seed; it must not hold a run).
    pub out_dir: PathBuf,
}

impl TimeToFlyOptions {
    /// Check the target and the cap, naming the flags.
    pub fn validate(&self) -> Result<()> {
        if !(self.target > 0.0 && self.target <= 1.0) {
            return Err(Error::invalid("--target", self.target, "must be in (0, 1]"));
        }
        if !(self.cap_cpu_s > 0.0 && self.cap_cpu_s.is_finite()) {
            return Err(Error::invalid(
                "--cap-cpu-s",
                self.cap_cpu_s,
                "must be a positive number of CPU-seconds",
            ));
        }
        Ok(())
    }
}

/// The confirmed hit of a seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Vector step of the evaluation that reached the target.
    pub step: u64,
    /// The confirmation with stochastic actions (the paper's protocol).
    pub stochastic: EvalMetrics,
    /// The confirmation with the mean action.
    pub deterministic: EvalMetrics,
}

/// One seed's result.
#[derive(Clone, Debug, PartialEq)]
pub struct SeedResult {
    /// The seed.
    pub seed: u64,
    /// The confirmed hit, or `None` if the target was not reached within the cap (or the run's
    /// `train.total_steps`).
    pub hit: Option<Hit>,
    /// Transitions trained until the hit or the stop.
    pub transitions: u64,
    /// CPU-seconds of the process until then (evaluations and confirmations included).
    pub cpu_s: f64,
    /// Wall seconds until then.
    pub wall_s: f64,
    /// The best success rate of the periodic evaluations.
    pub best_rate: f64,
    /// Periodic evaluations made.
    pub evaluations: u32,
    /// Confirmations flown (pairs of stochastic and deterministic evaluations).
    pub confirmations: u32,
}

/// Watches a run: confirms evaluations that reach the target, stops at a confirmed hit or at the
/// CPU cap.
struct Watch<'a> {
    target: f64,
    cpu_limit: f64,
    stop: Arc<AtomicBool>,
    confirm: &'a TestSet,
    num_envs: u64,
    result: SeedResult,
    cpu0: f64,
    wall0: Instant,
    progress: &'a mut dyn FnMut(&str),
}

/// The courses of the confirmation: the evaluation env of the run's last phase, its seed, size and
/// layout.
struct TestSet {
    env: EnvChoice,
    num_envs: usize,
    episodes: usize,
    seed: u64,
    threads: usize,
}

impl TestSet {
    fn of(cfg: &TrainConfig) -> Result<Self> {
        let plan = RunPlan::resolve(cfg)?;
        let last = plan.last();
        Ok(TestSet {
            env: last.eval_env.clone(),
            num_envs: last.config.ppo.num_envs,
            episodes: last.config.eval.episodes,
            seed: last.config.eval.seed,
            threads: last.config.threads,
        })
    }

    fn fly(&self, policy: &mut Policy, deterministic: bool) -> Result<EvalMetrics> {
        let mut env = self.env.make_vec_env(self.num_envs, self.seed, self.threads)?;
        let mut rng = stream(self.seed, STREAM_EVAL);
        evaluate(policy, env.as_mut(), self.episodes, deterministic, &mut rng)
    }
}

impl Watch<'_> {
    fn mark(&mut self, step: u64) {
        self.result.transitions = step * self.num_envs;
        self.result.cpu_s = process_cpu_seconds() - self.cpu0;
        self.result.wall_s = self.wall0.elapsed().as_secs_f64();
    }
}

impl TrainObserver for Watch<'_> {
    fn on_progress(&mut self, step: u64) {
        if process_cpu_seconds() > self.cpu_limit {
            self.mark(step);
            self.stop.store(true, Ordering::SeqCst);
        }
    }

    fn on_eval_policy(&mut self, step: u64, m: &EvalMetrics, policy: &mut Policy) -> Result<()> {
        self.result.evaluations += 1;
        self.result.best_rate = self.result.best_rate.max(m.success_rate);
        self.mark(step);
        let over = process_cpu_seconds() > self.cpu_limit;
        if m.success_rate >= self.target && !over {
            self.result.confirmations += 1;
            let stochastic = self.confirm.fly(policy, false)?;
            let deterministic = self.confirm.fly(policy, true)?;
            self.mark(step);
            (self.progress)(&format!(
                "seed {}: {:.1} % at {} transitions; confirmed {:.1} % stochastic, {:.1} % deterministic",
                self.result.seed,
                100.0 * m.success_rate,
                self.result.transitions,
                100.0 * stochastic.success_rate,
                100.0 * deterministic.success_rate
            ));
            if stochastic.success_rate >= self.target && deterministic.success_rate >= self.target {
                self.result.hit = Some(Hit {
                    step,
                    stochastic,
                    deterministic,
                });
                self.stop.store(true, Ordering::SeqCst);
            }
        }
        if over || process_cpu_seconds() > self.cpu_limit {
            self.stop.store(true, Ordering::SeqCst);
        }
        Ok(())
    }
}

/// Train `cfg` with `seed` into `opts.out_dir/seed_<seed>` until its policy is confirmed at the
/// target or the CPU cap is spent (module docs). `progress` hears of every confirmation.
pub fn time_to_fly(
    cfg: &TrainConfig,
    seed: u64,
    opts: &TimeToFlyOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<SeedResult> {
    opts.validate()?;
    let mut cfg = cfg.clone();
    cfg.seed = seed;
    if cfg.eval.every == 0 {
        return Err(Error::invalid(
            "eval.every",
            0,
            "must be > 0: time-to-fly stops at a periodic evaluation",
        ));
    }
    let confirm = TestSet::of(&cfg)?;
    let stop = Arc::new(AtomicBool::new(false));
    let train_opts = TrainOptions {
        out_dir: opts.out_dir.join(format!("seed_{seed}")),
        stop: Some(stop.clone()),
        ..Default::default()
    };
    let cpu0 = process_cpu_seconds();
    let mut watch = Watch {
        target: opts.target,
        cpu_limit: cpu0 + opts.cap_cpu_s,
        stop,
        confirm: &confirm,
        num_envs: cfg.ppo.num_envs as u64,
        result: SeedResult {
            seed,
            hit: None,
            transitions: 0,
            cpu_s: 0.0,
            wall_s: 0.0,
            best_rate: 0.0,
            evaluations: 0,
            confirmations: 0,
        },
        cpu0,
        wall0: Instant::now(),
        progress,
    };
    let summary = train(&cfg, &train_opts, &mut watch)?;
    if watch.result.hit.is_none() && !summary.stopped {
        // The schedule ended before the cap.
        watch.mark(summary.steps);
    }
    Ok(watch.result)
}

/// The median of `xs` (NaN if empty).
pub fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n => (v[(n - 1) / 2] + v[n / 2]) / 2.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn point_mass() -> TrainConfig {
        TrainConfig::from_toml_str(
            r#"
seed = 1
threads = 1
[env]
env = "point_mass"
[policy]
hidden = [32, 32]
[ppo]
lr = 3e-3
num_envs = 8
rollout_steps = 64
[train]
total_steps = 20_000
checkpoint_every = 20_000
[eval]
every = 512
episodes = 16
"#,
            Path::new("point_mass.toml"),
        )
        .unwrap()
    }

    #[test]
    fn a_point_mass_reaches_a_loose_target_and_the_hit_is_confirmed() {
        let dir = std::env::temp_dir().join(format!("flyonic-ttf-test-{}", std::process::id()));
        let opts = TimeToFlyOptions {
            target: 0.5,
            cap_cpu_s: 60.0,
            out_dir: dir.clone(),
        };
        let mut heard = Vec::new();
        let r = time_to_fly(&point_mass(), 3, &opts, &mut |m| heard.push(m.to_string())).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let hit = r.hit.expect("the point mass reaches 50 %");
        assert!(hit.stochastic.success_rate >= 0.5 && hit.deterministic.success_rate >= 0.5);
        assert_eq!((hit.stochastic.episodes, r.seed), (16, 3));
        assert_eq!(r.transitions, hit.step * 8);
        assert!(r.cpu_s > 0.0 && r.wall_s > 0.0 && r.best_rate >= 0.5);
        assert!(r.confirmations >= 1 && heard.len() == r.confirmations as usize);
    }

    #[test]
    fn bad_options_name_the_flag() {
        let mut opts = TimeToFlyOptions {
            target: 1.5,
            cap_cpu_s: 1.0,
            out_dir: PathBuf::from("unused"),
        };
        let e = time_to_fly(&point_mass(), 1, &opts, &mut |_| {}).unwrap_err();
        assert!(e.to_string().contains("--target"), "{e}");
        opts.target = 0.9;
        opts.cap_cpu_s = f64::NAN;
        let e = opts.validate().unwrap_err();
        assert!(e.to_string().contains("--cap-cpu-s"), "{e}");
        let mut cfg = point_mass();
        cfg.eval.every = 0;
        opts.cap_cpu_s = 1.0;
        let e = time_to_fly(&cfg, 1, &opts, &mut |_| {}).unwrap_err();
        assert!(e.to_string().contains("eval.every"), "{e}");
    }

    #[test]
    fn the_baseline_is_the_old_quick_default_and_the_median_is_the_middle() {
        let b = baseline_config().unwrap();
        assert_eq!(
            (b.ppo.num_envs, b.ppo.rollout_steps, b.eval.every),
            (8, 1024, 50_000)
        );
        assert_eq!(b.policy.hidden, vec![256, 256]);
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}
