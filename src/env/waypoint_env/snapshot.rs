//! Saving and restoring the episode in progress of a [`WaypointEnv`], for an exact
//! `flyonic train --resume` (see `docs/training.md`). Not for the step path: it allocates.

use crate::env::course::{Course, CourseState, Projection};
use crate::env::perturb::state::ActuationState;
use crate::env::vehicle::Vehicle;
use crate::env::waypoint_env::{Status, WaypointEnv};
use crate::error::{Error, Result};
use crate::io::json_f64::Num;
use crate::sim::integrate::RigidBodyState;
use crate::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

fn nums3(v: &Vec3) -> [Num; 3] {
    [Num(v.x), Num(v.y), Num(v.z)]
}

fn vec3(v: &[Num; 3]) -> Vec3 {
    Vec3::new(v[0].0, v[1].0, v[2].0)
}

/// A [`RigidBodyState`], `r_w` row by row.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyState {
    x_w: [Num; 3],
    v_b: [Num; 3],
    r_w: [[Num; 3]; 3],
    omega_b: [Num; 3],
    t: Num,
}

impl From<&RigidBodyState> for BodyState {
    fn from(s: &RigidBodyState) -> Self {
        let row = |i: usize| [Num(s.r_w[(i, 0)]), Num(s.r_w[(i, 1)]), Num(s.r_w[(i, 2)])];
        BodyState {
            x_w: nums3(&s.x_w),
            v_b: nums3(&s.v_b),
            r_w: [row(0), row(1), row(2)],
            omega_b: nums3(&s.omega_b),
            t: Num(s.t),
        }
    }
}

impl From<&BodyState> for RigidBodyState {
    fn from(s: &BodyState) -> Self {
        let r = &s.r_w;
        RigidBodyState {
            x_w: vec3(&s.x_w),
            v_b: vec3(&s.v_b),
            r_w: Mat3::new(
                r[0][0].0, r[0][1].0, r[0][2].0, r[1][0].0, r[1][1].0, r[1][2].0, r[2][0].0, r[2][1].0,
                r[2][2].0,
            ),
            omega_b: vec3(&s.omega_b),
            t: s.t.0,
        }
    }
}

/// The saved form of a [`Projection`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProjectionState {
    segment: usize,
    point: [Num; 3],
    distance: Num,
}

/// One episode in progress of a [`WaypointEnv`]: everything a step or reset reads or writes that
/// is not fixed by the config (the config, the vehicle and the start state are rebuilt from the
/// run's config; `env`, the lengths and `num_waypoints` identify the config they came from, so a
/// state of another environment is refused). Both state buffers are kept, so the restored env
/// continues bit for bit. The time limit of the episode is recomputed from the course.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct EpisodeState {
    env: String,
    obs_dim: usize,
    action_dim: usize,
    num_waypoints: usize,
    status: Status,
    states: [BodyState; 2],
    cur: usize,
    /// `None` before the first reset.
    course: Option<CourseState>,
    progress: Num,
    progress_prev: Num,
    projection: ProjectionState,
    reached_in_step: bool,
    speed: Num,
    obs: Vec<Num>,
    steps: usize,
    episode_return: Num,
    /// The optional dynamics' state (drawn scales, noise stream, motors, delay line); absent when
    /// every option is off (and in states saved before they existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    actuation: Option<ActuationState>,
}

impl<V: Vehicle> WaypointEnv<V> {
    /// The episode in progress, for an exact resume (see [`EpisodeState`]). Not for the step
    /// path: it allocates.
    pub(crate) fn save_episode(&self) -> EpisodeState {
        EpisodeState {
            env: self.cfg.env.name().into(),
            obs_dim: V::OBS_DIM,
            action_dim: V::ACTION_DIM,
            num_waypoints: self.cfg.num_waypoints,
            status: self.status,
            states: [(&self.states[0]).into(), (&self.states[1]).into()],
            cur: self.cur,
            course: self.course.save_state(),
            progress: Num(self.progress),
            progress_prev: Num(self.progress_prev),
            projection: ProjectionState {
                segment: self.projection.segment,
                point: nums3(&self.projection.point),
                distance: Num(self.projection.distance),
            },
            reached_in_step: self.reached_in_step,
            speed: Num(self.speed),
            obs: self.obs.iter().map(|&v| Num(v)).collect(),
            steps: self.steps,
            episode_return: Num(self.episode_return),
            actuation: self.actuation.as_ref().map(|a| a.save()),
        }
    }

    /// Continue the episode saved by [`WaypointEnv::save_episode`] of an env built from the same
    /// config. Errors (naming `field` and what mismatched) on a state of another env kind,
    /// observation/action length or waypoint count, and on an inconsistent state; the env is
    /// unchanged then.
    pub(crate) fn load_episode(&mut self, s: &EpisodeState, field: &str) -> Result<()> {
        let kind = self.cfg.env.name();
        if s.env != kind {
            return Err(Error::invalid(
                format!("{field}.env"),
                format!("\"{}\"", s.env),
                format!("this run trains env = \"{kind}\" (a state of another environment)"),
            ));
        }
        for (name, saved, here) in [
            ("obs_dim", s.obs_dim, V::OBS_DIM),
            ("action_dim", s.action_dim, V::ACTION_DIM),
            ("num_waypoints", s.num_waypoints, self.cfg.num_waypoints),
            ("obs", s.obs.len(), V::OBS_DIM),
        ] {
            if saved != here {
                return Err(Error::invalid(
                    format!("{field}.{name}"),
                    if name == "obs" {
                        format!("{saved} values")
                    } else {
                        saved.to_string()
                    },
                    format!("this run's {kind} env has {here}"),
                ));
            }
        }
        let mut actuation = self.actuation.clone();
        let (mut vehicle, mut opt) = (self.vehicle.clone(), self.opt);
        match (&mut actuation, &s.actuation) {
            (Some(a), Some(saved)) => a.load(saved, &mut vehicle, &mut opt, &format!("{field}.actuation"))?,
            (None, None) => {}
            (mine, _) => return Err(Error::invalid(
                format!("{field}.actuation"),
                if mine.is_some() { "missing" } else { "present" },
                "the saved episode and this env config differ in [randomize], [noise], [motor] or [delay]",
            )),
        }
        if s.cur > 1 {
            return Err(Error::invalid(format!("{field}.cur"), s.cur, "must be 0 or 1"));
        }
        let mut course = self.course.clone();
        match (&s.course, s.status) {
            (None, Status::NotStarted) => {
                course = Course::with_lookahead(self.cfg.final_lookahead, self.cfg.lookahead_targets);
            }
            (Some(c), Status::Running | Status::Ended(_)) => {
                let f = format!("{field}.course");
                if V::PLANAR {
                    if let Some((i, p)) = c.points.iter().enumerate().find(|(_, p)| p[1] != 0.0) {
                        return Err(Error::invalid(
                            format!("{f}.points[{i}][1]"),
                            p[1],
                            "vtol2d flies in the x–z plane: every waypoint needs y = 0",
                        ));
                    }
                }
                course.load_state(c, &f)?;
                if s.status == Status::Running && course.complete() {
                    return Err(Error::invalid(
                        format!("{f}.next"),
                        c.next,
                        format!(
                            "must be below N = {} while the episode is running (every target reached ends it)",
                            course.n_targets()
                        ),
                    ));
                }
                if s.projection.segment >= course.n_targets() {
                    return Err(Error::invalid(
                        format!("{field}.projection.segment"),
                        s.projection.segment,
                        format!("must be below the {} segments of the course", course.n_targets()),
                    ));
                }
            }
            (c, st) => {
                return Err(Error::invalid(
                    format!("{field}.course"),
                    if c.is_some() { "present" } else { "missing" },
                    format!("an episode with status {st:?} needs a course exactly when it has started"),
                ))
            }
        }
        self.limits.time_limit = if course.n_targets() > 0 {
            course.n_targets() as f64 * self.cfg.time_limit_per_waypoint
        } else {
            self.cfg.time_limit()
        };
        self.course = course;
        self.status = s.status;
        self.states = [(&s.states[0]).into(), (&s.states[1]).into()];
        self.cur = s.cur;
        self.progress = s.progress.0;
        self.progress_prev = s.progress_prev.0;
        self.projection = Projection {
            segment: s.projection.segment,
            point: vec3(&s.projection.point),
            distance: s.projection.distance.0,
        };
        self.reached_in_step = s.reached_in_step;
        self.speed = s.speed.0;
        for (o, v) in self.obs.iter_mut().zip(&s.obs) {
            *o = v.0;
        }
        self.steps = s.steps;
        self.episode_return = s.episode_return.0;
        self.actuation = actuation;
        self.vehicle = vehicle;
        self.opt = opt;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::config::EnvConfig;
    use crate::env::Environment;
    use crate::env::{env_rng, Quadrotor3d, Vtol2d};

    /// Through a JSON string and back, as in a checkpoint.
    fn json_round_trip(s: &EpisodeState) -> EpisodeState {
        let text = serde_json::to_string(s).unwrap();
        serde_json::from_str(&text).unwrap()
    }

    /// Near-hover thrust with a small imbalance per step, so episodes end after a while.
    fn action(i: usize) -> [f64; 4] {
        let d = (i % 5) as f64 * 0.01;
        [1.70 + d, 1.70 - d, 1.71, 1.69]
    }

    #[test]
    fn a_restored_episode_continues_bit_for_bit() {
        let cfg = EnvConfig::quadrotor3d();
        let mut a = Quadrotor3d::new(&cfg).unwrap();
        let mut rng = env_rng(5, 0);
        a.reset(&mut rng).unwrap();
        for i in 0..30 {
            a.step(&action(i)).unwrap();
        }
        let mut b = Quadrotor3d::new(&cfg).unwrap();
        b.load_episode(&json_round_trip(&a.save_episode()), "ep").unwrap();
        assert_eq!(a.obs(), b.obs());
        assert_eq!(a.current_info(), b.current_info());
        assert_eq!(a.course().reached(), b.course().reached());
        let mut ended = false;
        for i in 30..3000 {
            let sa = a.step(&action(i)).map(|s| (s.obs.to_vec(), s.reward, s.info));
            let sb = b.step(&action(i)).map(|s| (s.obs.to_vec(), s.reward, s.info));
            match (sa, sb) {
                (Ok(x), Ok(y)) => assert_eq!(x, y, "step {i}"),
                (Err(x), Err(y)) => {
                    assert_eq!(x.to_string(), y.to_string());
                    ended = true;
                    break;
                }
                (x, y) => panic!("step {i}: {x:?} vs {y:?}"),
            }
        }
        assert!(ended, "the episode should end within 3000 steps");
        // An ended episode restores as ended (stepping it is refused the same way).
        let mut c = Quadrotor3d::new(&cfg).unwrap();
        c.load_episode(&json_round_trip(&a.save_episode()), "ep").unwrap();
        assert_eq!(c.current_info(), a.current_info());
        assert!(c.step(&action(0)).is_err());
        // Never reset: restores as not started.
        let fresh = Quadrotor3d::new(&cfg).unwrap();
        c.load_episode(&json_round_trip(&fresh.save_episode()), "ep")
            .unwrap();
        assert!(c.step(&action(0)).unwrap_err().to_string().contains("reset"));
    }

    #[test]
    fn non_finite_values_are_saved_and_restored() {
        // After a NonFinite end and the auto-reset, the stale second buffer holds the non-finite
        // state; it is saved too (it is overwritten before being read, but saved all the same).
        let cfg = EnvConfig::quadrotor3d();
        let mut a = Quadrotor3d::new(&cfg).unwrap();
        a.reset(&mut env_rng(1, 0)).unwrap();
        a.states[1].x_w.x = f64::NAN;
        a.states[1].v_b.y = f64::INFINITY;
        a.states[1].omega_b.z = f64::NEG_INFINITY;
        a.states[1].r_w[(2, 1)] = -0.0;
        let mut b = Quadrotor3d::new(&cfg).unwrap();
        b.load_episode(&json_round_trip(&a.save_episode()), "ep").unwrap();
        let (x, y) = (&b.states[1], &a.states[1]);
        assert!(x.x_w.x.is_nan());
        assert_eq!((x.v_b.y, x.omega_b.z), (f64::INFINITY, f64::NEG_INFINITY));
        assert_eq!(x.r_w[(2, 1)].to_bits(), (-0.0f64).to_bits());
        assert_eq!((x.x_w.y, x.x_w.z, x.t), (y.x_w.y, y.x_w.z, y.t));
        assert_eq!(b.states[0], a.states[0]);
        assert_eq!(b.obs(), a.obs());
    }

    #[test]
    fn states_of_another_env_are_refused_naming_the_mismatch() {
        let mut q = Quadrotor3d::new(&EnvConfig::quadrotor3d()).unwrap();
        q.reset(&mut env_rng(1, 0)).unwrap();
        let before = q.save_episode();
        let mut v = Vtol2d::new(&EnvConfig::vtol2d()).unwrap();
        v.reset(&mut env_rng(1, 0)).unwrap();
        let e = q.load_episode(&v.save_episode(), "ep").unwrap_err().to_string();
        assert!(
            e.contains("ep.env") && e.contains("vtol2d") && e.contains("quadrotor3d"),
            "{e}"
        );
        // Office uses the same vehicle but another config.
        let office = Quadrotor3d::new(&EnvConfig::office()).unwrap();
        let e = q
            .load_episode(&office.save_episode(), "ep")
            .unwrap_err()
            .to_string();
        assert!(e.contains("office"), "{e}");
        let mut bad = before.clone();
        bad.obs.pop();
        let e = q.load_episode(&bad, "ep").unwrap_err().to_string();
        assert!(e.contains("ep.obs = 20 values") && e.contains("has 21"), "{e}");
        let mut bad = before.clone();
        bad.cur = 2;
        assert!(q
            .load_episode(&bad, "ep")
            .unwrap_err()
            .to_string()
            .contains("ep.cur"));
        let mut bad = before.clone();
        bad.course = None;
        let e = q.load_episode(&bad, "ep").unwrap_err().to_string();
        assert!(e.contains("ep.course") && e.contains("missing"), "{e}");
        // A planar env refuses a course off the x–z plane.
        let mut planar = v.save_episode();
        if let Some(c) = planar.course.as_mut() {
            c.points[1][1] = 0.5;
        }
        let e = v.load_episode(&planar, "ep").unwrap_err().to_string();
        assert!(e.contains("ep.course.points[1][1]"), "{e}");
        // After all these refusals q is unchanged.
        assert_eq!(
            serde_json::to_string(&q.save_episode()).unwrap(),
            serde_json::to_string(&before).unwrap()
        );
    }
}
