//! A seeded random search for speed: gain sets flown on one lap of an env (the office track),
//! ranked by completion time. `flyonic tune-pid` runs it; [`crate::control::CascadeParams::tuned`] is its
//! result.

use crate::control::crazyflie_cascade::{CascadeParams, RateFeedback};
use crate::control::waypoint_follower::PidController;
use crate::env::config::EnvConfig;
use crate::env::{make_env, Controller, StepInfo};
use crate::error::Result;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A gain set and look-ahead to try.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Candidate {
    /// Cascade parameters.
    pub params: CascadeParams,
    /// Look-ahead \[m\] of the set-point.
    pub lookahead: f64,
}

/// The end of one lap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lap {
    /// The env's `info` after the last step.
    pub info: StepInfo,
}

impl Lap {
    /// Lower is better: the completion time \[s\] on success, else
    /// `100 + 10·(N − reached) − progress/norm_way` (more targets, then more progress, rank higher).
    pub fn score(&self) -> f64 {
        let i = &self.info;
        i.completion_time.unwrap_or_else(|| {
            100.0 + 10.0 * (i.n_targets - i.reached) as f64 - i.progress / i.path_length.max(1e-9)
        })
    }
}

impl std::fmt::Display for Lap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let i = &self.info;
        match i.completion_time {
            Some(t) => write!(f, "lap {t:.3} s"),
            None => write!(
                f,
                "reached {}/{} at t = {:.3} s ({})",
                i.reached,
                i.n_targets,
                i.t,
                i.end.map_or("running".into(), |e| e.to_string())
            ),
        }
    }
}

/// One episode of `cfg` (its first course for seed 0) flown by `candidate`.
pub fn fly_lap(cfg: &EnvConfig, candidate: &Candidate) -> Result<Lap> {
    let mut env = make_env(cfg)?;
    let mut ctrl = PidController::new(candidate.params, cfg.dt, candidate.lookahead)?;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut obs = env.reset(&mut rng)?.to_vec();
    let mut action = [0.0; 4];
    loop {
        ctrl.act(&obs, &mut action);
        let step = env.step(&action)?;
        if step.done() {
            return Ok(Lap { info: step.info });
        }
        obs.copy_from_slice(step.obs);
    }
}

/// The box searched: each range `(lo, hi)`, mapped from a point `u` of the unit cube
/// log-uniformly for the gains and linearly for the rest; the same value goes to both roll and
/// pitch (and to x and y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSpace {
    /// Position P gain. Default: (1, 20).
    pub position_kp: (f64, f64),
    /// Body x/y velocity P gain \[deg per m/s\]. Default: (5, 100).
    pub velocity_xy_kp: (f64, f64),
    /// Roll and pitch angle limit \[deg\] (linear). Default: (20, 70).
    pub tilt_limit_deg: (f64, f64),
    /// Roll/pitch attitude P gain. Default: (0.5, 20).
    pub attitude_kp: (f64, f64),
    /// Roll/pitch rate P gain. Default: (5, 500).
    pub rate_kp: (f64, f64),
    /// Roll/pitch rate I gain. Default: (1, 500).
    pub rate_ki: (f64, f64),
    /// Roll/pitch rate D gain (linear). Default: (0, 2).
    pub rate_kd: (f64, f64),
    /// Thrust base \[PWM\] (linear). Default: (30000, 50000).
    pub thrust_base: (f64, f64),
    /// Body-velocity limit \[m/s\] (linear). Default: (2, 20).
    pub velocity_limit: (f64, f64),
    /// Look-ahead \[m\] (linear). Default: (0, 3).
    pub lookahead: (f64, f64),
}

impl Default for SearchSpace {
    fn default() -> Self {
        SearchSpace {
            position_kp: (1.0, 20.0),
            velocity_xy_kp: (5.0, 100.0),
            tilt_limit_deg: (20.0, 70.0),
            attitude_kp: (0.5, 20.0),
            rate_kp: (5.0, 500.0),
            rate_ki: (1.0, 500.0),
            rate_kd: (0.0, 2.0),
            thrust_base: (30000.0, 50000.0),
            velocity_limit: (2.0, 20.0),
            lookahead: (0.0, 3.0),
        }
    }
}

/// Coordinates of a search point: the ten ranges of [`SearchSpace`] and the rate-feedback
/// switch (`u < 0.5`: deg/s).
pub const DIMS: usize = 11;

fn linear(u: f64, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * u
}

fn log(u: f64, (lo, hi): (f64, f64)) -> f64 {
    (lo.ln() + (hi.ln() - lo.ln()) * u).exp()
}

impl SearchSpace {
    /// The candidate at `u` ∈ [0, 1]^11: upstream gains with the searched ones replaced.
    pub fn candidate(&self, u: &[f64; DIMS]) -> Candidate {
        let mut p = CascadeParams::upstream();
        p.position.kp = log(u[0], self.position_kp);
        p.velocity_xy.kp = log(u[1], self.velocity_xy_kp);
        let tilt = linear(u[2], self.tilt_limit_deg);
        (p.roll_limit_deg, p.pitch_limit_deg) = (tilt, tilt);
        p.attitude_roll_pitch.kp = log(u[3], self.attitude_kp);
        p.rate_roll_pitch.kp = log(u[4], self.rate_kp);
        p.rate_roll_pitch.ki = log(u[5], self.rate_ki);
        p.rate_roll_pitch.kd = linear(u[6], self.rate_kd);
        p.thrust_base = linear(u[7], self.thrust_base);
        p.velocity_limit = Some(linear(u[8], self.velocity_limit));
        p.rate_feedback = if u[10] < 0.5 {
            RateFeedback::Degrees
        } else {
            RateFeedback::Radians
        };
        Candidate {
            params: p,
            lookahead: linear(u[9], self.lookahead),
        }
    }
}

/// `evaluations` candidates on one lap of `cfg`, drawn from `ChaCha8Rng::seed_from_u64(seed)`:
/// first the upstream gains, then the first half uniform points of the unit cube, the second half
/// the best point so far moved by U(−0.05, 0.05) per coordinate (clamped to the cube). Calls
/// `report(k, candidate, lap)` on every improvement and returns the best candidate (lowest
/// [`Lap::score`]).
pub fn random_search(
    cfg: &EnvConfig,
    space: &SearchSpace,
    evaluations: usize,
    seed: u64,
    mut report: impl FnMut(usize, &Candidate, &Lap),
) -> Result<Candidate> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut best = Candidate {
        params: CascadeParams::upstream(),
        lookahead: 0.0,
    };
    let mut best_u = [0.5; DIMS];
    let mut best_score = f64::INFINITY;
    for k in 0..evaluations {
        let mut u: [f64; DIMS] = std::array::from_fn(|_| rng.random::<f64>());
        if 2 * k >= evaluations {
            for (x, b) in u.iter_mut().zip(&best_u) {
                *x = (b + 0.1 * (*x - 0.5)).clamp(0.0, 1.0);
            }
        }
        let c = if k == 0 { best } else { space.candidate(&u) };
        let lap = fly_lap(cfg, &c)?;
        if lap.score() < best_score {
            (best_score, best, best_u) = (lap.score(), c, u);
            report(k, &c, &lap);
        }
    }
    Ok(best)
}
