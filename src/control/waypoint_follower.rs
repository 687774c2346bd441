//! The cascade flying a waypoint environment: the current target of the env's observation as
//! set-point (the env switches to the next waypoint when this one is reached), an optional
//! look-ahead, and PWM → raw action.

use crate::control::crazyflie_cascade::{CascadeParams, CrazyflieCascade};
use crate::env::observation::OBS_DIM_3D;
use crate::env::quadrotor3d::PWM_PER_ACTION;
use crate::env::{Controller, EpisodeSummary, VecEnvironment};
use crate::error::{Error, Result};
use crate::sim::integrate::RigidBodyState;
use crate::{Mat3, Vec3};

/// The Crazyflie cascade as a [`Controller`] for the quadrotor and office envs (21 observations,
/// 4 actions).
///
/// From the observation it rebuilds `x_W`, `R_W` (columns `b_x`, `b_z × b_x`, `b_z`), `v_B`,
/// `ω_B` and the current target `w = x_W + (w − x_W)`. The set-point is
/// `x* = w + L·(w − x_W)/‖w − x_W‖` with look-ahead `L` \[m\] (0: the target itself, as
/// upstream); a positive `L` keeps the position loop from braking into each waypoint. The
/// actions are `a_i = PWM_i / 22000` (the env's `PWM = 22000·a`), unclipped.
#[derive(Debug, Clone, PartialEq)]
pub struct PidController {
    cascade: CrazyflieCascade,
    dt: f64,
    lookahead: f64,
}

impl PidController {
    /// A controller stepping with the env's `dt` \[s\] (> 0) and look-ahead `lookahead` \[m\] (≥ 0).
    pub fn new(params: CascadeParams, dt: f64, lookahead: f64) -> Result<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid("dt", dt, "must be finite and > 0"));
        }
        if !(lookahead.is_finite() && lookahead >= 0.0) {
            return Err(Error::invalid("lookahead", lookahead, "must be finite and ≥ 0"));
        }
        Ok(PidController {
            cascade: CrazyflieCascade::new(params)?,
            dt,
            lookahead,
        })
    }

    /// The cascade.
    pub fn cascade(&self) -> &CrazyflieCascade {
        &self.cascade
    }

    /// Zero state for a new episode.
    pub fn reset(&mut self) {
        self.cascade.reset();
    }

    /// Motor commands \[PWM\] for one 3D observation (length ≥ 21, layout of
    /// `env::observation::NAMES_3D`).
    pub fn pwm(&mut self, obs: &[f64]) -> [f64; 4] {
        let v3 = |i: usize| Vec3::new(obs[i], obs[i + 1], obs[i + 2]);
        let (bx, bz) = (v3(3), v3(6));
        let state = RigidBodyState {
            x_w: v3(0),
            v_b: v3(9),
            r_w: Mat3::from_columns(&[bx, bz.cross(&bx), bz]),
            omega_b: v3(12),
            t: 0.0,
        };
        let to_target = v3(15);
        let mut set_point = state.x_w + to_target;
        let d = to_target.norm();
        if self.lookahead > 0.0 && d > 0.0 {
            set_point += to_target * (self.lookahead / d);
        }
        self.cascade.step(&state, &set_point, self.dt)
    }
}

impl Controller for PidController {
    fn act(&mut self, obs: &[f64], action: &mut [f64]) {
        for (a, p) in action.iter_mut().zip(self.pwm(obs)) {
            *a = p / PWM_PER_ACTION;
        }
    }
    fn name(&self) -> String {
        format!("crazyflie pid (look-ahead {} m)", self.lookahead)
    }
}

/// Fly `episodes` episodes of `env` (auto-resetting, 21 observations, 4 actions) with one copy of
/// `controller` per env, each reset when its episode ends; the summaries in env order (env `i`
/// flies `episodes/n` episodes, the first `episodes % n` one more), as `trainer::evaluate`
/// distributes them, so a policy and the PID see the same courses for the same env and seed.
pub fn fly_episodes(
    controller: &PidController,
    env: &mut dyn VecEnvironment,
    episodes: usize,
) -> Result<Vec<EpisodeSummary>> {
    let (n, od, na) = (env.num_envs(), env.obs_dim(), env.action_dim());
    if od != OBS_DIM_3D || na != 4 {
        return Err(Error::Other(format!(
            "the PID controller flies the quadrotor envs (21 observations, 4 actions); this env has {od} and {na}"
        )));
    }
    let mut ctrls = vec![controller.clone(); n];
    let quota: Vec<usize> = (0..n)
        .map(|i| episodes / n + usize::from(i < episodes % n))
        .collect();
    let mut per_env: Vec<Vec<EpisodeSummary>> = vec![Vec::new(); n];
    let mut obs = vec![0.0; n * od];
    let mut actions = vec![0.0; n * na];
    let (mut rewards, mut dones, mut truncated) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut finished = Vec::with_capacity(n);
    env.reset_all(&mut obs);
    let mut remaining = episodes;
    for _ in 0..u32::MAX {
        if remaining == 0 {
            return Ok(per_env.into_iter().flatten().collect());
        }
        for (i, c) in ctrls.iter_mut().enumerate() {
            c.act(&obs[i * od..(i + 1) * od], &mut actions[i * na..(i + 1) * na]);
        }
        env.step(&actions, &mut obs, &mut rewards, &mut dones, &mut truncated);
        finished.clear();
        env.drain_finished(&mut finished);
        let mut summaries = finished.iter();
        for i in (0..n).filter(|&i| dones[i]) {
            ctrls[i].reset();
            let s = summaries
                .next()
                .ok_or_else(|| Error::Other("environment reported done without an episode summary".into()))?;
            if per_env[i].len() < quota[i] {
                per_env[i].push(*s);
                remaining -= 1;
            }
        }
    }
    Err(Error::Other(
        "the PID evaluation did not finish within 2³² vector steps".into(),
    ))
}
