//! The waypoint-racing environment shared by Quadrotor3d, Office and Vtol2d: reset, step
//! order, observation, termination and reward of docs/environments.md. The vehicle
//! (force model, planar restriction, observation layout, thresholds) is the type parameter.

use crate::env::config::{EnvConfig, NextNextAfterLast, StartPosition, VelocityFrame, WaypointSource};
use crate::env::course::{Course, Projection};
use crate::env::environment::{BoxSpace, EnvSpec, Environment, Step, StepInfo};
use crate::env::kind::EnvKind;
use crate::env::perturb::config::Scales;
use crate::env::perturb::state::Actuation;
use crate::env::reference_starts::LapState;
use crate::env::reward::{self, RewardInputs, RewardParams};
use crate::env::termination::{self, EndReason, Limits, TerminationInputs};
use crate::env::vehicle::Vehicle;
use crate::error::{Error, Result};
use crate::sim::integrate::{RigidBodyState, SimpleOptions};
use crate::Vec3;
use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

mod snapshot;
pub(crate) use snapshot::EpisodeState;

/// Where an episode stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Status {
    NotStarted,
    Running,
    Ended(EndReason),
}

/// What one step produced (the observation stays in the environment's buffer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// Reward.
    pub reward: f64,
    /// Terminal condition.
    pub terminated: bool,
    /// Time limit only.
    pub truncated: bool,
    /// Reason, when the episode ended.
    pub end: Option<EndReason>,
}

impl StepOutcome {
    /// `terminated || truncated`.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// Tries to draw a non-degenerate random course before giving up.
const MAX_DRAWS: usize = 16;

/// The environment, generic over its vehicle. Use the aliases
/// [`Quadrotor3d`](crate::env::Quadrotor3d) and [`Vtol2d`](crate::env::Vtol2d).
#[derive(Debug, Clone)]
pub struct WaypointEnv<V: Vehicle> {
    vehicle: V,
    cfg: EnvConfig,
    source: WaypointSource,
    opt: SimpleOptions,
    reward: RewardParams,
    limits: Limits,
    initial: RigidBodyState,
    start_at_first_waypoint: bool,
    /// Two state buffers, `states[cur]` is the current one (see [`Vehicle::advance`]).
    states: [RigidBodyState; 2],
    cur: usize,
    course: Course,
    scratch: Vec<Vec3>,
    progress: f64,
    progress_prev: f64,
    projection: Projection,
    reached_in_step: bool,
    /// `‖v_B‖` after the last step (for `info`).
    speed: f64,
    obs: Vec<f64>,
    steps: usize,
    episode_return: f64,
    status: Status,
    /// The optional dynamics (randomisation, noise, motor lag, delay); `None` when all are off.
    actuation: Option<Box<Actuation<V>>>,
    /// `reference_starts`: its probability and the replayed lap's states; `None` when off.
    reference: Option<(f64, Vec<LapState>)>,
}

/// The error of stepping an env (or a vector env, in the bindings) before its first reset.
pub fn not_reset_error() -> Error {
    Error::State("the environment has not been reset yet; call reset first".into())
}

/// Write the observation of state `s`: the vehicle's layout ([`Vehicle::observe`]), then, with
/// `velocity_frame = "world"`, the velocity entries in the world frame
/// ([`crate::env::observation::write_world_velocity`]; config validation keeps it to the quadrotors).
#[inline]
fn observe<V: Vehicle>(
    obs: &mut [f64],
    s: &RigidBodyState,
    course: &Course,
    after_last: NextNextAfterLast,
    frame: VelocityFrame,
) {
    V::observe(obs, s, course, after_last);
    if frame == VelocityFrame::World {
        crate::env::observation::write_world_velocity(&mut obs[V::OBS_LAYOUT.velocity], s);
    }
}

impl<V: Vehicle> WaypointEnv<V> {
    /// Validate `cfg` and build the environment (call a reset before stepping).
    pub fn new(cfg: &EnvConfig) -> Result<Self> {
        cfg.validate()?;
        let vehicle = V::from_config(cfg)?;
        let source = cfg.waypoints.resolve()?;
        let init = &cfg.initial;
        let (start, start_at_first_waypoint) = match init.position {
            StartPosition::Point(p) => (Vec3::from(p), false),
            StartPosition::Named(_) => (Vec3::zeros(), true),
        };
        let initial = RigidBodyState {
            x_w: start,
            v_b: Vec3::from(init.velocity_b),
            r_w: init.rotation_matrix(),
            omega_b: Vec3::from(init.omega_b),
            t: 0.0,
        };
        let n = cfg.num_waypoints + 1;
        let actuation = Actuation::new(cfg, &vehicle).map(Box::new);
        let course = Course::with_lookahead(cfg.final_lookahead, cfg.lookahead_targets);
        let mut env = WaypointEnv {
            vehicle,
            cfg: cfg.clone(),
            source,
            opt: cfg.simple_options(),
            reward: RewardParams {
                phase: cfg.phase,
                constants: *cfg.phase_params(),
                dt: cfg.dt,
                r_tol: cfg.r_tol,
                fall_height: V::FALL_HEIGHT,
                waypoint_bonus: cfg.waypoint_bonus,
            },
            limits: Limits {
                z_min: V::Z_MIN,
                time_limit: cfg.time_limit(),
                off_path: cfg.off_path_limit,
            },
            initial,
            start_at_first_waypoint,
            states: [initial; 2],
            cur: 0,
            course,
            scratch: Vec::with_capacity(n),
            progress: 0.0,
            progress_prev: 0.0,
            projection: Projection {
                segment: 0,
                point: Vec3::zeros(),
                distance: 0.0,
            },
            reached_in_step: false,
            speed: 0.0,
            obs: vec![0.0; V::OBS_DIM],
            steps: 0,
            episode_return: 0.0,
            status: Status::NotStarted,
            actuation,
            reference: None,
        };
        if let Some(rs) = &cfg.reference_starts {
            let actions = rs.read_actions(V::ACTION_DIM, "reference_starts")?;
            let mut lap = Vec::with_capacity(actions.len());
            env.replay_lap(&actions, &rs.actions, "reference_starts", |e, _| {
                lap.push(LapState {
                    body: e.states[e.cur],
                    next: e.course.next_target(),
                    progress: e.progress,
                    steps: e.steps,
                })
            })?;
            env.reference = Some((rs.probability, lap));
            env.status = Status::NotStarted;
        }
        Ok(env)
    }

    /// Fly `actions` (a lap, as read by [`crate::env::reference_starts::ReferenceStarts::read_actions`]) from the start on
    /// the fixed course, calling `visit(env, k)` before each step k, up to the step that
    /// completes the course; the env is left after that step. Errors, named under `field` and
    /// quoting `file`, when the course is not fixed, an action applied is not finite, or the lap
    /// ends otherwise than by completing the course (`reference_starts`, `[imitation]`).
    pub fn replay_lap(
        &mut self,
        actions: &[Vec<f64>],
        file: &str,
        field: &str,
        mut visit: impl FnMut(&Self, usize),
    ) -> Result<()> {
        let WaypointSource::Fixed(points) = &self.source else {
            return Err(Error::invalid(
                field,
                "set",
                "needs a fixed course (waypoints.points): a lap is recorded on one course",
            ));
        };
        let points = points.clone();
        self.reset_on(&points)?;
        let bad = |why: String| Error::invalid(format!("{field}.actions"), format!("\"{file}\""), why);
        for (i, a) in actions.iter().enumerate() {
            self.check_action(a).map_err(|_| {
                bad(format!(
                    "action row {} (line {}) = {a:?} before the lap completes the course: need {} finite values",
                    i + 1,
                    i + 2,
                    V::ACTION_DIM
                ))
            })?;
            visit(self, i);
            match self.step_unchecked(a).end {
                Some(EndReason::Success) => return Ok(()),
                Some(r) => {
                    return Err(bad(format!(
                        "the lap ends at step {} of {} by `{}` on this env: it must complete the course",
                        i + 1,
                        actions.len(),
                        r.name()
                    )))
                }
                None => {}
            }
        }
        Err(bad(format!(
            "its {} actions reach {} of the {} targets on this env: the lap must complete the course",
            actions.len(),
            self.course.reached_count(),
            self.course.n_targets()
        )))
    }

    /// The states of the replayed `reference_starts` lap (empty when the option is off).
    pub fn reference_lap(&self) -> &[LapState] {
        self.reference.as_ref().map_or(&[], |(_, lap)| lap.as_slice())
    }

    /// The vehicle (parameters) of the current episode: with domain randomisation, the
    /// configured one scaled by [`WaypointEnv::drawn`].
    pub fn vehicle(&self) -> &V {
        &self.vehicle
    }

    /// Gravity of the current episode \[m/s²\] (the configured one, scaled by the drawn gravity scale).
    pub fn gravity(&self) -> Vec3 {
        self.opt.gravity_w
    }

    /// The scales drawn for this episode, when `[randomize]` lists a parameter.
    pub fn drawn(&self) -> Option<Scales> {
        self.actuation.as_ref().and_then(|a| a.drawn())
    }

    /// The motor states (of the `[motor]` model's kind), when it is on.
    pub fn motor_state(&self) -> Option<[f64; 4]> {
        self.actuation.as_ref().and_then(|a| a.motor_state())
    }

    /// About how many bytes of heap a clone of this env holds beyond `size_of::<Self>()`: its
    /// course (points, segments, lengths, flags, scratch: 160 bytes a point, generously), the
    /// observation, the actuation model, the replayed lap of `reference_starts`, and 1 KiB for
    /// the config's own and the allocator's share. For sizing a vector env before building it.
    pub fn heap_bytes(&self) -> usize {
        let points = self.cfg.num_waypoints + 2;
        points * 160
            + self.obs.capacity() * std::mem::size_of::<f64>()
            + self
                .actuation
                .as_ref()
                .map_or(0, |_| std::mem::size_of::<Actuation<V>>())
            + self
                .reference
                .as_ref()
                .map_or(0, |(_, lap)| lap.len() * std::mem::size_of::<LapState>())
            + 1024
    }

    /// Draw (or take) the course, then the common reset.
    pub fn reset_from(&mut self, rng: &mut dyn RngCore) -> Result<&[f64]> {
        let n = self.cfg.num_waypoints;
        match &self.source {
            WaypointSource::Fixed(points) => {
                self.course.load(n, points, "waypoints.points")?;
            }
            WaypointSource::Generator(g) => {
                let mut last = None;
                for _ in 0..MAX_DRAWS {
                    g.generate_into(n + 1, &mut &mut *rng, &mut self.scratch);
                    match self.course.load(n, &self.scratch, "generated waypoints") {
                        Ok(()) => {
                            last = None;
                            break;
                        }
                        Err(e) => last = Some(e),
                    }
                }
                if let Some(e) = last {
                    return Err(e);
                }
            }
        }
        if let Some(a) = &mut self.actuation {
            a.reset(&mut self.vehicle, &mut self.opt, rng);
        }
        self.restart();
        if let Some((p, lap)) = &self.reference {
            if rng.random::<f64>() < *p {
                let s = lap[rng.random_range(0..lap.len())];
                self.restart_on_lap(&s);
            }
        }
        Ok(&self.obs)
    }

    /// Continue the reset from a state of the `reference_starts` lap: its body state and time,
    /// its reached targets, progress and step count (the episode's return starts at 0).
    fn restart_on_lap(&mut self, s: &LapState) {
        self.states[0] = s.body;
        self.course.restart_at(s.next);
        self.progress = s.progress;
        self.progress_prev = s.progress;
        self.projection = self.course.project(&s.body.x_w);
        self.speed = s.body.v_b.norm();
        self.steps = s.steps;
        observe::<V>(
            &mut self.obs,
            &self.states[0],
            &self.course,
            self.cfg.next_next_after_last,
            self.cfg.velocity_frame,
        );
    }

    /// Reset on an explicit N + 1 point list (N = `points.len() − 1`, which also sets the time
    /// limit N · `time_limit_per_waypoint` for this episode).
    pub fn reset_on(&mut self, points: &[Vec3]) -> Result<&[f64]> {
        let n = points.len().saturating_sub(1);
        if V::PLANAR {
            for (i, p) in points.iter().enumerate() {
                if p.y != 0.0 {
                    return Err(Error::invalid(
                        format!("waypoints[{i}][1]"),
                        p.y,
                        "vtol2d flies in the x–z plane: every waypoint needs y = 0",
                    ));
                }
            }
        }
        self.course.load(n, points, "waypoints")?;
        if let Some(a) = &mut self.actuation {
            a.reset_own(&mut self.vehicle, &mut self.opt);
        }
        self.restart();
        Ok(&self.obs)
    }

    /// The common part of every reset, on the loaded course.
    fn restart(&mut self) {
        self.course.restart();
        self.cur = 0;
        self.states[0] = self.initial;
        if self.start_at_first_waypoint {
            self.states[0].x_w = self.course.points()[0];
        }
        self.limits.time_limit = self.course.n_targets() as f64 * self.cfg.time_limit_per_waypoint;
        self.progress = 0.0;
        self.progress_prev = 0.0;
        // The original leaves `projected_position = (0, 0, 0)` here; nothing reads it before the
        // first step recomputes it, so the start position's projection is kept for `info` instead.
        self.projection = self.course.project(&self.states[0].x_w);
        self.reached_in_step = false;
        self.speed = self.states[0].v_b.norm();
        self.steps = 0;
        self.episode_return = 0.0;
        self.status = Status::Running;
        observe::<V>(
            &mut self.obs,
            &self.states[0],
            &self.course,
            NextNextAfterLast::Keep,
            self.cfg.velocity_frame,
        );
        if let Some(a) = &mut self.actuation {
            a.perturb_observation(&mut self.obs);
        }
    }

    /// One step without any check of the action or the episode status: the original's
    /// `_step!` followed by `computeReward`, in its order (docs/environments.md, Step). Allocation-free.
    #[inline]
    pub fn step_unchecked(&mut self, action: &[f64]) -> StepOutcome {
        let dt = self.cfg.dt;
        let [a, b] = &mut self.states;
        let (from, to) = if self.cur == 0 { (a, b) } else { (b, a) };
        match &mut self.actuation {
            None => self.vehicle.advance(action, from, to, dt, &self.opt),
            Some(a) => a.advance(&self.vehicle, action, from, to, dt, &self.opt),
        }
        self.cur ^= 1;
        let state = &self.states[self.cur];
        let x = state.x_w;

        let reached_distance = self.course.check_arrival(&x, self.cfg.r_tol);
        self.reached_in_step = reached_distance.is_some();

        self.progress_prev = self.progress;
        self.projection = self.course.project(&x);
        self.progress = self.course.progress(&self.projection);

        observe::<V>(
            &mut self.obs,
            state,
            &self.course,
            self.cfg.next_next_after_last,
            self.cfg.velocity_frame,
        );
        if let Some(a) = &mut self.actuation {
            a.perturb_observation(&mut self.obs);
        }

        let omega_norm = state.omega_b.norm();
        let speed = state.v_b.norm();
        self.speed = speed;
        let mut end = termination::check(
            &self.limits,
            &TerminationInputs {
                body_rate: omega_norm,
                speed,
                height: x.z,
                t: state.t,
                off_path: self.projection.distance,
                complete: self.course.complete(),
            },
        );
        let mut reward = reward::reward(
            &self.reward,
            &RewardInputs {
                speed,
                off_path: self.projection.distance,
                progress: self.progress,
                progress_prev: self.progress_prev,
                norm_way: self.course.norm_way(),
                reached_distance,
                body_rate: V::body_rate_penalty(&state.omega_b, omega_norm),
                height: x.z,
            },
        );
        if end.done && !(state.is_finite() && self.obs.iter().all(|v| v.is_finite())) {
            end.terminated = true;
            end.truncated = false;
            end.reason = Some(EndReason::NonFinite);
        }
        reward -= self.cfg.time_penalty;
        if end.reason.is_some_and(EndReason::is_failure) {
            reward -= self.cfg.crash_penalty;
        }
        self.steps += 1;
        self.episode_return += reward;
        if let Some(r) = end.reason {
            self.status = Status::Ended(r);
        }
        StepOutcome {
            reward,
            terminated: end.terminated,
            truncated: end.truncated,
            end: end.reason,
        }
    }

    /// Check an action: right length, every entry finite.
    pub fn check_action(&self, action: &[f64]) -> Result<()> {
        if action.len() != V::ACTION_DIM {
            return Err(Error::invalid(
                "action",
                format!("{} values", action.len()),
                format!(
                    "must have {} values ({})",
                    V::ACTION_DIM,
                    V::ACTION_NAMES.join(", ")
                ),
            ));
        }
        for (i, a) in action.iter().enumerate() {
            if !a.is_finite() {
                return Err(Error::invalid(
                    format!("action[{i}] ({})", V::ACTION_NAMES[i]),
                    a,
                    "must be a finite number",
                ));
            }
        }
        Ok(())
    }

    /// The vectorised path: a non-finite action ends the episode (reason `InvalidAction`)
    /// without stepping; a non-finite reward is replaced (the episode then ends as `NonFinite`).
    /// Both get the reward `0 − time_penalty − crash_penalty` (0 by default). Never leaves a
    /// non-finite observation behind when it reports `done = false`.
    #[inline]
    pub fn step_lenient(&mut self, action: &[f64]) -> StepOutcome {
        let failed = 0.0 - self.cfg.time_penalty - self.cfg.crash_penalty;
        if !action.iter().all(|a| a.is_finite()) {
            self.status = Status::Ended(EndReason::InvalidAction);
            self.reached_in_step = false;
            self.steps += 1;
            self.episode_return += failed;
            return StepOutcome {
                reward: failed,
                terminated: true,
                truncated: false,
                end: Some(EndReason::InvalidAction),
            };
        }
        let before = self.episode_return;
        let mut out = self.step_unchecked(action);
        if !out.reward.is_finite() {
            // The return of the steps before this one is kept (`before`: finite, since every
            // earlier reward was); `episode_return − reward` would be NaN for an infinite reward.
            self.episode_return = before + failed;
            out.reward = failed;
            out.terminated = true;
            out.truncated = false;
            out.end = Some(EndReason::NonFinite);
            self.status = Status::Ended(EndReason::NonFinite);
        }
        out
    }

    /// The observation buffer.
    pub fn obs(&self) -> &[f64] {
        &self.obs
    }

    /// The current rigid-body state.
    pub fn state(&self) -> &RigidBodyState {
        &self.states[self.cur]
    }

    /// The current `info`.
    pub fn current_info(&self) -> StepInfo {
        let state = self.state();
        let end = match self.status {
            Status::Ended(r) => Some(r),
            _ => None,
        };
        StepInfo {
            t: state.t,
            steps: self.steps,
            reached: self.course.reached_count(),
            n_targets: self.course.n_targets(),
            reached_in_step: self.reached_in_step,
            progress: self.progress,
            path_length: self.course.norm_way(),
            speed: self.speed,
            off_path: self.projection.distance,
            episode_return: self.episode_return,
            completion_time: if self.course.complete() && self.course.n_targets() > 0 {
                Some(state.t)
            } else {
                None
            },
            end,
        }
    }

    fn status_error(&self) -> Error {
        match self.status {
            Status::NotStarted => not_reset_error(),
            Status::Ended(r) => Error::State(format!(
                "the episode has ended ({r}) after {} steps; call reset to start a new one",
                self.steps
            )),
            Status::Running => Error::State("episode is running".into()),
        }
    }
}

impl<V: Vehicle> Environment for WaypointEnv<V> {
    fn spec(&self) -> EnvSpec {
        let (declared, effective) = self.vehicle.action_spaces();
        EnvSpec {
            kind: self.cfg.env,
            observation_space: BoxSpace::unbounded(V::OBS_DIM),
            action_space: declared,
            effective_action_space: effective,
            observation_names: V::observation_names(&self.cfg),
            action_names: V::ACTION_NAMES,
        }
    }

    fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    fn reset(&mut self, rng: &mut dyn RngCore) -> Result<&[f64]> {
        self.reset_from(rng)
    }

    fn reset_with_waypoints(&mut self, waypoints: &[Vec3]) -> Result<&[f64]> {
        self.reset_on(waypoints)
    }

    fn save_state(&self) -> serde_json::Value {
        // Cannot fail: every field is a number, string, bool or sequence (non-finite f64 are strings).
        serde_json::to_value(self.save_episode()).unwrap_or_default()
    }

    fn load_state(&mut self, state: &serde_json::Value) -> Result<()> {
        let s = snapshot::EpisodeState::deserialize(state)
            .map_err(|e| Error::Other(format!("the saved environment state does not parse: {e}")))?;
        self.load_episode(&s, "state")
    }

    fn step(&mut self, action: &[f64]) -> Result<Step<'_>> {
        if self.status != Status::Running {
            return Err(self.status_error());
        }
        self.check_action(action)?;
        let out = self.step_unchecked(action);
        Ok(Step {
            obs: &self.obs,
            reward: out.reward,
            terminated: out.terminated,
            truncated: out.truncated,
            info: self.current_info(),
        })
    }

    fn observation(&self) -> &[f64] {
        &self.obs
    }

    fn info(&self) -> StepInfo {
        self.current_info()
    }

    fn body(&self) -> &RigidBodyState {
        self.state()
    }

    fn course(&self) -> &Course {
        &self.course
    }

    fn projected(&self) -> Vec3 {
        self.projection.point
    }

    fn drawn(&self) -> Option<Scales> {
        WaypointEnv::drawn(self)
    }
}

/// Check that `cfg` names one of `kinds` (for the vehicle constructors).
pub(crate) fn expect_kind(cfg: &EnvConfig, kinds: &[EnvKind], vehicle: &str) -> Result<()> {
    if kinds.contains(&cfg.env) {
        Ok(())
    } else {
        Err(Error::invalid(
            "env",
            cfg.env.name(),
            format!(
                "the {vehicle} environment takes env = {}",
                kinds
                    .iter()
                    .map(|k| format!("\"{}\"", k.name()))
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
        ))
    }
}
