//! The point-mass relaxation of a vehicle and the course it has to fly (docs/planning.md).
//!
//! Every vehicle of the project moves its centre of mass by `ẍ = R·F_B/m + g`, and its force has
//! at most the magnitude `T_max` of the collective thrust at the largest effective action. A
//! point mass `ẍ = u + g` with `‖u‖ ≤ a_max = T_max/m` can therefore follow every path the
//! vehicle can, and its exact minimum time is a lower bound on the vehicle's (the search of
//! [`super::search`] finds a feasible plan, not a proven minimum: docs/planning.md).

use crate::env::config::{EnvConfig, StartPosition};

use crate::env::quadrotor3d::PWM_PER_ACTION;
use crate::env::{Quadrotor, Vehicle};
use crate::error::{Error, Result};
use crate::sim::model::crazyflie_model;
use crate::Vec3;

/// The point mass `ẍ = u + g`, `‖u‖ ≤ accel_max`; `planar` restricts `u` (and the motion) to the
/// world x–z plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMass {
    /// `a_max = T_max/m` \[m/s²\].
    pub accel_max: f64,
    /// Gravity in W \[m/s²\] (its y part is 0 when `planar`).
    pub gravity: Vec3,
    /// Motion in the x–z plane only (the 2D tailsitter).
    pub planar: bool,
}

impl PointMass {
    /// Check and build: `accel_max` finite and larger than `‖g‖` (else the mass cannot even hold
    /// its height), `gravity` finite.
    pub fn new(accel_max: f64, gravity: Vec3, planar: bool) -> Result<Self> {
        for (i, g) in gravity.iter().enumerate() {
            crate::error::ensure_finite(&format!("gravity[{i}]"), *g)?;
        }
        let gravity = if planar {
            Vec3::new(gravity.x, 0.0, gravity.z)
        } else {
            gravity
        };
        if !(accel_max.is_finite() && accel_max > gravity.norm()) {
            return Err(Error::invalid(
                "accel_max",
                accel_max,
                format!(
                    "the largest thrust acceleration T_max/m must be finite and > ‖g‖ = {} m/s² \
                     (gravity stronger than the thrust: the vehicle cannot lift off)",
                    gravity.norm()
                ),
            ));
        }
        Ok(PointMass {
            accel_max,
            gravity,
            planar,
        })
    }

    /// The relaxation of the vehicle of `cfg` (docs/planning.md, The point mass):
    /// Crazyflie (quadrotor3d, office): `T_max = ‖F_B‖` of `crazyflie_model` with all four motors
    /// at the largest effective action (PWM 65535), `m` its mass, so with the corrected
    /// coefficients `a_max = 4·(a·65535² + b·65535 + c)/0.028 = 22.816 m/s²` (thrust-to-weight
    /// 2.33); vtol2d: `T_max = 2·f_max = 2.4 N`, `m = 0.150 kg`, in the x–z plane (where the
    /// restriction removes the lift); vtol3d: the same in 3D, where the wing's lift is not covered
    /// (docs/planning.md).
    pub fn for_env(cfg: &EnvConfig) -> Result<Self> {
        let (thrust, mass) = max_thrust(cfg)?;
        Self::new(thrust / mass, cfg.gravity_w(), cfg.env.is_planar())
    }
}

/// `(T_max, m)` of the vehicle of `cfg` \[N, kg\] (see [`PointMass::for_env`]).
pub fn max_thrust(cfg: &EnvConfig) -> Result<(f64, f64)> {
    if cfg.env.is_quadrotor() {
        let q = Quadrotor::from_config(cfg)?;
        let (_, effective) = q.action_spaces();
        let pwm = effective.high[0] * PWM_PER_ACTION;
        let w = crazyflie_model(&[pwm; 4], &q.params.thrust);
        Ok((w.force_b.norm(), q.params.body.mass()))
    } else {
        let v = crate::sim::params::VtolParams::eth_vtol();
        Ok((2.0 * v.f_max, v.body.mass()))
    }
}

/// What the point mass has to do: start at `start` with velocity `velocity`, then be within
/// `r_tol` of each target in order, one target per step at the earliest (as the env checks only
/// the current target, once per step), on steps of `h` seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct CourseProblem {
    /// Start position in W \[m\].
    pub start: Vec3,
    /// Start velocity in W \[m/s\] (0 in every faithful config).
    pub velocity: Vec3,
    /// The targets after the start point, in order (the env's waypoints 1..N−1; no dummy point).
    pub targets: Vec<Vec3>,
    /// Acceptance radius \[m\].
    pub r_tol: f64,
    /// Step h \[s\] of the discretisation (the env's Δt, or a fraction of it).
    pub h: f64,
}

impl CourseProblem {
    /// The course `points` (N + 1 points as the env holds them, the last one the dummy point)
    /// flown in the env of `cfg` with `substeps` planner steps per env step: start at the env's
    /// initial position (or the first waypoint) with its initial velocity `R_W·v_B`.
    pub fn for_course(cfg: &EnvConfig, points: &[Vec3], substeps: usize) -> Result<Self> {
        if points.len() < 3 {
            return Err(Error::invalid(
                "course",
                format!("{} points", points.len()),
                "needs N + 1 >= 3 points: the start waypoint, at least one target and the dummy point",
            ));
        }
        if substeps == 0 {
            return Err(Error::invalid("substeps", substeps, "must be >= 1"));
        }
        let start = match cfg.initial.position {
            StartPosition::Point(p) => Vec3::from(p),
            StartPosition::Named(_) => points[0],
        };
        let p = CourseProblem {
            start,
            velocity: cfg.initial.rotation_matrix() * Vec3::from(cfg.initial.velocity_b),
            targets: points[1..points.len() - 1].to_vec(),
            r_tol: cfg.r_tol,
            h: cfg.dt / substeps as f64,
        };
        p.validate()?;
        Ok(p)
    }

    /// Check the values: at least one target, everything finite, `r_tol > 0`, `h > 0`.
    pub fn validate(&self) -> Result<()> {
        if self.targets.is_empty() {
            return Err(Error::invalid(
                "targets",
                "none",
                "a course needs at least one target after the start (N >= 2 waypoints)",
            ));
        }
        let named = [
            ("start".to_string(), &self.start),
            ("velocity".to_string(), &self.velocity),
        ];
        let targets = self
            .targets
            .iter()
            .enumerate()
            .map(|(k, t)| (format!("targets[{k}]"), t));
        for (name, v) in named.into_iter().chain(targets) {
            for (i, x) in v.iter().enumerate() {
                crate::error::ensure_finite(&format!("{name}[{i}]"), *x)?;
            }
        }
        for (name, v) in [("r_tol", self.r_tol), ("h", self.h)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(name, v, "must be a finite number > 0"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crazyflie_and_tailsitter_limits() {
        // Corrected set: per motor 2.130295e-11·65535² + 1.032633e-6·65535 + 5.48456e-4
        // = 0.0914927 + 0.0676736 + 0.0005485 = 0.1597147 N; four motors 0.6388590 N over 0.028 kg.
        let pm = PointMass::for_env(&EnvConfig::office()).unwrap();
        assert!(
            (pm.accel_max - 0.6388590 / 0.028).abs() < 1e-4,
            "{}",
            pm.accel_max
        );
        assert!((pm.accel_max * 0.028 / (0.028 * 9.81) - 2.326).abs() < 1e-3);
        // Uncorrected: every coefficient 10× larger, the mass the same.
        let cfg = EnvConfig {
            coefficients: crate::sim::params::Coefficients::Uncorrected,
            ..EnvConfig::quadrotor3d()
        };
        let un = PointMass::for_env(&cfg).unwrap();
        assert!((un.accel_max / pm.accel_max - 10.0).abs() < 1e-12);
        // ETH tailsitter: 2 · 1.2 N / 0.150 kg = 16 m/s², planar.
        let v = PointMass::for_env(&EnvConfig::vtol2d()).unwrap();
        assert!((v.accel_max - 16.0).abs() < 1e-12 && v.planar);
    }

    #[test]
    fn gravity_above_the_thrust_is_refused() {
        let e = PointMass::new(9.0, Vec3::new(0.0, 0.0, -9.81), false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("accel_max") && e.contains("9.81"), "{e}");
        assert!(PointMass::new(f64::NAN, Vec3::zeros(), false).is_err());
    }
}
