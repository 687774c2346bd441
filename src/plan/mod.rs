//! A point-mass reference for the completion time of a course: the fastest point-mass plan the
//! search finds (`flyonic plan`, docs/planning.md).
//!
//! [`model`] relaxes the vehicle to a point mass `ẍ = u + g`, `‖u‖ ≤ T_max/m` (whose exact
//! minimum time would bound the vehicle's from below), [`feasibility`] decides for fixed passage
//! steps how close that mass can come to every target (a convex problem with certificates both
//! ways), [`search`] looks for the fewest steps by a local search over the passage steps (so its
//! value is a feasible plan's time, not a proven minimum), and [`gap`] divides flown completion
//! times by the reference of their course (`flyonic eval`).

pub mod feasibility;
pub mod gap;
pub mod model;
pub mod search;

pub use model::{CourseProblem, PointMass};
pub use search::SearchOptions;

use crate::error::Result;
use crate::Vec3;

/// A minimum-time point-mass plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Step h \[s\].
    pub h: f64,
    /// Steps n: the reference is `n·h`.
    pub steps: usize,
    /// The reference `n·h` \[s\].
    pub time: f64,
    /// Step at which each target is passed (`j_1 < … < j_M = n`).
    pub passage_steps: Vec<usize>,
    /// `j_m·h` \[s\].
    pub passage_times: Vec<f64>,
    /// Distance to each target at its passage (< r_tol) \[m\].
    pub passage_distances: Vec<f64>,
    /// Thrust accelerations `u_k`, `k < n` (‖u_k‖ ≤ a_max) \[m/s²\].
    pub accelerations: Vec<Vec3>,
    /// Positions `x_0 … x_n` \[m\].
    pub positions: Vec<Vec3>,
    /// Velocities `v_0 … v_n` \[m/s\].
    pub velocities: Vec<Vec3>,
    /// Largest `‖v_k‖` \[m/s\].
    pub peak_speed: f64,
    /// How close the search came to every target with one step fewer (≥ r_tol) \[m\].
    pub miss_one_step_less: f64,
    /// Inner solves the search ran.
    pub solves: usize,
}

/// Plan `problem` for `pm`: the fewest steps of [`search::fewest_steps`], then the states by the
/// env's update `v_{k+1} = v_k + h·(u_k + g)`, `x_{k+1} = x_k + h·v_{k+1}`.
pub fn plan(problem: &CourseProblem, pm: &PointMass, opts: &SearchOptions) -> Result<Plan> {
    let r = search::fewest_steps(problem, pm, opts)?;
    let h = problem.h;
    let mut positions = Vec::with_capacity(r.accelerations.len() + 1);
    let mut velocities = Vec::with_capacity(r.accelerations.len() + 1);
    let (mut x, mut v) = (problem.start, problem.velocity);
    positions.push(x);
    velocities.push(v);
    for u in &r.accelerations {
        v += (u + pm.gravity) * h;
        x += v * h;
        positions.push(x);
        velocities.push(v);
    }
    let passage_distances = r
        .passage_steps
        .iter()
        .zip(&problem.targets)
        .map(|(&j, t)| (positions[j] - t).norm())
        .collect();
    Ok(Plan {
        h,
        steps: r.accelerations.len(),
        time: r.accelerations.len() as f64 * h,
        passage_times: r.passage_steps.iter().map(|&j| j as f64 * h).collect(),
        passage_steps: r.passage_steps,
        passage_distances,
        accelerations: r.accelerations,
        peak_speed: velocities.iter().map(|v| v.norm()).fold(0.0, f64::max),
        positions,
        velocities,
        miss_one_step_less: r.miss_one_step_less,
        solves: r.solves,
    })
}
