//! A tiny deterministic stand-in environment: a point mass in `dim` dimensions that must reach a
//! target. It lets the trainer be tested (learning, determinism, resume) in seconds without the
//! flight environments, and measures the learner's own speed in benchmarks.
//!
//! Episode: start `x = 0`, target `g ~ U(−range, range)^dim` (redrawn while `‖g‖ < 2·tolerance`),
//! step `x ← x + Δt·clamp(a, −1, 1)`, reward `d_prev − d + [d < tolerance]` with `d = ‖g − x‖`.
//! Success (terminated) when `d < tolerance`; truncated after `max_steps`. Observation
//! `[g − x, x, 0 × obs_pad]`. A non-finite action ends the episode (reward 0). Env `i` draws its
//! targets from stream `i` of `ChaCha8Rng::seed_from_u64(seed)`.
//!
//! TOML (`[env]` of a training config): `env = "point_mass"`, `dim` (1–4, default 1), `obs_pad`
//! (0–4096, default 0), `max_steps` (1–1 000 000, default 40), `tolerance` (> 0, default 0.1), `dt`
//! (> 0, default 0.1), `range` (4·tolerance to 1e6, default 1.0).

use crate::env::vec::autoreset::{step_all, Member, Out, Stepped};
use crate::env::vec::waypoint::AutoReset;
use crate::env::{EndReason, EpisodeSummary, VecEnvironment};
use crate::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Largest `max_steps` (an episode must end in bounded time).
pub const MAX_STEPS: usize = 1_000_000;
/// Largest `range`.
pub const MAX_RANGE: f64 = 1e6;

/// Settings of the point-mass task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PointMassConfig {
    /// Always `"point_mass"`.
    pub env: String,
    /// Dimensions (= action length).
    pub dim: usize,
    /// Zero entries appended to the observation (to mimic a larger observation in benchmarks).
    pub obs_pad: usize,
    /// Steps before truncation.
    pub max_steps: usize,
    /// Success radius.
    pub tolerance: f64,
    /// Time step (also the largest move per step).
    pub dt: f64,
    /// Target coordinates are drawn from `U(−range, range)`.
    pub range: f64,
}

impl Default for PointMassConfig {
    fn default() -> Self {
        PointMassConfig {
            env: "point_mass".into(),
            dim: 1,
            obs_pad: 0,
            max_steps: 40,
            tolerance: 0.1,
            dt: 0.1,
            range: 1.0,
        }
    }
}

impl PointMassConfig {
    /// Parse the `[env]` table.
    pub fn from_table(t: &toml::Table) -> Result<Self> {
        let c: PointMassConfig = toml::Value::Table(t.clone())
            .try_into()
            .map_err(|e: toml::de::Error| Error::Parse {
                path: "[env] (point_mass)".into(),
                message: e.to_string(),
            })?;
        c.validate()?;
        Ok(c)
    }

    /// Check every value; errors name the field, the value and the allowed range.
    pub fn validate(&self) -> Result<()> {
        let c = self;
        if !(1..=4).contains(&c.dim) {
            return Err(Error::invalid("env.dim", c.dim, "must be in 1..=4"));
        }
        if c.obs_pad > 4096 {
            return Err(Error::invalid("env.obs_pad", c.obs_pad, "must be in 0..=4096"));
        }
        if !(1..=MAX_STEPS).contains(&c.max_steps) {
            return Err(Error::invalid(
                "env.max_steps",
                c.max_steps,
                format!("must be in 1..={MAX_STEPS}"),
            ));
        }
        for (f, v) in [
            ("env.tolerance", c.tolerance),
            ("env.dt", c.dt),
            ("env.range", c.range),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(f, v, "must be a finite number > 0"));
            }
        }
        if c.range > MAX_RANGE {
            return Err(Error::invalid(
                "env.range",
                format!("{:?}", c.range),
                format!("must be ≤ {MAX_RANGE:e} (targets are drawn from U(−range, range))"),
            ));
        }
        // A draw is kept when ‖g‖ ≥ 2·tolerance, which holds at least whenever |g₁| ≥ 2·tolerance:
        // probability 1 − 2·tolerance/range ≥ ½ for range ≥ 4·tolerance, so the redraw loop ends
        // after two draws on average (at range = 2·tolerance in one dimension it never would).
        if c.range < 4.0 * c.tolerance {
            return Err(Error::invalid(
                "env.range",
                c.range,
                format!(
                    "must be ≥ 4·tolerance = {} (targets closer than 2·tolerance are redrawn)",
                    4.0 * c.tolerance
                ),
            ));
        }
        Ok(())
    }

    /// Observation length `2·dim + obs_pad`.
    pub fn obs_dim(&self) -> usize {
        2 * self.dim + self.obs_pad
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Mass {
    x: Vec<f64>,
    goal: Vec<f64>,
    steps: usize,
    ret: f64,
    d0: f64,
    rng: ChaCha8Rng,
    /// Index into the fixed course list (course mode).
    next_course: usize,
}

/// `N` point masses with auto-reset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointMassVec {
    cfg: PointMassConfig,
    envs: Vec<Mass>,
    /// Drained by the learner after every step, so not part of a saved state.
    #[serde(skip)]
    finished: Vec<EpisodeSummary>,
    /// Fixed courses `[start, target, …]` (course mode): env `i` flies `courses[i + k·N]`.
    courses: Vec<Vec<[f64; 3]>>,
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt()
}

impl PointMassVec {
    /// `n` envs seeded from `seed` (env `i` on stream `i`).
    pub fn new(cfg: &PointMassConfig, n: usize, seed: u64) -> Self {
        let envs = (0..n)
            .map(|i| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(i as u64);
                Mass {
                    x: vec![0.0; cfg.dim],
                    goal: vec![0.0; cfg.dim],
                    steps: 0,
                    ret: 0.0,
                    d0: 0.0,
                    rng,
                    next_course: i,
                }
            })
            .collect();
        PointMassVec {
            cfg: cfg.clone(),
            envs,
            finished: Vec::with_capacity(n),
            courses: Vec::new(),
        }
    }

    /// `n` envs flying the given courses in turn (the first `dim` coordinates of point 0 are the
    /// start, of point 1 the target).
    pub fn with_courses(cfg: &PointMassConfig, n: usize, courses: &[Vec<[f64; 3]>]) -> Result<Self> {
        for (k, c) in courses.iter().enumerate() {
            if c.len() < 2 {
                return Err(Error::invalid(
                    format!("trajectories[{k}]"),
                    format!("{} points", c.len()),
                    "need ≥ 2",
                ));
            }
        }
        let mut v = Self::new(cfg, n, 0);
        v.courses = courses.to_vec();
        Ok(v)
    }

    fn reset_one(cfg: &PointMassConfig, m: &mut Mass, courses: &[Vec<[f64; 3]>], n: usize) {
        m.steps = 0;
        m.ret = 0.0;
        if courses.is_empty() {
            m.x.iter_mut().for_each(|x| *x = 0.0);
            loop {
                for g in m.goal.iter_mut() {
                    *g = m.rng.random_range(-cfg.range..cfg.range);
                }
                if dist(&m.goal, &m.x) >= 2.0 * cfg.tolerance {
                    break;
                }
            }
        } else {
            let c = &courses[m.next_course % courses.len()];
            m.next_course += n;
            for d in 0..cfg.dim {
                m.x[d] = c[0][d.min(2)];
                m.goal[d] = c[1][d.min(2)];
            }
        }
        m.d0 = dist(&m.goal, &m.x);
    }

    fn write_obs(cfg: &PointMassConfig, m: &Mass, out: &mut [f64]) {
        let d = cfg.dim;
        for j in 0..d {
            out[j] = m.goal[j] - m.x[j];
            out[d + j] = m.x[j];
        }
        out[2 * d..].iter_mut().for_each(|v| *v = 0.0);
    }
}

/// What the point masses of one [`PointMassVec`] share.
struct Shared<'a> {
    cfg: &'a PointMassConfig,
    courses: &'a [Vec<[f64; 3]>],
    n: usize,
}

impl Member<Shared<'_>> for Mass {
    fn step(&mut self, sh: &Shared<'_>, a: &[f64]) -> Stepped {
        self.steps += 1;
        let (reward, end) = if a.iter().all(|v| v.is_finite()) {
            let before = dist(&self.goal, &self.x);
            for (x, &u) in self.x.iter_mut().zip(a) {
                *x += sh.cfg.dt * u.clamp(-1.0, 1.0);
            }
            let after = dist(&self.goal, &self.x);
            if after < sh.cfg.tolerance {
                (before - after + 1.0, Some(EndReason::Success))
            } else if self.steps >= sh.cfg.max_steps {
                (before - after, Some(EndReason::TimeLimit))
            } else {
                (before - after, None)
            }
        } else {
            (0.0, Some(EndReason::InvalidAction))
        };
        self.ret += reward;
        Stepped {
            reward,
            done: end.is_some(),
            truncated: end == Some(EndReason::TimeLimit),
            end,
        }
    }

    fn summary(&self, sh: &Shared<'_>, s: &Stepped) -> EpisodeSummary {
        EpisodeSummary {
            episode_return: self.ret,
            length: self.steps,
            success: s.end == Some(EndReason::Success),
            t_end: self.steps as f64 * sh.cfg.dt,
            path_length: self.d0,
            truncated: s.truncated,
            end_reason: s.end,
            drawn: None,
        }
    }

    fn reset(&mut self, sh: &Shared<'_>) {
        PointMassVec::reset_one(sh.cfg, self, sh.courses, sh.n);
    }

    fn observe(&self, sh: &Shared<'_>, out: &mut [f64]) {
        PointMassVec::write_obs(sh.cfg, self, out);
    }
}

impl VecEnvironment for PointMassVec {
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    fn obs_dim(&self) -> usize {
        self.cfg.obs_dim()
    }

    fn action_dim(&self) -> usize {
        self.cfg.dim
    }

    fn reset_all(&mut self, obs: &mut [f64]) {
        let (od, n) = (self.cfg.obs_dim(), self.envs.len());
        for (i, m) in self.envs.iter_mut().enumerate() {
            Self::reset_one(&self.cfg, m, &self.courses, n);
            Self::write_obs(&self.cfg, m, &mut obs[i * od..(i + 1) * od]);
        }
    }

    fn step(
        &mut self,
        actions: &[f64],
        obs: &mut [f64],
        rewards: &mut [f64],
        dones: &mut [bool],
        truncated: &mut [bool],
    ) {
        let shared = Shared {
            cfg: &self.cfg,
            courses: &self.courses,
            n: self.envs.len(),
        };
        let out = Out::new(obs, rewards, dones, truncated, &mut self.finished);
        let dims = (self.cfg.obs_dim(), self.cfg.dim);
        step_all(&mut self.envs, &shared, AutoReset::SameStep, actions, dims, out);
    }

    fn drain_finished(&mut self, out: &mut Vec<EpisodeSummary>) {
        out.append(&mut self.finished);
    }

    fn save_state(&self) -> Option<serde_json::Value> {
        serde_json::to_value(self).ok()
    }

    fn load_state(&mut self, state: &serde_json::Value) -> Result<()> {
        let v: PointMassVec = serde_json::from_value(state.clone())
            .map_err(|e| Error::Other(format!("point-mass env state does not parse: {e}")))?;
        // Another `dim` or `obs_pad` changes the sizes; the other settings may differ (a
        // curriculum phase takes over the episodes in flight under its own settings).
        if (v.cfg.dim, v.cfg.obs_pad) != (self.cfg.dim, self.cfg.obs_pad) || v.envs.len() != self.envs.len() {
            return Err(Error::Other(format!(
                "saved point-mass env state has {} envs with dim {} and obs_pad {}; this env has {} with \
                 dim {} and obs_pad {}",
                v.envs.len(),
                v.cfg.dim,
                v.cfg.obs_pad,
                self.envs.len(),
                self.cfg.dim,
                self.cfg.obs_pad
            )));
        }
        self.envs = v.envs;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_straight_to_the_target_succeeds_with_return_d0_plus_one() {
        let cfg = PointMassConfig::default();
        let mut env = PointMassVec::new(&cfg, 2, 4);
        let mut obs = vec![0.0; 4];
        env.reset_all(&mut obs);
        let (mut r, mut d, mut t) = (vec![0.0; 2], vec![false; 2], vec![false; 2]);
        let mut out = Vec::new();
        for _ in 0..40 {
            let a: Vec<f64> = (0..2).map(|i| obs[2 * i].signum()).collect();
            env.step(&a, &mut obs, &mut r, &mut d, &mut t);
            env.drain_finished(&mut out);
        }
        // Full-speed moves reach any target in ≤ ⌈1/0.1⌉ = 10 steps; return telescopes to d0 − d_end + 1.
        assert!(out.len() >= 2 && out.iter().all(|s| s.success && s.length <= 10));
        for s in &out {
            assert!(s.episode_return > s.path_length - cfg.tolerance + 1.0 - 1e-12);
            assert!(s.episode_return <= s.path_length + 1.0 + 1e-12);
        }
    }

    #[test]
    fn state_round_trips_and_replays_identically() {
        let cfg = PointMassConfig {
            dim: 2,
            ..PointMassConfig::default()
        };
        let mut a = PointMassVec::new(&cfg, 3, 9);
        let mut obs = vec![0.0; 12];
        a.reset_all(&mut obs);
        let (mut r, mut d, mut t) = (vec![0.0; 3], vec![false; 3], vec![false; 3]);
        let act = vec![0.3, -0.7, 1.0, 0.2, -0.1, 0.5];
        for _ in 0..7 {
            a.step(&act, &mut obs, &mut r, &mut d, &mut t);
        }
        let mut b = PointMassVec::new(&cfg, 3, 0);
        b.load_state(&a.save_state().unwrap()).unwrap();
        let (mut ob, mut rb) = (obs.clone(), r.clone());
        for _ in 0..50 {
            a.step(&act, &mut obs, &mut r, &mut d, &mut t);
            b.step(&act, &mut ob, &mut rb, &mut d, &mut t);
            assert_eq!((&obs, &r), (&ob, &rb));
        }
    }

    #[test]
    fn bad_settings_name_the_field() {
        let mut t = toml::Table::new();
        t.insert("env".into(), "point_mass".into());
        t.insert("dim".into(), toml::Value::Integer(7));
        assert!(PointMassConfig::from_table(&t)
            .unwrap_err()
            .to_string()
            .contains("env.dim"));
        t.insert("dim".into(), toml::Value::Integer(1));
        t.insert("speed".into(), toml::Value::Integer(1));
        assert!(PointMassConfig::from_table(&t)
            .unwrap_err()
            .to_string()
            .contains("speed"));
    }
}
