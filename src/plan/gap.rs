//! The optimality gap of `flyonic eval`: each successful episode's completion time over the
//! point-mass reference of its course (docs/planning.md, The optimality gap), or over a given
//! reference time per course (`flyonic eval --reference`: the full model's, docs/planning.md,
//! "The full model's limit").

use crate::env::{env_rng, make_env, EnvConfig, EpisodeSummary};
use crate::error::{Error, Result};
use crate::plan::{plan, CourseProblem, PointMass, SearchOptions};
use crate::Vec3;

/// The courses `flyonic eval` flies with a vector env of `cfg`, `n_envs` envs and `seed`, in the
/// order of its episode summaries: env i flies its first `⌊K/N⌋ + [i < K mod N]` episodes, each on
/// the next course of its own stream [`env_rng`]`(seed, i)`; they are drawn again here by the
/// env's own reset.
pub fn episode_courses(cfg: &EnvConfig, n_envs: usize, seed: u64, episodes: usize) -> Result<Vec<Vec<Vec3>>> {
    let mut env = make_env(cfg)?;
    let mut courses = Vec::with_capacity(episodes);
    for i in 0..n_envs {
        let mut rng = env_rng(seed, i);
        for _ in 0..episodes / n_envs + usize::from(i < episodes % n_envs) {
            env.reset(&mut rng)?;
            courses.push(env.course().points().to_vec());
        }
    }
    Ok(courses)
}

/// The order in which `flyonic eval --trajectories` reports K given courses flown by
/// `min(n_envs, K)` envs (env i flies courses i, i + n, i + 2n, …; its episodes come in a block).
pub fn given_course_order(k: usize, n_envs: usize) -> Vec<usize> {
    let n = n_envs.min(k).max(1);
    (0..n).flat_map(|i| (i..k).step_by(n)).collect()
}

/// References and gaps of one evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct Gaps {
    /// Per episode: the point-mass reference of its course \[s\] (successes only).
    pub references: Vec<Option<f64>>,
    /// Per episode: `t_end / reference` (successes only; below 1 where the flight beat the
    /// planner's local search).
    pub gaps: Vec<Option<f64>>,
    /// Mean gap over the successes (NaN without one).
    pub mean: f64,
    /// Smallest gap (NaN without one).
    pub min: f64,
    /// Distinct courses planned (or looked up).
    pub planned: usize,
    /// What the references are.
    pub source: ReferenceSource,
}

/// Where the references of a [`Gaps`] come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceSource {
    /// The point-mass planner (`flyonic plan`).
    PointMass,
    /// Given times per course: the full model's minimum-time plans (`flyonic.min_time`).
    FullModel,
}

impl ReferenceSource {
    /// The name in `--json` (`"reference_kind"`) and in Python's `evaluate`: `point_mass` or
    /// `full_model`.
    pub fn name(self) -> &'static str {
        match self {
            ReferenceSource::PointMass => "point_mass",
            ReferenceSource::FullModel => "full_model",
        }
    }
}

/// `norm_way` of a course (the env's path length: the N − 1 real segments).
fn path_length(points: &[Vec3]) -> f64 {
    points[..points.len() - 1]
        .windows(2)
        .map(|w| (w[1] - w[0]).norm())
        .sum()
}

/// Plan the course of every successful episode (`courses[k]` is the course of `episodes[k]`; equal
/// courses are planned once) on the env's own step and divide its completion time by the reference.
/// A course whose path length differs from the episode's is refused (the courses were not the
/// flown ones). The distinct courses are planned on up to `threads` threads (each plan is
/// independent and deterministic, so the result does not depend on `threads`).
pub fn gaps(
    cfg: &EnvConfig,
    courses: &[Vec<Vec3>],
    episodes: &[EpisodeSummary],
    threads: usize,
) -> Result<Gaps> {
    gaps_against(courses, episodes, ReferenceSource::PointMass, |distinct| {
        Ok(plan_all(cfg, distinct, threads)?.into_iter().map(Some).collect())
    })
}

/// [`gaps`] with the references of the given `(course, time)` pairs, found by equal course
/// points; a success whose course has none gets no gap.
pub fn gaps_given(
    courses: &[Vec<Vec3>],
    episodes: &[EpisodeSummary],
    given: &[(Vec<Vec3>, f64)],
) -> Result<Gaps> {
    gaps_against(courses, episodes, ReferenceSource::FullModel, |distinct| {
        Ok(distinct
            .iter()
            .map(|c| given.iter().find(|(g, _)| g.as_slice() == *c).map(|(_, t)| *t))
            .collect())
    })
}

/// The gaps with the references `reference_of` gives for the distinct courses of the successes
/// (none for a course it has none for).
fn gaps_against(
    courses: &[Vec<Vec3>],
    episodes: &[EpisodeSummary],
    source: ReferenceSource,
    reference_of: impl FnOnce(&[&[Vec3]]) -> Result<Vec<Option<f64>>>,
) -> Result<Gaps> {
    if courses.len() != episodes.len() {
        return Err(Error::Other(format!(
            "{} courses for {} episodes: the optimality gap needs the course of every episode",
            courses.len(),
            episodes.len()
        )));
    }
    // Which distinct course each success flew, in order of first appearance.
    let mut distinct: Vec<&[Vec3]> = Vec::new();
    let mut which = Vec::with_capacity(episodes.len());
    for (k, (course, e)) in courses.iter().zip(episodes).enumerate() {
        let len = path_length(course);
        if (len - e.path_length).abs() > 1e-9 * len.max(1.0) {
            return Err(Error::Other(format!(
                "episode {k}: its path length {} m is not that of the course drawn again for it ({len} m); \
                 the optimality gap needs the flown courses",
                e.path_length
            )));
        }
        which.push(e.success.then(|| {
            distinct
                .iter()
                .position(|c| *c == course.as_slice())
                .unwrap_or_else(|| {
                    distinct.push(course);
                    distinct.len() - 1
                })
        }));
    }
    let planned = reference_of(&distinct)?;
    let references: Vec<Option<f64>> = which.iter().map(|w| w.and_then(|i| planned[i])).collect();
    let gaps: Vec<Option<f64>> = references
        .iter()
        .zip(episodes)
        .map(|(b, e)| b.map(|b| e.t_end / b))
        .collect();
    let g: Vec<f64> = gaps.iter().flatten().copied().collect();
    Ok(Gaps {
        mean: if g.is_empty() {
            f64::NAN
        } else {
            g.iter().sum::<f64>() / g.len() as f64
        },
        min: g.iter().copied().reduce(f64::min).unwrap_or(f64::NAN),
        references,
        gaps,
        planned: planned.iter().flatten().count(),
        source,
    })
}

/// The threads the optimality gap of `flyonic eval` and Python's `evaluate`
/// plans on: every available core (the references do not depend on it).
pub fn every_core() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The reference of each course, planned on up to `threads` threads (thread w plans courses w,
/// w + T, …); the error of the first course in order that fails.
fn plan_all(cfg: &EnvConfig, courses: &[&[Vec3]], threads: usize) -> Result<Vec<f64>> {
    let pm = PointMass::for_env(cfg)?;
    let opts = SearchOptions::default();
    let one =
        |c: &[Vec3]| -> Result<f64> { Ok(plan(&CourseProblem::for_course(cfg, c, 1)?, &pm, &opts)?.time) };
    let t = threads.clamp(1, courses.len().max(1));
    let mut out: Vec<Option<Result<f64>>> = (0..courses.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..t)
            .map(|w| {
                let one = &one;
                scope.spawn(move || {
                    (w..courses.len())
                        .step_by(t)
                        .map(|i| (i, one(courses[i])))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in workers {
            // A worker that panicked leaves its courses at `None`: reported as errors below.
            if let Ok(done) = h.join() {
                done.into_iter().for_each(|(i, r)| out[i] = Some(r));
            }
        }
    });
    out.into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.unwrap_or_else(|| Err(Error::Other(format!("planning course {i} stopped unexpectedly"))))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The references do not depend on the number of planning threads; a repeated course is
    /// planned once and failures get none.
    #[test]
    fn planning_on_threads_gives_the_same_references() {
        let cfg = EnvConfig::quadrotor3d();
        let mut courses = episode_courses(&cfg, 3, 7, 7).unwrap();
        courses.push(courses[2].clone());
        let eps: Vec<EpisodeSummary> = courses
            .iter()
            .enumerate()
            .map(|(k, c)| EpisodeSummary {
                success: k != 4,
                t_end: 5.0,
                path_length: path_length(c),
                ..Default::default()
            })
            .collect();
        let one = gaps(&cfg, &courses, &eps, 1).unwrap();
        // Eight episodes on seven courses, one repeated and one flown without success: six plans.
        assert_eq!(
            (one.planned, one.references[4], one.references[7]),
            (6, None, one.references[2])
        );
        for t in [2, 3, 16] {
            assert_eq!(gaps(&cfg, &courses, &eps, t).unwrap(), one, "{t} threads");
        }
    }

    #[test]
    fn given_courses_come_back_env_by_env() {
        // 5 courses on 2 envs: env 0 flies 0, 2, 4 and env 1 flies 1, 3.
        assert_eq!(given_course_order(5, 2), vec![0, 2, 4, 1, 3]);
        assert_eq!(given_course_order(2, 8), vec![0, 1]);
    }

    #[test]
    fn the_first_course_of_env_zero_is_the_one_fly_draws() {
        let cfg = EnvConfig::quadrotor3d();
        let courses = episode_courses(&cfg, 3, 7, 4).unwrap();
        let mut env = make_env(&cfg).unwrap();
        env.reset(&mut env_rng(7, 0)).unwrap();
        assert_eq!(courses[0], env.course().points());
        // Env 0 flies two of the four episodes: its second course follows in the same stream.
        let mut rng = env_rng(7, 0);
        env.reset(&mut rng).unwrap();
        env.reset(&mut rng).unwrap();
        assert_eq!(courses[1], env.course().points());
        assert_eq!(courses.len(), 4);
    }
}
