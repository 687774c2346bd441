//! The waypoint course of one episode: the N + 1 points, the current target, the reached flags and
//! the projection/progress of docs/paths.md, with everything that does not depend on the position
//! precomputed at reset so that a step allocates nothing.

use crate::env::config::FinalLookahead;
use crate::error::{Error, Result};
use crate::sim::path::check_waypoints;
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Waypoints (N targets including the start point, plus the dummy last point) and the episode's
/// progress bookkeeping. Indices are 0-based: `next_target() = current_point − 1` of the original.
#[derive(Debug, Clone, Default)]
pub struct Course {
    points: Vec<Vec3>,
    /// Segment k: start `w_k`, direction `d_k = w_{k+1} − w_k` and `‖d_k‖²` (written as the
    /// original's `norm(next_gate − gate)^2`), in one array for the projection loop.
    seg: Vec<Segment>,
    /// `cum[k] = Σ_{i<k} ‖w_{i+1} − w_i‖`, summed left to right as the original's progress loop.
    cum: Vec<f64>,
    n_targets: usize,
    norm_way: f64,
    next: usize,
    reached: Vec<bool>,
    reached_count: usize,
    /// What [`Course::lookahead`] gives for the last target (env key `final_lookahead`).
    final_lookahead: FinalLookahead,
    /// How many targets ahead the observation shows (env key `lookahead_targets`, 2 or 3).
    lookahead_targets: usize,
}

#[derive(Debug, Clone, Copy, Default)]
struct Segment {
    start: Vec3,
    dir: Vec3,
    len2: f64,
}

impl Segment {
    /// `progress_along_line(w_k, w_{k+1}, x)`: `w_k + clamp(((x − w_k)·d_k)/‖d_k‖², 0, 1)·d_k`.
    #[inline]
    fn closest(&self, x: &Vec3) -> Vec3 {
        // The same t as clamp(dot/‖d‖², 0, 1) (up to the sign of a zero), dividing only when
        // the projection falls inside the segment.
        let dot = (x - self.start).dot(&self.dir);
        let t = if dot <= 0.0 {
            0.0
        } else if dot >= self.len2 {
            1.0
        } else {
            dot / self.len2
        };
        self.start + self.dir * t
    }
}

/// What a saved episode keeps of its course (for an exact `flyonic train --resume`): the N + 1
/// points and the current target. The reached flags are not stored: targets are reached strictly
/// in order, one per step, so `reached[k] = (k < next)` and `reached_count = next` always hold.
/// Everything else of a [`Course`] is recomputed from the points by the same arithmetic as at
/// reset, so it is bit-identical.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CourseState {
    /// The N + 1 points `[x, y, z]` (finite, consecutive ones distinct).
    pub points: Vec<[f64; 3]>,
    /// Index of the current target, `1..=N`.
    pub next: usize,
}

/// The closest point of the course polyline (dummy segment included) to a position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Segment index k (0-based): `w_k → w_{k+1}`.
    pub segment: usize,
    /// The projected point φ.
    pub point: Vec3,
    /// `‖x − φ‖`, the off-path distance.
    pub distance: f64,
}

impl Course {
    /// Load N + 1 points (`points.len() = n_targets + 1`) and reset the bookkeeping: target 1 is
    /// next, only the start point counts as reached. Reuses the allocations of the previous
    /// episode. Rejects degenerate lists (see [`check_waypoints`]) and a length mismatch.
    pub fn load(&mut self, n_targets: usize, points: &[Vec3], field: &str) -> Result<()> {
        if points.len() != n_targets + 1 || n_targets < 2 {
            return Err(crate::Error::invalid(
                field,
                format!("{} points", points.len()),
                format!(
                    "needs N + 1 points with N >= 2 targets (start included) and a dummy last point; \
                     N = {n_targets}"
                ),
            ));
        }
        let finite = points.iter().all(|p| p.iter().all(|v| v.is_finite()));
        let distinct = points.windows(2).all(|w| (w[1] - w[0]).norm_squared() != 0.0);
        if !(finite && distinct) {
            // Only now build the error message (the check allocates its field names).
            check_waypoints(field, points)?;
        }
        self.points.clear();
        self.points.extend_from_slice(points);
        self.n_targets = n_targets;
        self.precompute();
        self.restart();
        Ok(())
    }

    /// The saved form of this course, or `None` before the first [`Course::load`].
    pub fn save_state(&self) -> Option<CourseState> {
        if self.points.is_empty() {
            return None;
        }
        Some(CourseState {
            points: self.points.iter().map(|p| [p.x, p.y, p.z]).collect(),
            next: self.next,
        })
    }

    /// Restore a state from [`Course::save_state`]: the points are checked and loaded as by
    /// [`Course::load`] (N = `points.len() − 1`), then targets `0..next` are marked reached.
    /// On error (`field` names the input) the course is unchanged.
    pub fn load_state(&mut self, s: &CourseState, field: &str) -> Result<()> {
        let n = s.points.len().saturating_sub(1);
        if !(1..=n).contains(&s.next) {
            return Err(Error::invalid(
                format!("{field}.next"),
                s.next,
                format!("must be in 1..={n} (the course has N = {n} targets)"),
            ));
        }
        let points: Vec<Vec3> = s.points.iter().map(|p| Vec3::from(*p)).collect();
        self.load(n, &points, &format!("{field}.points"))?;
        self.next = s.next;
        for (k, r) in self.reached.iter_mut().enumerate() {
            *r = k < s.next;
        }
        self.reached_count = s.next;
        Ok(())
    }

    /// Fill the derived tables from `points`.
    fn precompute(&mut self) {
        self.seg.clear();
        self.cum.clear();
        let mut acc = 0.0;
        self.cum.push(acc);
        for k in 0..self.points.len() - 1 {
            let d = self.points[k + 1] - self.points[k];
            let n = d.norm();
            self.seg.push(Segment {
                start: self.points[k],
                dir: d,
                len2: n * n,
            });
            acc += n;
            self.cum.push(acc);
        }
        // norm_way = Σ_{i=1..N−1} ‖w_i − w_{i+1}‖: the same additions as cum up to N − 1.
        self.norm_way = self.cum[self.n_targets - 1];
    }

    /// Back to the start of the episode on the same points.
    pub fn restart(&mut self) {
        self.next = 1;
        self.reached.clear();
        self.reached.resize(self.n_targets, false);
        self.reached[0] = true;
        self.reached_count = 1;
    }

    /// Back to the start of the episode with targets `0..next` already reached (`1 ≤ next < N`;
    /// a reset on a recorded lap, `reference_starts`).
    pub fn restart_at(&mut self, next: usize) {
        debug_assert!((1..self.n_targets).contains(&next));
        self.restart();
        for r in &mut self.reached[1..next] {
            *r = true;
        }
        self.next = next;
        self.reached_count = next;
    }

    /// An empty course whose observation shows `targets` targets ahead (2 or 3, env key
    /// `lookahead_targets`), with `f` as [`Course::lookahead`] for the last target; both are kept
    /// by [`Course::load`].
    pub fn with_lookahead(f: FinalLookahead, targets: usize) -> Self {
        Course {
            final_lookahead: f,
            lookahead_targets: targets,
            ..Course::default()
        }
    }

    /// How many targets ahead the observation shows (2 or 3; 0 on a default course means 2).
    pub fn lookahead_targets(&self) -> usize {
        self.lookahead_targets
    }

    /// The point the observation shows after target `cp` (`cp < N`): `w_{cp+1}`, except for the
    /// last target (`cp = N − 1`) with [`FinalLookahead::Straight`], where it is
    /// `w_cp + (w_cp − w_{cp−1})`, the last segment continued.
    #[inline]
    pub fn lookahead(&self, cp: usize) -> Vec3 {
        let p = &self.points;
        if self.final_lookahead == FinalLookahead::Straight && cp + 1 == self.n_targets {
            p[cp] + (p[cp] - p[cp - 1])
        } else {
            p[cp + 1]
        }
    }

    /// The point the observation shows after [`Course::lookahead`] (`cp < N`, env key
    /// `lookahead_targets = 3`): `lookahead(cp + 1)` while that exists (`cp + 2 ≤ N`), else for the
    /// last target `a + (a − w_cp)` with `a = lookahead(cp)`, the shown segment repeated.
    #[inline]
    pub fn lookahead_after(&self, cp: usize) -> Vec3 {
        if cp + 2 <= self.n_targets {
            self.lookahead(cp + 1)
        } else {
            let a = self.lookahead(cp);
            a + (a - self.points[cp])
        }
    }

    /// What a privileged critic sees of the course beyond the observation (trainer key
    /// `policy.critic_course = m`; docs/training.md, A critic that sees the course): into `out`
    /// (length `3m + 1`), for `k = 1..=m`, the segment `w[i] − w[i−1]` with `i = cp + 1 + k` (the
    /// segments after the two targets the observation shows, `cp` the current target), zero where
    /// `i ≥ N` (past the last target), then the number of targets not yet reached, `N − cp`.
    pub fn course_ahead(&self, m: usize, out: &mut [f64]) {
        debug_assert_eq!(out.len(), 3 * m + 1);
        let cp = self.next;
        for k in 1..=m {
            let i = cp + 1 + k;
            let seg = if i < self.n_targets {
                self.points[i] - self.points[i - 1]
            } else {
                Vec3::zeros()
            };
            out[3 * (k - 1)..3 * k].copy_from_slice(seg.as_slice());
        }
        out[3 * m] = (self.n_targets - cp) as f64;
    }

    /// All N + 1 points.
    pub fn points(&self) -> &[Vec3] {
        &self.points
    }

    /// N, the number of targets including the start point.
    pub fn n_targets(&self) -> usize {
        self.n_targets
    }

    /// `norm_way`: the length of the N − 1 real segments \[m\].
    pub fn norm_way(&self) -> f64 {
        self.norm_way
    }

    /// Index of the current target (N when every target has been reached: then the dummy point).
    pub fn next_target(&self) -> usize {
        self.next
    }

    /// Reached flags of the N targets (`reached_goal`).
    pub fn reached(&self) -> &[bool] {
        &self.reached
    }

    /// How many targets are reached (the start point included).
    pub fn reached_count(&self) -> usize {
        self.reached_count
    }

    /// Every target reached in order.
    pub fn complete(&self) -> bool {
        self.reached_count == self.n_targets
    }

    /// The waypoint check (docs/environments.md, Step 2): only the current target, strict `<`, at most one
    /// per call. If it is reached, the next one becomes current and the distance
    /// `‖x − w_reached‖` (read by the waypoint bonus) is returned.
    #[inline]
    pub fn check_arrival(&mut self, x: &Vec3, r_tol: f64) -> Option<f64> {
        let e = x - self.points[self.next];
        // Far away (the usual case) is decided on ‖e‖² with a margin far above round-off; the
        // square root and the exact test `‖e‖ < r_tol` only run near the sphere.
        if e.norm_squared() >= r_tol * r_tol * (1.0 + 1e-9) {
            return None;
        }
        let d = e.norm();
        if d < r_tol {
            self.reached[self.next] = true;
            self.reached_count += 1;
            self.next += 1;
            Some(d)
        } else {
            None
        }
    }

    /// `calculate_progress`: project x on every segment, dummy one included,
    /// `t = clamp(((x − w_k)·d_k)/‖d_k‖², 0, 1)`, `φ_k = w_k + t·d_k`, and keep the first segment
    /// of smallest `‖x − φ_k‖` (Julia's `argmin`).
    #[inline(always)]
    pub fn project(&self, x: &Vec3) -> Projection {
        // Candidates are compared by squared distance; only when two squared distances are so
        // close that their square roots could round to the same value are the roots compared, so
        // the first of equal `‖x − φ‖` wins exactly as in the original.
        let mut seg = 0;
        let mut point = self.seg[0].closest(x);
        let mut d2 = (x - point).norm_squared();
        for (k, s) in self.seg.iter().enumerate().skip(1) {
            let phi = s.closest(x);
            let e2 = (x - phi).norm_squared();
            if e2 < d2 && (e2 < d2 * (1.0 - 1e-14) || e2.sqrt() < d2.sqrt()) {
                seg = k;
                point = phi;
                d2 = e2;
            }
        }
        Projection {
            segment: seg,
            point,
            distance: (x - point).norm(),
        }
    }

    /// The environments' progress (docs/paths.md): `Σ_{i=1..k} ‖w_i − w_{i−1}‖ + ‖w_k − φ‖`.
    #[inline]
    pub fn progress(&self, p: &Projection) -> f64 {
        self.cum[p.segment] + (self.points[p.segment] - p.point).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A course of N = 3 targets (and the dummy) on `pts`.
    fn course(pts: &[Vec3; 4]) -> Course {
        let mut c = Course::default();
        c.load(3, pts, "w").unwrap();
        c
    }

    /// Julia output (docs/paths.md): `calculate_progress(points, [12, 0, 8]) = (3, [10.844118830662813, 0,
    /// 9.474228289933471])` (1-based segment 3 = 0-based 2). The reference has 4 points, i.e.
    /// N = 3 targets and a dummy.
    #[test]
    fn projection_matches_the_recorded_example() {
        let pts = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(5.918893392910466, 0.0, 2.276704909732835),
            Vec3::new(10.512488076821521, 0.0, 9.214210390293555),
            Vec3::new(15.81883218564874, 0.0, 13.374694404403403),
        ];
        let c = course(&pts);
        let p = c.project(&Vec3::new(12.0, 0.0, 8.0));
        assert_eq!(p.segment, 2);
        assert_relative_eq!(p.point.x, 10.844118830662813, max_relative = 1e-14);
        assert_relative_eq!(p.point.z, 9.474228289933471, max_relative = 1e-14);
        // Segment distances (an independent f64 evaluation): 8.3508062, 1.9106165, 1.8733420.
        assert_relative_eq!(p.distance, 1.8733420, max_relative = 1e-7);
        // progress = ‖w1 − w0‖ + ‖w2 − w1‖ + ‖w2 − φ‖ (t₃ = 0.0624970 of segment 3).
        let l0 = (pts[1] - pts[0]).norm();
        let l1 = (pts[2] - pts[1]).norm();
        let l2 = (pts[3] - pts[2]).norm();
        assert_relative_eq!(c.progress(&p), l0 + l1 + 0.0624970 * l2, max_relative = 1e-6);
        // norm_way excludes the dummy segment.
        assert_relative_eq!(c.norm_way(), l0 + l1, max_relative = 1e-15);
    }

    /// By hand on the office track (N = 9): at the start the current target is w1, the
    /// observation shows w1 and w2, so the critic's first segment is w3 − w2 = (−8, −0.5, 0);
    /// with m = 8 the two segments past w8 are zero; at the last target only the count is left.
    #[test]
    fn course_ahead_by_hand_on_the_office_track() {
        let mut c = Course::default();
        c.load(9, &crate::sim::path::office_track(), "w").unwrap();
        c.restart();
        assert_eq!(c.next_target(), 1);
        let mut out = vec![f64::NAN; 3 * 8 + 1];
        c.course_ahead(8, &mut out);
        let want_segments = [
            [-8.0, -0.5, 0.0],
            [-3.0, -1.0, 0.0],
            [-2.0, 2.0, 0.0],
            [-1.0, 0.5, 0.0],
            [-0.5, -1.0, 0.0],
            [1.0, -2.0, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
        ];
        for (k, w) in want_segments.iter().enumerate() {
            assert_eq!(&out[3 * k..3 * k + 3], w, "segment {}", k + 1);
        }
        assert_eq!(out[24], 8.0);
        c.restart_at(7);
        let mut one = [f64::NAN; 4];
        c.course_ahead(1, &mut one);
        assert_eq!(one, [0.0, 0.0, 0.0, 2.0]);
        c.restart_at(6);
        c.course_ahead(1, &mut one);
        assert_eq!(one, [1.0, -2.0, 0.0, 3.0]);
        c.restart_at(8);
        c.course_ahead(1, &mut one);
        assert_eq!(one, [0.0, 0.0, 0.0, 1.0]);
        let mut none = [f64::NAN];
        c.restart();
        c.course_ahead(0, &mut none);
        assert_eq!(none, [8.0]);
    }

    #[test]
    fn arrival_is_strict_and_one_per_call() {
        let pts = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, 1.2),
            Vec3::new(0.0, 0.0, 5.0),
        ];
        let mut c = course(&pts);
        // Exactly r_tol away: not reached (strict <).
        assert!(c.check_arrival(&Vec3::new(0.0, 0.0, 0.5), 0.5).is_none());
        // Within both target 1 and target 2: only target 1 counts in this call.
        let d = c.check_arrival(&Vec3::new(0.0, 0.0, 1.1), 0.5).unwrap();
        assert!((d - 0.1).abs() < 1e-15);
        assert_eq!((c.next_target(), c.reached_count()), (2, 2));
        assert!(c.check_arrival(&Vec3::new(0.0, 0.0, 1.1), 0.5).is_some());
        assert!(c.complete());
        assert_eq!(c.reached(), &[true, true, true]);
        c.restart();
        assert_eq!((c.next_target(), c.reached_count()), (1, 1));
    }

    #[test]
    fn ties_go_to_the_first_segment() {
        // x = (2, −1, 0) projects onto the shared vertex (1, 0, 0) of segments 0 and 1 at the same
        // distance √2: Julia's argmin keeps segment 0 (1-based 1).
        let pts = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(5.0, 5.0, 5.0),
        ];
        let c = course(&pts);
        let p = c.project(&Vec3::new(2.0, -1.0, 0.0));
        assert_eq!(p.segment, 0);
        assert_eq!(p.point, Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(p.distance, 2f64.sqrt());
        assert_eq!(c.progress(&p), 1.0);
    }

    #[test]
    fn saved_state_restores_points_target_and_flags() {
        let pts = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.1, 0.0, 1.0),
            Vec3::new(0.3, 0.7, 1.2),
            Vec3::new(0.0, 0.0, 5.0),
        ];
        let mut c = Course::default();
        assert!(c.save_state().is_none());
        c.load(3, &pts, "w").unwrap();
        assert!(c.check_arrival(&Vec3::new(0.1, 0.0, 1.05), 0.5).is_some());
        let s = c.save_state().unwrap();
        assert_eq!(s.next, 2);
        let mut d = Course::default();
        d.load_state(&s, "course").unwrap();
        assert_eq!(d.points(), c.points());
        assert_eq!((d.next_target(), d.reached_count()), (2, 2));
        assert_eq!(d.reached(), &[true, true, false]);
        assert_eq!(d.norm_way(), c.norm_way());
        let x = Vec3::new(0.2, 0.3, 1.1);
        assert_eq!(d.progress(&d.project(&x)), c.progress(&c.project(&x)));
        // next out of range and degenerate points are refused, naming the field; d is unchanged.
        let bad = CourseState { next: 4, ..s.clone() };
        let e = d.load_state(&bad, "course").unwrap_err().to_string();
        assert!(e.contains("course.next") && e.contains("1..=3"), "{e}");
        let mut dup = s.clone();
        dup.points[2] = dup.points[1];
        let e = d.load_state(&dup, "course").unwrap_err().to_string();
        assert!(e.contains("course.points"), "{e}");
        assert_eq!((d.next_target(), d.points()), (2, c.points()));
    }

    #[test]
    fn degenerate_lists_are_rejected() {
        let mut c = Course::default();
        let p = Vec3::new(1.0, 2.0, 3.0);
        assert!(c.load(2, &[Vec3::zeros(), p, p], "w").is_err());
        assert!(c.load(2, &[Vec3::zeros(), p], "w").is_err());
        assert!(c
            .load(2, &[Vec3::zeros(), p, Vec3::new(f64::NAN, 0.0, 0.0)], "w")
            .is_err());
    }
}
