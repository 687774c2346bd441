//! The paper's evaluation protocol (docs/training.md, Evaluation protocol) on a fixed, seeded test set.
//!
//! `K` test episodes are shared out over the `N` envs of a freshly built vector env: env `i` flies
//! its first `q_i = ⌊K/N⌋ + [i < K mod N]` episodes (further episodes it starts are ignored).
//! Which courses are flown therefore depends only on the env seed, not on the policy or on episode
//! lengths, and every evaluation of a run sees the same courses; with a fixed action-noise seed
//! it also sees the same noise. Per evaluation:
//!
//! * `success_rate` = successes / K (success = every waypoint reached in order);
//! * `avg_velocity` = mean over successes of `norm_way / t_end`;
//! * `avg_completion_time` = mean over successes of `t_end`; `best_completion_time` = their
//!   minimum (both NaN without a success);
//! * `mean_return` = mean episode return over all K; `mean_length` = mean steps.
//!
//! Sums run env by env, episode by episode, so the numbers are bit-reproducible.

use crate::checkpoint::LoadedPolicy;
use crate::env::choice::EnvChoice;
use crate::env::{EpisodeSummary, VecEnvironment};
use crate::plan::gap::{self, Gaps};
use crate::policy::Policy;
use crate::{Error, Result};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::path::Path;

/// The metrics of one evaluation (field names as in `flyonic eval --json`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EvalMetrics {
    /// Test episodes K.
    pub episodes: usize,
    /// Fraction of successful episodes.
    pub success_rate: f64,
    /// Mean `norm_way / t_end` over successes (in m/s) (NaN if none).
    pub avg_velocity: f64,
    /// Mean `t_end` over successes (in s) (NaN if none).
    pub avg_completion_time: f64,
    /// Smallest `t_end` over successes (in s) (NaN if none).
    pub best_completion_time: f64,
    /// Mean episode return.
    pub mean_return: f64,
    /// Mean episode length (in steps).
    pub mean_length: f64,
}

impl EvalMetrics {
    /// The metrics as numbers in the order of `eval.csv`'s columns after `step` and
    /// `transitions`: episodes, success rate, average velocity, average and best completion time,
    /// mean return, mean length.
    pub fn to_array(&self) -> [f64; 7] {
        [
            self.episodes as f64,
            self.success_rate,
            self.avg_velocity,
            self.avg_completion_time,
            self.best_completion_time,
            self.mean_return,
            self.mean_length,
        ]
    }

    /// The inverse of [`EvalMetrics::to_array`].
    pub fn from_array(a: &[f64; 7]) -> Self {
        EvalMetrics {
            episodes: a[0] as usize,
            success_rate: a[1],
            avg_velocity: a[2],
            avg_completion_time: a[3],
            best_completion_time: a[4],
            mean_return: a[5],
            mean_length: a[6],
        }
    }

    /// Metrics of the given episodes (in a fixed order).
    pub fn from_episodes(eps: &[EpisodeSummary]) -> Self {
        let k = eps.len();
        let succ: Vec<&EpisodeSummary> = eps.iter().filter(|e| e.success).collect();
        let ns = succ.len();
        let mean = |s: f64, n: usize| if n == 0 { f64::NAN } else { s / n as f64 };
        EvalMetrics {
            episodes: k,
            success_rate: mean(ns as f64, k),
            avg_velocity: mean(succ.iter().map(|e| e.path_length / e.t_end).sum(), ns),
            avg_completion_time: mean(succ.iter().map(|e| e.t_end).sum(), ns),
            best_completion_time: succ.iter().map(|e| e.t_end).reduce(f64::min).unwrap_or(f64::NAN),
            mean_return: mean(eps.iter().map(|e| e.episode_return).sum(), k),
            mean_length: mean(eps.iter().map(|e| e.length as f64).sum(), k),
        }
    }
}

/// How many of `eps` ended for each reason (`success`, `crashed`, `off_path`, `time_limit`, …;
/// `end_reasons` of `flyonic eval --json` and of Python's `evaluate`), or `None` if an episode has
/// no reason (a summary built outside the envs).
pub fn end_reason_counts(eps: &[EpisodeSummary]) -> Option<std::collections::BTreeMap<&'static str, usize>> {
    let mut counts = std::collections::BTreeMap::new();
    for e in eps {
        *counts.entry(e.end_reason?.name()).or_insert(0) += 1;
    }
    Some(counts)
}

/// The keys of the trained env that an evaluation on another kind keeps: the reward phase and the
/// observation layout the policy reads.
pub const KEPT_FOR_KIND: [&str; 4] = ["phase", "final_lookahead", "lookahead_targets", "velocity_frame"];

/// The `[env]` table for evaluating a policy trained with the table `trained` on the env kind
/// `kind`: `trained` itself for its own kind, otherwise `{ env = kind }` with the trained
/// [`KEPT_FOR_KIND`] keys kept (except for the point mass, which has none).
pub fn env_table_for_kind(trained: &toml::Table, kind: &str) -> toml::Table {
    if Some(kind) == trained.get("env").and_then(|v| v.as_str()) {
        return trained.clone();
    }
    let mut t = toml::Table::new();
    t.insert("env".into(), toml::Value::String(kind.into()));
    if kind != "point_mass" {
        for key in KEPT_FOR_KIND {
            if let Some(v) = trained.get(key) {
                t.insert(key.into(), v.clone());
            }
        }
    }
    t
}

/// Read an env TOML file (the keys of a config's `[env]` table, at the top level; a regular file
/// of at most [`crate::io::MAX_CONFIG_BYTES`]).
pub fn read_env_table(path: &Path) -> Result<toml::Table> {
    let text = crate::io::read_config_text(path)?;
    toml::from_str(&text).map_err(|err| Error::Parse {
        path: path.into(),
        message: err.to_string(),
    })
}

/// Check that the policy loaded from `path` fits env `choice` with `obs_dim` observations and
/// `action_dim` actions, and that the env shows as many targets ahead as the policy was trained
/// with (`lookahead_targets`: the same entries mean something else otherwise); the error names both.
pub fn check_policy_fits(
    loaded: &LoadedPolicy,
    path: &Path,
    choice: &EnvChoice,
    obs_dim: usize,
    action_dim: usize,
) -> Result<()> {
    let p = &loaded.policy;
    if (obs_dim, action_dim) != (p.obs_dim(), p.action_dim()) {
        return Err(Error::Other(format!(
            "{}: trained for env `{}` (observations {}, actions {}); env `{}` has observations {obs_dim}, actions {action_dim}",
            path.display(),
            loaded.env_kind,
            p.obs_dim(),
            p.action_dim(),
            choice.kind_name(),
        )));
    }
    check_layout_fits(loaded, path, choice)
}

/// Check that env `choice` has the observation layout the policy loaded from `path` was trained
/// with: as many targets ahead (`lookahead_targets`) and the same `velocity_frame` (the same
/// entries mean something else otherwise).
pub fn check_layout_fits(loaded: &LoadedPolicy, path: &Path, choice: &EnvChoice) -> Result<()> {
    let env = loaded.config.trained_env()?;
    crate::env::observation::check_velocity_frame(
        env.velocity_frame(),
        choice.velocity_frame(),
        &path.display().to_string(),
    )?;
    let trained = env.lookahead_targets();
    if trained != choice.lookahead_targets() {
        return Err(Error::invalid(
            "env.lookahead_targets",
            choice.lookahead_targets(),
            format!("{} was trained with {trained}: set it in the env", path.display()),
        ));
    }
    Ok(())
}

/// The largest number of test episodes one evaluation may fly (every episode's summary is kept:
/// under 1 GB at this limit).
pub const MAX_EPISODES: usize = 10_000_000;

/// Check a test-episode count against `1..=MAX_EPISODES`, naming it `field` in the error.
pub fn check_episodes(field: &str, episodes: usize) -> Result<()> {
    if (1..=MAX_EPISODES).contains(&episodes) {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            episodes,
            format!("must be 1 to {MAX_EPISODES}"),
        ))
    }
}

/// Fly `episodes` test episodes (module docs) with a trained policy and return their summaries,
/// env by env: [`run_actor_episodes`] with `policy.act`.
pub fn run_episodes(
    policy: &mut Policy,
    env: &mut dyn VecEnvironment,
    episodes: usize,
    deterministic: bool,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<EpisodeSummary>> {
    let (od, na) = (env.obs_dim(), env.action_dim());
    if od != policy.obs_dim() || na != policy.action_dim() {
        return Err(Error::Other(format!(
            "the policy expects observations of {} and actions of {}, the environment has {od} and {na}",
            policy.obs_dim(),
            policy.action_dim()
        )));
    }
    run_actor_episodes(env, episodes, |obs, n, actions| {
        policy.act(obs, n, deterministic, rng, actions);
        Ok(())
    })
}

/// Fly `episodes` test episodes (module docs) with any actor and return their summaries, env by
/// env. `act(obs, n, actions)` gets the `n × obs_dim` observations of all `n` envs (row-major)
/// and writes their `n × action_dim` actions; an error it returns ends the evaluation. Every
/// buffer is allocated before the first step, so the loop itself allocates nothing (beyond what
/// `act` does). `episodes` must be 1 to [`MAX_EPISODES`]. When the env reports
/// [`VecEnvironment::stop_requested`] (checked once per vector step, one atomic load) the loop
/// ends at once with the episodes so far, fewer than `episodes`: the caller discards them.
pub fn run_actor_episodes<F>(
    env: &mut dyn VecEnvironment,
    episodes: usize,
    mut act: F,
) -> Result<Vec<EpisodeSummary>>
where
    F: FnMut(&[f64], usize, &mut [f64]) -> Result<()>,
{
    check_episodes("episodes", episodes)?;
    let n = env.num_envs();
    let (od, na) = (env.obs_dim(), env.action_dim());
    let quota: Vec<usize> = (0..n)
        .map(|i| episodes / n + usize::from(i < episodes % n))
        .collect();
    let mut per_env: Vec<Vec<EpisodeSummary>> = quota.iter().map(|&q| Vec::with_capacity(q)).collect();
    let mut obs = vec![0.0; n * od];
    let mut actions = vec![0.0; n * na];
    let (mut rewards, mut dones, mut truncated) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut finished = Vec::with_capacity(n);
    env.reset_all(&mut obs);
    let mut remaining: usize = episodes;
    let mut steps: u64 = 0;
    while remaining > 0 {
        act(&obs, n, &mut actions)?;
        env.step(&actions, &mut obs, &mut rewards, &mut dones, &mut truncated);
        finished.clear();
        env.drain_finished(&mut finished);
        let mut it = finished.iter();
        for i in (0..n).filter(|&i| dones[i]) {
            let s = it
                .next()
                .ok_or_else(|| Error::Other("environment reported done without an episode summary".into()))?;
            if per_env[i].len() < quota[i] {
                per_env[i].push(*s);
                remaining -= 1;
            }
        }
        if env.stop_requested() {
            break;
        }
        steps += 1;
        if steps > 100_000_000 {
            return Err(Error::Other(
                "evaluation did not finish within 1e8 vector steps".into(),
            ));
        }
    }
    Ok(per_env.into_iter().flatten().collect())
}

/// [`run_episodes`] then [`EvalMetrics::from_episodes`].
pub fn evaluate(
    policy: &mut Policy,
    env: &mut dyn VecEnvironment,
    episodes: usize,
    deterministic: bool,
    rng: &mut ChaCha8Rng,
) -> Result<EvalMetrics> {
    Ok(EvalMetrics::from_episodes(&run_episodes(
        policy,
        env,
        episodes,
        deterministic,
        rng,
    )?))
}

/// The optimality gap (docs/planning.md) of the flight episodes `eps`: their courses are the
/// `given` ones (`--trajectories`, flown env by env) or drawn again from the seeded env streams.
/// The courses are planned on every core ([`gap::gaps`], [`gap::every_core`]).
pub fn optimality_gap(
    choice: &EnvChoice,
    given: Option<&[Vec<[f64; 3]>]>,
    n_envs: usize,
    seed: u64,
    eps: &[EpisodeSummary],
) -> Result<Option<Gaps>> {
    // The reference is the nominal vehicle's: with randomised mass, thrust or gravity it is not
    // one for the drawn vehicles, so no gap is reported (motor lag, delay and noise only slow the
    // vehicle down and keep it valid).
    let EnvChoice::Flight(cfg) = choice else {
        return Ok(None);
    };
    if eps.iter().any(|e| e.drawn.is_some()) {
        return Ok(None);
    }
    let courses = match given {
        Some(c) => gap::given_course_order(c.len(), n_envs)
            .into_iter()
            .map(|i| c[i].iter().map(|p| crate::Vec3::from(*p)).collect())
            .collect(),
        None => gap::episode_courses(cfg, n_envs, seed, eps.len())?,
    };
    gap::gaps(cfg, &courses, eps, gap::every_core()).map(Some)
}

/// The optimality gap of an evaluation of the `given` courses against given reference times
/// (`flyonic eval --reference`): `references[i]` is course i's (none: its successes get no gap).
pub fn optimality_gap_given(
    given: &[Vec<[f64; 3]>],
    references: &[Option<f64>],
    n_envs: usize,
    eps: &[EpisodeSummary],
) -> Result<Gaps> {
    let v = |c: &[[f64; 3]]| c.iter().map(|p| crate::Vec3::from(*p)).collect::<Vec<_>>();
    let courses: Vec<_> = gap::given_course_order(given.len(), n_envs)
        .into_iter()
        .map(|i| v(&given[i]))
        .collect();
    let pairs: Vec<_> = given
        .iter()
        .zip(references)
        .filter_map(|(c, t)| t.map(|t| (v(c), t)))
        .collect();
    gap::gaps_given(&courses, eps, &pairs)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(success: bool, t: f64, len: f64, ret: f64) -> EpisodeSummary {
        EpisodeSummary {
            success,
            t_end: t,
            path_length: len,
            episode_return: ret,
            length: 10,
            ..Default::default()
        }
    }

    #[test]
    fn metrics_by_hand() {
        // Successes: 10 m in 4 s (2.5 m/s) and 6 m in 2 s (3 m/s); one failure.
        let m = EvalMetrics::from_episodes(&[
            ep(true, 4.0, 10.0, 1.0),
            ep(false, 9.0, 5.0, -2.0),
            ep(true, 2.0, 6.0, 4.0),
        ]);
        assert_eq!(m.episodes, 3);
        assert!((m.success_rate - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(
            (m.avg_velocity, m.avg_completion_time, m.best_completion_time),
            (2.75, 3.0, 2.0)
        );
        assert_eq!(m.mean_return, 1.0);
        let none = EvalMetrics::from_episodes(&[ep(false, 1.0, 1.0, 0.5)]);
        assert!(none.avg_velocity.is_nan() && none.best_completion_time.is_nan() && none.success_rate == 0.0);
    }

    #[test]
    fn episode_counts_outside_the_limit_are_refused_before_anything_is_allocated() {
        use crate::env::vec::point_mass::{PointMassConfig, PointMassVec};
        let mut env = PointMassVec::new(&PointMassConfig::default(), 4, 1);
        for k in [0, MAX_EPISODES + 1, usize::MAX] {
            let e = run_actor_episodes(&mut env, k, |_, _, _| Ok(()))
                .unwrap_err()
                .to_string();
            assert!(e.contains("episodes") && e.contains(&k.to_string()) && e.contains("1 to 10000000"));
        }
        assert!(
            check_episodes("--episodes", 1).is_ok() && check_episodes("--episodes", MAX_EPISODES).is_ok()
        );
    }

    /// A closure that forwards to the policy measures exactly what the policy does, and an error
    /// the actor returns ends the evaluation with that error.
    #[test]
    fn a_closure_actor_is_measured_like_the_policy() {
        use crate::env::vec::point_mass::{PointMassConfig, PointMassVec};
        use crate::policy::{ActionSquash, Activation, ActorCritic, ActorCriticSpec, LogStdMode};
        use rand::SeedableRng;
        let env = || PointMassVec::new(&PointMassConfig::default(), 3, 11);
        let mut e = env();
        let spec = ActorCriticSpec {
            obs_dim: e.obs_dim(),
            action_dim: e.action_dim(),
            hidden: vec![8],
            activation: Activation::Tanh,
            log_std: LogStdMode::StateDependent,
            log_std_init: 0.0,
            critic_extra: 0,
        };
        let net = ActorCritic::<f32>::new(&spec, &mut ChaCha8Rng::seed_from_u64(2)).unwrap();
        let mut policy = Policy::new(net, None, ActionSquash::None);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let direct = run_episodes(&mut policy, &mut e, 10, false, &mut rng).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut calls = 0;
        let via = run_actor_episodes(&mut env(), 10, |obs, n, a| {
            calls += 1;
            policy.act(obs, n, false, &mut rng, a);
            Ok(())
        })
        .unwrap();
        assert_eq!(direct, via);
        assert!(calls > 0);
        let err = run_actor_episodes(&mut env(), 10, |_, _, _| Err(Error::Other("stop here".into())));
        assert_eq!(err.unwrap_err().to_string(), "stop here");
    }
}
