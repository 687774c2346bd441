//! The single-environment interface, in Gymnasium's shape: `reset(rng) → obs`,
//! `step(action) → {obs, reward, terminated, truncated, info}`, and queryable spaces.

use crate::env::config::EnvConfig;
use crate::env::course::Course;
use crate::env::kind::EnvKind;
use crate::env::perturb::config::Scales;
use crate::env::termination::EndReason;
use crate::error::Result;
use crate::sim::integrate::RigidBodyState;
use crate::Vec3;
use rand::RngCore;

/// A box `[low_i, high_i]` per component (`±inf` for unbounded).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxSpace {
    /// Lower bounds.
    pub low: Vec<f64>,
    /// Upper bounds.
    pub high: Vec<f64>,
}

impl BoxSpace {
    /// Number of components.
    pub fn dim(&self) -> usize {
        self.low.len()
    }

    /// `n` unbounded components.
    pub fn unbounded(n: usize) -> Self {
        BoxSpace {
            low: vec![f64::NEG_INFINITY; n],
            high: vec![f64::INFINITY; n],
        }
    }

    /// Whether `x` lies inside (componentwise, bounds included).
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.dim()
            && x.iter()
                .zip(self.low.iter().zip(&self.high))
                .all(|(v, (l, h))| l <= v && v <= h)
    }

    /// The value to use for `a` as component `j`, if `a` lies in its bounds in `a`'s own
    /// precision: `a` itself inside `[low, high]`; the bound where `a` lies outside but rounds to
    /// the same float32 as the bound (a float32 action such as `high.astype(float32)` is one
    /// float32 rounding away from an f64 bound); `None` otherwise (and for NaN). The one rule the
    /// bindings check actions with.
    pub fn admit(&self, j: usize, a: f64) -> Option<f64> {
        let (lo, hi) = (self.low[j], self.high[j]);
        if lo <= a && a <= hi {
            return Some(a);
        }
        let a32 = a as f32;
        ((lo as f32) <= a32 && a32 <= (hi as f32)).then(|| a.clamp(lo, hi))
    }

    /// Component `j` of the point that the normalised value `u` ∈ [−1, 1] names: −1 is `low`, +1
    /// `high` (exactly), linear in between; `u` outside [−1, 1] gives the nearer bound.
    pub fn from_unit(&self, j: usize, u: f64) -> f64 {
        let (lo, hi) = (self.low[j], self.high[j]);
        if u >= 1.0 {
            hi
        } else if u <= -1.0 {
            lo
        } else {
            (lo + (u + 1.0) * 0.5 * (hi - lo)).clamp(lo, hi)
        }
    }
}

/// Sizes, bounds and names of an environment's observation and action.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSpec {
    /// Which environment.
    pub kind: EnvKind,
    /// Observations are unbounded f64 vectors of this length.
    pub observation_space: BoxSpace,
    /// The declared action space of the original (`0..1` ×4 in 3D, `0..2` ×2 in 2D). Declarative
    /// only, as in the original: actions are raw, unclipped policy outputs.
    pub action_space: BoxSpace,
    /// The range that has an effect: 3D `[0, 65535/22000]` (PWM = 22000·a clamped to
    /// [0, 65535]), 2D `[f_min, f_max] = [0.1, 1.2]` N (clamped inside `vtol_model`).
    pub effective_action_space: BoxSpace,
    /// Name of each observation entry.
    pub observation_names: &'static [&'static str],
    /// Name of each action entry.
    pub action_names: &'static [&'static str],
}

impl EnvSpec {
    /// Length of one observation.
    pub fn obs_dim(&self) -> usize {
        self.observation_space.dim()
    }
    /// Length of one action.
    pub fn action_dim(&self) -> usize {
        self.action_space.dim()
    }
}

/// Gymnasium's `info`: what a step (or reset) leaves behind besides the observation and reward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Simulated time \[s\].
    pub t: f64,
    /// Steps taken in this episode.
    pub steps: usize,
    /// Targets reached so far, the start point included (1 after reset; N on success).
    pub reached: usize,
    /// N, the number of targets including the start point.
    pub n_targets: usize,
    /// A target was reached in this step.
    pub reached_in_step: bool,
    /// Progress along the path (docs/paths.md) \[m\].
    pub progress: f64,
    /// Length of the real path, `norm_way` \[m\].
    pub path_length: f64,
    /// Speed `‖v_B‖` \[m/s\].
    pub speed: f64,
    /// Distance to the path, `‖x_W − φ‖` \[m\].
    pub off_path: f64,
    /// Sum of the rewards of this episode so far.
    pub episode_return: f64,
    /// Completion time t_end \[s\], once every target is reached.
    pub completion_time: Option<f64>,
    /// Why the episode ended, once it has.
    pub end: Option<EndReason>,
}

/// The result of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step<'a> {
    /// Observation after the step.
    pub obs: &'a [f64],
    /// Reward of the step (docs/environments.md, Reward).
    pub reward: f64,
    /// A terminal condition holds (body rate, speed, floor, off path, success).
    pub terminated: bool,
    /// Only the time limit holds. The faithful training default treats this as terminal too
    /// (`terminated || truncated` ends the episode without bootstrapping, as the original did).
    pub truncated: bool,
    /// Everything else.
    pub info: StepInfo,
}

impl Step<'_> {
    /// The original's `done`.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// One environment: Quadrotor3d (also Office) or Vtol2d.
pub trait Environment: Send {
    /// Sizes, bounds and names.
    fn spec(&self) -> EnvSpec;
    /// The configuration it was built from.
    fn config(&self) -> &EnvConfig;
    /// Start an episode: draw the waypoints from `rng` (generators) or take the fixed list, set the
    /// initial state and return the first observation.
    fn reset(&mut self, rng: &mut dyn RngCore) -> Result<&[f64]>;
    /// Start an episode on the given N + 1 waypoints (the last one is the dummy point; N is taken
    /// from the list). Degenerate lists are errors.
    fn reset_with_waypoints(&mut self, waypoints: &[Vec3]) -> Result<&[f64]>;
    /// Apply one raw policy output. Errors: wrong length, a NaN/±inf entry, or an episode that
    /// has ended (or not started).
    fn step(&mut self, action: &[f64]) -> Result<Step<'_>>;
    /// The current observation.
    fn observation(&self) -> &[f64];
    /// The current `info`.
    fn info(&self) -> StepInfo;
    /// The rigid-body state.
    fn body(&self) -> &RigidBodyState;
    /// The waypoint course of the episode.
    fn course(&self) -> &Course;
    /// The projected point φ of the last step (after reset: of the start position; the original
    /// leaves (0, 0, 0) there, which nothing reads).
    fn projected(&self) -> Vec3;
    /// The parameter scales drawn for this episode, when the config randomises any
    /// (docs/environments.md, Domain randomisation). Default: `None`.
    fn drawn(&self) -> Option<Scales> {
        None
    }
    /// The episode in progress (body states, course, counters, the optional dynamics' state) as
    /// JSON, for an exact copy of the env (the Python bindings pickle envs with it). The course RNG
    /// is the caller's and not part of it.
    fn save_state(&self) -> serde_json::Value;
    /// Continue the episode of [`Environment::save_state`] of an env built from the same config;
    /// errors (the env unchanged) on a state that does not parse or fit.
    fn load_state(&mut self, state: &serde_json::Value) -> Result<()>;
}

#[cfg(test)]
mod tests {
    use super::BoxSpace;

    #[test]
    fn admit_takes_float32_roundings_of_the_bounds_and_nothing_beyond() {
        let b = BoxSpace {
            low: vec![0.1],
            high: vec![65535.0 / 22000.0],
        };
        let hi32 = b.high[0] as f32 as f64;
        assert!(hi32 > b.high[0]);
        assert_eq!(b.admit(0, hi32), Some(b.high[0]));
        assert_eq!(b.admit(0, 0.1f32 as f64), Some(0.1f32 as f64));
        assert_eq!(b.admit(0, 1.0), Some(1.0));
        let next32 = f32::from_bits((b.high[0] as f32).to_bits() + 1) as f64;
        assert_eq!(b.admit(0, next32), None);
        assert_eq!(b.admit(0, 0.0), None);
        assert_eq!(b.admit(0, f64::NAN), None);
    }

    #[test]
    fn from_unit_maps_the_ends_exactly() {
        let b = BoxSpace {
            low: vec![0.1],
            high: vec![1.2],
        };
        assert_eq!(b.from_unit(0, -1.0), 0.1);
        assert_eq!(b.from_unit(0, 1.0), 1.2);
        assert!((b.from_unit(0, 0.0) - 0.65).abs() < 1e-15);
        assert_eq!(b.from_unit(0, 3.0), 1.2);
    }
}
