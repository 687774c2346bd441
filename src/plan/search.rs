//! The outer search: the fewest steps `n` for which it finds feasible passage steps
//! `j_1 < … < j_M = n` (docs/planning.md, The search). The search over the passage steps is
//! local, so a step count it gives up on may still be feasible: the result is a feasible plan, an
//! upper estimate of the point-mass minimum.
//!
//! Feasibility is monotone in `n` (a feasible plan with one more hover step `u = −g` in front is
//! feasible for `n + 1`), so `n` is found by doubling and bisection. For each `n` the passage
//! steps are improved by a pattern search on the inner solver's `r*`: move one `j_m` by ±δ while
//! that lowers `r*`, halve δ when no move helps, stop at δ = 1 or as soon as `r* < r_tol`. The
//! search's "infeasible" is not monotone (it depends on where the pattern search starts), so after
//! the bisection `n − 1` is tried again from the passages of the last plan found, and again one
//! step lower after each success.

use crate::error::{Error, Result};
use crate::plan::feasibility::{Bounds, Feasibility};
use crate::plan::model::{CourseProblem, PointMass};
use crate::Vec3;

/// Limits of the search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOptions {
    /// Most primal–dual iterations per inner solve (default: 20000).
    pub max_iterations: usize,
    /// Most steps a plan may take (default: 100000).
    pub max_steps: usize,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            max_iterations: 20_000,
            max_steps: 100_000,
        }
    }
}

/// The fewest feasible steps and what the search found there.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// Passage steps `j_1 < … < j_M = n`.
    pub passage_steps: Vec<usize>,
    /// Thrust accelerations `u_0 … u_{n−1}` \[m/s²\].
    pub accelerations: Vec<Vec3>,
    /// The inner bounds at the result (`upper < r_tol`).
    pub bounds: Bounds,
    /// The smallest `r*` upper bound the search reached with `n − 1` steps (≥ r_tol) \[m\].
    pub miss_one_step_less: f64,
    /// Inner solves run in all.
    pub solves: usize,
}

struct Search<'a> {
    solver: Feasibility,
    goal: f64,
    tol: f64,
    opts: &'a SearchOptions,
    solves: usize,
}

/// `steps` made strictly increasing in `1..=n` with `j_M = n` (each at least one after the one
/// before, each leaving room for the ones after).
fn repair(steps: &mut [usize], n: usize) {
    let m = steps.len();
    steps[m - 1] = n;
    for i in 0..m {
        let lo = if i == 0 { 1 } else { steps[i - 1] + 1 };
        steps[i] = steps[i].clamp(lo, n - (m - 1 - i));
    }
}

impl Search<'_> {
    fn solve(&mut self, steps: &[usize]) -> Bounds {
        self.solves += 1;
        self.solver.set_passages(steps);
        self.solver.solve(self.goal, self.tol, self.opts.max_iterations)
    }

    /// Pattern search on the passage steps for a fixed `n = steps[M−1]`: the best steps, their
    /// bounds, and the accelerations when `upper < goal`.
    fn improve(&mut self, mut cur: Vec<usize>) -> (Vec<usize>, Bounds, Option<Vec<Vec3>>) {
        let n = cur[cur.len() - 1];
        let mut best = self.solve(&cur);
        if best.upper < self.goal {
            return (cur, best, Some(self.solver.accelerations()));
        }
        let mut delta = (n / 16).max(1);
        loop {
            let mut improved = false;
            for i in 0..cur.len() - 1 {
                for up in [false, true] {
                    let mut cand = cur.clone();
                    let lo = if i == 0 { 1 } else { cand[i - 1] + 1 };
                    let target = if up {
                        cand[i] + delta
                    } else {
                        cand[i].saturating_sub(delta)
                    };
                    let moved = target.clamp(lo, cand[i + 1] - 1);
                    if moved == cand[i] {
                        continue;
                    }
                    cand[i] = moved;
                    let b = self.solve(&cand);
                    if b.upper < self.goal {
                        return (cand, b, Some(self.solver.accelerations()));
                    }
                    if b.upper < best.upper - self.tol * 0.1 {
                        cur = cand;
                        best = b;
                        improved = true;
                        break;
                    }
                }
            }
            if !improved {
                if delta == 1 {
                    return (cur, best, None);
                }
                delta = (delta / 2).max(1);
            }
        }
    }
}

/// The passages of `n` steps placed in proportion to the path length up to each target.
fn proportional(problem: &CourseProblem, n: usize) -> Vec<usize> {
    let mut cum = Vec::with_capacity(problem.targets.len());
    let mut acc = 0.0;
    let mut prev = problem.start;
    for t in &problem.targets {
        acc += (t - prev).norm();
        cum.push(acc);
        prev = *t;
    }
    let total = acc.max(f64::MIN_POSITIVE);
    let mut steps: Vec<usize> = cum
        .iter()
        .map(|c| (c / total * n as f64).round() as usize)
        .collect();
    repair(&mut steps, n);
    steps
}

/// `known` (the passages of a plan with `steps[M−1]` steps) scaled to `n` steps.
fn rescaled(known: &[usize], n: usize) -> Vec<usize> {
    let from = known[known.len() - 1] as f64;
    let mut steps: Vec<usize> = known
        .iter()
        .map(|&j| (j as f64 * n as f64 / from).round() as usize)
        .collect();
    repair(&mut steps, n);
    steps
}

/// Find the fewest steps (module docs). Errors if no plan within `opts.max_steps` is found.
pub fn fewest_steps(problem: &CourseProblem, pm: &PointMass, opts: &SearchOptions) -> Result<SearchResult> {
    problem.validate()?;
    let m = problem.targets.len();
    let mut s = Search {
        solver: Feasibility::new(problem, pm),
        goal: problem.r_tol * (1.0 - 1e-9),
        tol: problem.r_tol * 1e-4,
        opts,
        solves: 0,
    };
    // A first guess from below: the whole polyline, length L, as one straight line from rest at
    // full thrust, √(2L/a_max); then 10 % more until feasible.
    let mut prev = problem.start;
    let mut length = 0.0;
    for t in &problem.targets {
        length += (t - prev).norm();
        prev = *t;
    }
    let t_guess = (2.0 * length / pm.accel_max).sqrt();
    let mut hi = ((t_guess / problem.h).ceil() as usize).max(m);
    let (mut hi_steps, mut hi_bounds, mut hi_accel);
    let mut lo = m - 1; // fewer than M steps cannot hold M passages
    loop {
        if hi > opts.max_steps {
            return Err(Error::invalid(
                "course",
                format!("no plan within {} steps", opts.max_steps),
                "the point mass found no way through the targets; check r_tol and the thrust limit",
            ));
        }
        let (steps, b, accel) = s.improve(proportional(problem, hi));
        if let Some(a) = accel {
            (hi_steps, hi_bounds, hi_accel) = (steps, b, a);
            break;
        }
        lo = hi;
        hi = hi + hi / 10 + 1;
    }
    let mut miss = f64::INFINITY;
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        let (steps, b, accel) = s.improve(rescaled(&hi_steps, mid));
        match accel {
            Some(a) => {
                (hi, hi_steps, hi_bounds, hi_accel) = (mid, steps, b, a);
                miss = f64::INFINITY;
            }
            None => {
                lo = mid;
                if mid == hi - 1 {
                    miss = b.upper;
                }
            }
        }
    }
    // The probe with one step fewer starts from the passages of the plan found last, not those of
    // the bisection's failed try there, and may succeed: then that plan is taken and the probe
    // repeated, so that `miss_one_step_less` is always a miss (≥ r_tol).
    while miss.is_infinite() && hi > m {
        let (steps, b, accel) = s.improve(rescaled(&hi_steps, hi - 1));
        match accel {
            Some(a) => (hi, hi_steps, hi_bounds, hi_accel) = (hi - 1, steps, b, a),
            None => miss = b.upper,
        }
    }
    Ok(SearchResult {
        passage_steps: hi_steps,
        accelerations: hi_accel,
        bounds: hi_bounds,
        miss_one_step_less: miss,
        solves: s.solves,
    })
}
