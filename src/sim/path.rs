//! Waypoint paths: projection onto the polyline, the environments' progress value, the waypoint
//! generators and the built-in office track (docs/paths.md).

use crate::error::{Error, Result};
use crate::Vec3;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// `progress_along_line(g, n, x)`: the point of segment g→n closest to x,
/// `g + clamp(((x − g)·(n − g)) / ‖n − g‖², 0, 1)·(n − g)`.
///
/// `‖n − g‖²` is evaluated as `d·d`; the original writes `norm(d)^2`, which can differ in the
/// last bit. No guard for `g == n` (NaN, as in the original).
pub fn progress_along_line(g: &Vec3, n: &Vec3, x: &Vec3) -> Vec3 {
    let d = n - g;
    // `norm(n − g)^2` as the original writes it (a square root, then squared), not `d·d`.
    let t = ((x - g).dot(&d) / d.norm().powi(2)).clamp(0.0, 1.0);
    g + d * t
}

/// Result of [`calculate_progress`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Segment index, **0-based** here: segment k joins `waypoints[k]` → `waypoints[k+1]`
    /// (the case format and Julia use k + 1).
    pub segment: usize,
    /// Closest point of that segment to x.
    pub projected: Vec3,
}

/// `calculate_progress(gates, x)`: project x on every segment (including the dummy last one) and
/// keep the closest; ties go to the first segment (Julia `argmin`):
/// `φ_k = progress_along_line(w_k, w_{k+1}, x)`, `d_k = ‖x − φ_k‖`, `k* = argmin_k d_k`
/// for k = 0 … K−2, returning `(k*, φ_{k*})`.
///
/// Needs at least two waypoints and no two equal consecutive ones (see [`check_waypoints`]); with
/// equal ones the original divides by zero.
pub fn calculate_progress(waypoints: &[Vec3], x: &Vec3) -> Projection {
    let mut best = Projection {
        segment: 0,
        projected: progress_along_line(&waypoints[0], &waypoints[1], x),
    };
    let mut best_d = (x - best.projected).norm();
    for k in 1..waypoints.len() - 1 {
        let p = progress_along_line(&waypoints[k], &waypoints[k + 1], x);
        let d = (x - p).norm();
        if d < best_d {
            best = Projection {
                segment: k,
                projected: p,
            };
            best_d = d;
        }
    }
    best
}

/// The environments' progress (docs/paths.md): the path length up to the projection,
/// `Σ_{i=1..k} ‖w_i − w_{i−1}‖ + ‖w_k − φ‖` (0-based k = `segment`).
pub fn path_progress(waypoints: &[Vec3], p: &Projection) -> f64 {
    let mut s = 0.0;
    for i in 1..=p.segment {
        s += (waypoints[i] - waypoints[i - 1]).norm();
    }
    s + (waypoints[p.segment] - p.projected).norm()
}

/// Length of the first `n_targets − 1` segments, `norm_way = Σ_{i=1..N−1} ‖w_i − w_{i+1}‖`
/// (the dummy segment after the last target is excluded).
pub fn path_length(waypoints: &[Vec3], n_targets: usize) -> f64 {
    let mut s = 0.0;
    for i in 0..n_targets.saturating_sub(1) {
        s += (waypoints[i] - waypoints[i + 1]).norm();
    }
    s
}

/// Reject paths the original cannot handle: fewer than two points, non-finite coordinates or two
/// equal consecutive waypoints (zero-length segment ⇒ division by zero in the projection).
/// `field` names the list in the error.
pub fn check_waypoints(field: &str, waypoints: &[Vec3]) -> Result<()> {
    if waypoints.len() < 2 {
        return Err(Error::invalid(
            field,
            format!("{} point(s)", waypoints.len()),
            "needs at least 2 waypoints",
        ));
    }
    for (i, w) in waypoints.iter().enumerate() {
        for (j, v) in w.iter().enumerate() {
            crate::error::ensure_finite(&format!("{field}[{i}][{j}]"), *v)?;
        }
    }
    for i in 1..waypoints.len() {
        if (waypoints[i] - waypoints[i - 1]).norm_squared() == 0.0 {
            return Err(Error::invalid(
                format!("{field}[{i}]"),
                format!("{:?}", [waypoints[i].x, waypoints[i].y, waypoints[i].z]),
                format!("must differ from {field}[{}] (zero-length segment)", i - 1),
            ));
        }
    }
    Ok(())
}

/// How one coordinate of the next waypoint is drawn from the previous one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Increment {
    /// `w_i = w_{i−1} + U(lo, hi)`: one RNG draw, `lo + (hi − lo)·u` with u ∈ [0, 1) (Distributions 0.24).
    Uniform {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// `w_i = w_{i−1} + c`: no RNG draw.
    Constant(f64),
}

impl Increment {
    fn draw(&self, rng: &mut impl Rng) -> f64 {
        match *self {
            Increment::Uniform { lo, hi } => lo + (hi - lo) * rng.random::<f64>(),
            Increment::Constant(c) => c,
        }
    }
}

/// A random waypoint generator (docs/paths.md): start point, then per point the x, y and z increments
/// drawn in that order, then optionally `w_i[y] = 0` (the 2D generators).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointGenerator {
    /// First waypoint (the start).
    pub start: [f64; 3],
    /// Increments of x, y, z.
    pub increments: [Increment; 3],
    /// Set y to 0 after drawing (the 2D generators).
    pub flatten_y: bool,
}

impl WaypointGenerator {
    /// `generate_trajectory_2D` (Utils 6c85b0f): `w_i = w_{i−1} + (U(−7, 7), 0, U(1.5, 7))`, y = 0.
    pub fn planar() -> Self {
        WaypointGenerator {
            start: [0.0; 3],
            increments: [
                Increment::Uniform { lo: -7.0, hi: 7.0 },
                Increment::Constant(0.0),
                Increment::Uniform { lo: 1.5, hi: 7.0 },
            ],
            flatten_y: true,
        }
    }

    /// The 2D `generate_trajectory` of Utils 15bd1f0: three draws U(1.5, 7) per point, then y = 0.
    /// The recorded example trajectory (validation/README.md, Recorded Julia outputs, item 3) fits this one.
    pub fn planar_forward() -> Self {
        let u = Increment::Uniform { lo: 1.5, hi: 7.0 };
        WaypointGenerator {
            start: [0.0; 3],
            increments: [u, u, u],
            flatten_y: true,
        }
    }

    /// 3D `generate_trajectory` (Utils 6c85b0f): `w_i = w_{i−1} + (U(−3, 3), U(−3, 3), U(0.5, 3))`.
    pub fn spatial() -> Self {
        WaypointGenerator {
            start: [0.0; 3],
            increments: [
                Increment::Uniform { lo: -3.0, hi: 3.0 },
                Increment::Uniform { lo: -3.0, hi: 3.0 },
                Increment::Uniform { lo: 0.5, hi: 3.0 },
            ],
            flatten_y: false,
        }
    }

    /// The 3D courses of the tailsitter (not in the original; docs/environments.md, Vtol3d): the
    /// 2D generator's increments with a lateral one of the same width, `w_i = w_{i−1} + (U(−7, 7),
    /// U(−7, 7), U(1.5, 7))`.
    pub fn vtol_spatial() -> Self {
        WaypointGenerator {
            start: [0.0; 3],
            increments: [
                Increment::Uniform { lo: -7.0, hi: 7.0 },
                Increment::Uniform { lo: -7.0, hi: 7.0 },
                Increment::Uniform { lo: 1.5, hi: 7.0 },
            ],
            flatten_y: false,
        }
    }

    /// `generate_straight_trajectory` (office-like, at ground level): start (11, 3, 0.4),
    /// `w_i = w_{i−1} + (U(−8, 0), U(−4, 4), 0)`.
    pub fn horizontal() -> Self {
        WaypointGenerator {
            start: [11.0, 3.0, 0.4],
            increments: [
                Increment::Uniform { lo: -8.0, hi: 0.0 },
                Increment::Uniform { lo: -4.0, hi: 4.0 },
                Increment::Constant(0.0),
            ],
            flatten_y: false,
        }
    }

    /// Check the ranges: finite and lo ≤ hi. `field` names the generator in errors.
    pub fn validate(&self, field: &str) -> Result<()> {
        for (i, s) in self.start.iter().enumerate() {
            crate::error::ensure_finite(&format!("{field}.start[{i}]"), *s)?;
        }
        for (axis, inc) in ["x", "y", "z"].iter().zip(&self.increments) {
            match *inc {
                Increment::Uniform { lo, hi } => {
                    crate::error::ensure_finite(&format!("{field}.increments.{axis}.lo"), lo)?;
                    crate::error::ensure_finite(&format!("{field}.increments.{axis}.hi"), hi)?;
                    if lo > hi {
                        return Err(Error::invalid(
                            format!("{field}.increments.{axis}.lo"),
                            lo,
                            format!("must be <= hi = {hi}"),
                        ));
                    }
                }
                Increment::Constant(c) => {
                    crate::error::ensure_finite(&format!("{field}.increments.{axis}"), c)?;
                }
            }
        }
        Ok(())
    }

    /// Write `n` points (start first) into `out`, reusing its allocation.
    pub fn generate_into(&self, n: usize, rng: &mut impl Rng, out: &mut Vec<Vec3>) {
        out.clear();
        if n == 0 {
            return;
        }
        let mut w = Vec3::from(self.start);
        out.push(w);
        for _ in 1..n {
            let dx = self.increments[0].draw(rng);
            let dy = self.increments[1].draw(rng);
            let dz = self.increments[2].draw(rng);
            w += Vec3::new(dx, dy, dz);
            if self.flatten_y {
                w.y = 0.0;
            }
            out.push(w);
        }
    }

    /// `n` points, start first.
    pub fn generate(&self, n: usize, rng: &mut impl Rng) -> Vec<Vec3> {
        let mut out = Vec::with_capacity(n);
        self.generate_into(n, rng, &mut out);
        out
    }
}

/// The office track of `RL_PPO_quadcopter_3D_office.ipynb`: nine targets (the first is the start)
/// and a dummy tenth point, all at z = 0.4 m.
pub fn office_track() -> Vec<Vec3> {
    const XY: [(f64, f64); 10] = [
        (11.0, 3.0),
        (7.0, 1.5),
        (5.0, 3.0),
        (-3.0, 2.5),
        (-6.0, 1.5),
        (-8.0, 3.5),
        (-9.0, 4.0),
        (-9.5, 3.0),
        (-8.5, 1.0),
        (-8.0, 0.5),
    ];
    XY.iter().map(|&(x, y)| Vec3::new(x, y, 0.4)).collect()
}

/// Number of targets of the office track (including the start point).
pub const OFFICE_TARGETS: usize = 9;
