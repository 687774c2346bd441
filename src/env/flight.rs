//! Whole episodes: flying a controller and recording the trajectory (`flyonic fly`), and
//! replaying a fixed action list (`env_rollout` cases).

use crate::env::controller::Controller;
use crate::env::environment::Environment;
use crate::env::kind::EnvKind;
use crate::env::termination::EndReason;
use crate::error::{Error, Result};
use crate::sim::model::WingTerms;
use crate::Vec3;
use rand::RngCore;
use serde::Serialize;
use std::fmt::Write as _;

/// One recorded instant (index 0 is the state after reset).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrajectoryPoint {
    /// Step index (0 = after reset).
    pub step: usize,
    /// Time \[s\].
    pub t: f64,
    /// Position in W \[m\].
    pub x_w: [f64; 3],
    /// Velocity in B \[m/s\].
    pub v_b: [f64; 3],
    /// Velocity in W, `R_W·v_B` \[m/s\].
    pub v_w: [f64; 3],
    /// Speed ‖v‖ \[m/s\].
    pub speed: f64,
    /// Body rate in B \[rad/s\].
    pub omega_b: [f64; 3],
    /// Attitude, rows of `R_W`.
    pub r_w: [[f64; 3]; 3],
    /// Action that led here (empty at index 0).
    pub action: Vec<f64>,
    /// Reward of that step (0 at index 0).
    pub reward: f64,
    /// Progress along the path \[m\].
    pub progress: f64,
    /// Distance to the path \[m\].
    pub off_path: f64,
    /// Targets reached so far (start included).
    pub reached: usize,
}

/// A flown episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trajectory {
    /// Environment.
    pub env: EnvKind,
    /// Controller description.
    pub controller: String,
    /// Names of the action entries (`EnvSpec::action_names`).
    pub action_names: Vec<String>,
    /// Seed of the waypoint draw.
    pub seed: u64,
    /// Δt \[s\].
    pub dt: f64,
    /// Waypoint radius \[m\].
    pub r_tol: f64,
    /// N, targets including the start point.
    pub n_targets: usize,
    /// The N + 1 course points (the last one is the dummy).
    pub waypoints: Vec<[f64; 3]>,
    /// `norm_way` \[m\].
    pub path_length: f64,
    /// One entry per step, plus the reset state first.
    pub points: Vec<TrajectoryPoint>,
    /// Why it ended (None if stopped by `max_steps`).
    pub end: Option<EndReason>,
    /// Sum of the rewards.
    pub episode_return: f64,
    /// Every target reached.
    pub success: bool,
    /// t at success \[s\].
    pub completion_time: Option<f64>,
    /// The terms added to the tailsitter's model in the env flown (`vtol3d`'s `wing`), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wing: Option<WingTerms>,
}

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn point(env: &dyn Environment, step: usize, action: &[f64], reward: f64) -> TrajectoryPoint {
    let b = env.body();
    let info = env.info();
    let r = &b.r_w;
    TrajectoryPoint {
        step,
        t: b.t,
        x_w: arr(&b.x_w),
        v_b: arr(&b.v_b),
        v_w: arr(&(r * b.v_b)),
        speed: info.speed,
        omega_b: arr(&b.omega_b),
        r_w: [
            [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
            [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
            [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
        ],
        action: action.to_vec(),
        reward,
        progress: info.progress,
        off_path: info.off_path,
        reached: info.reached,
    }
}

/// Reset `env` from `rng`, then fly `controller` until the episode ends or `max_steps` steps.
pub fn fly(
    env: &mut dyn Environment,
    controller: &mut dyn Controller,
    rng: &mut dyn RngCore,
    seed: u64,
    max_steps: usize,
) -> Result<Trajectory> {
    env.reset(rng)?;
    let spec = env.spec();
    let mut action = vec![0.0; spec.action_dim()];
    let mut points = vec![point(&*env, 0, &[], 0.0)];
    let mut end = None;
    for k in 1..=max_steps {
        controller.act(env.observation(), &mut action);
        let step = env.step(&action)?;
        let (reward, done) = (step.reward, step.done());
        end = step.info.end;
        points.push(point(&*env, k, &action, reward));
        if done {
            break;
        }
    }
    let info = env.info();
    let cfg = env.config();
    Ok(Trajectory {
        env: cfg.env,
        controller: controller.name(),
        action_names: spec.action_names.iter().map(|n| n.to_string()).collect(),
        seed,
        dt: cfg.dt,
        r_tol: cfg.r_tol,
        n_targets: env.course().n_targets(),
        waypoints: env.course().points().iter().map(arr).collect(),
        path_length: env.course().norm_way(),
        points,
        end,
        episode_return: info.episode_return,
        success: info.completion_time.is_some(),
        completion_time: info.completion_time,
        wing: cfg.wing,
    })
}

impl Trajectory {
    /// Z-Y-X (yaw–pitch–roll) Tait–Bryan angles \[rad\] of the attitude `r_w` (rows of `R_W`,
    /// columns the body axes in W): `R_W = R_z(yaw)·R_y(pitch)·R_x(roll)`, so
    ///
    /// ```text
    /// roll = atan2(R₃₂, R₃₃),  pitch = asin(−R₃₁),  yaw = atan2(R₂₁, R₁₁)
    /// ```
    ///
    /// with roll, yaw in (−π, π] and pitch in \[−π/2, π/2\] (`R₃₁` clamped to \[−1, 1\]). At
    /// pitch = ±90° (the tailsitter's thrust axis pointing up or down) roll and yaw are not
    /// defined; `atan2` then returns whatever the round-off of `R` gives.
    pub fn roll_pitch_yaw(r_w: &[[f64; 3]; 3]) -> [f64; 3] {
        [
            r_w[2][1].atan2(r_w[2][2]),
            (-r_w[2][0]).clamp(-1.0, 1.0).asin(),
            r_w[1][0].atan2(r_w[0][0]),
        ]
    }

    /// The attitude `r_w` as a unit quaternion `[w, x, y, z]` (Hamilton convention, rotating
    /// body vectors into W: `v_W = q·v_B·q*`), with `w ≥ 0`; from the nearest rotation matrix
    /// (`nalgebra`'s `UnitQuaternion::from_matrix`, which absorbs the integrator's drift off SO(3)).
    pub fn quaternion(r_w: &[[f64; 3]; 3]) -> [f64; 4] {
        let m = crate::Mat3::from_fn(|i, j| r_w[i][j]);
        let q = nalgebra::UnitQuaternion::from_matrix(&m);
        let c = q.quaternion().coords; // [x, y, z, w]
        let sign = if c.w < 0.0 { -1.0 } else { 1.0 };
        [sign * c.w, sign * c.x, sign * c.y, sign * c.z]
    }

    /// One CSV row per point: step, t, x, y, z, v_B, v_W, speed, ω_B, the attitude as a
    /// quaternion (q0, q1, q2, q3, scalar first) and as roll, pitch, yaw \[rad\] (see
    /// [`Trajectory::quaternion`], [`Trajectory::roll_pitch_yaw`] and `docs/frames.md`),
    /// action…, reward, progress, off_path, reached. Numbers in [`crate::io::number_text::num`] form.
    pub fn to_csv(&self) -> String {
        use crate::io::number_text::num;
        let na = self.points.iter().map(|p| p.action.len()).max().unwrap_or(0);
        let mut s = String::from(
            "step,t,x,y,z,v_b_x,v_b_y,v_b_z,v_w_x,v_w_y,v_w_z,speed,omega_b_x,omega_b_y,omega_b_z,\
             q0,q1,q2,q3,roll,pitch,yaw",
        );
        for i in 0..na {
            let _ = write!(s, ",action_{i}");
        }
        s.push_str(",reward,progress,off_path,reached\n");
        for p in &self.points {
            let _ = write!(s, "{},{}", p.step, num(p.t));
            let attitude = Self::quaternion(&p.r_w)
                .into_iter()
                .chain(Self::roll_pitch_yaw(&p.r_w));
            let values = p.x_w.iter().chain(&p.v_b).chain(&p.v_w).copied();
            let values = values.chain([p.speed]).chain(p.omega_b).chain(attitude);
            for v in values {
                let _ = write!(s, ",{}", num(v));
            }
            for i in 0..na {
                s.push(',');
                if let Some(&a) = p.action.get(i) {
                    s.push_str(&num(a));
                }
            }
            let _ = writeln!(
                s,
                ",{},{},{},{}",
                num(p.reward),
                num(p.progress),
                num(p.off_path),
                p.reached
            );
        }
        s
    }

    /// The trajectory as pretty JSON (non-finite numbers, which JSON cannot hold, become null).
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self)
            .map_err(|e| Error::Other(format!("cannot write the trajectory: {e}")))
    }
}

/// What an `env_rollout` case records (docs/cases.md).
#[derive(Debug, Clone, PartialEq)]
pub struct RolloutRecord {
    /// Observation after reset, then after each step.
    pub observations: Vec<Vec<f64>>,
    /// Reward of each step.
    pub rewards: Vec<f64>,
    /// `done` of each step (the rollout stops at the first true).
    pub dones: Vec<bool>,
    /// t at the end \[s\].
    pub t_end: f64,
    /// Reached flag of each target (start included).
    pub reached: Vec<bool>,
}

/// Reset `env` — on `waypoints` if given, else from its own source (the office track; `rng`
/// for generators) — then apply `actions` one per step until the first `done`.
pub fn replay_actions(
    env: &mut dyn Environment,
    waypoints: Option<&[Vec3]>,
    rng: &mut dyn RngCore,
    actions: &[Vec<f64>],
) -> Result<RolloutRecord> {
    let first = match waypoints {
        Some(w) => env.reset_with_waypoints(w)?.to_vec(),
        None => env.reset(rng)?.to_vec(),
    };
    let mut rec = RolloutRecord {
        observations: vec![first],
        rewards: Vec::with_capacity(actions.len()),
        dones: Vec::with_capacity(actions.len()),
        t_end: 0.0,
        reached: Vec::new(),
    };
    for (k, a) in actions.iter().enumerate() {
        let step = env.step(a).map_err(|e| match e {
            Error::Invalid {
                field,
                value,
                allowed,
            } => Error::Invalid {
                field: format!("input.actions[{k}]: {field}"),
                value,
                allowed,
            },
            other => other,
        })?;
        rec.rewards.push(step.reward);
        rec.dones.push(step.done());
        rec.observations.push(step.obs.to_vec());
        if step.done() {
            break;
        }
    }
    rec.t_end = env.body().t;
    rec.reached = env.course().reached().to_vec();
    Ok(rec)
}
