//! N flight environments flying a given list of courses in turn (`flyonic eval --trajectories`).
//!
//! Env `i` flies courses `i, i + N, i + 2N, …` (cycling past the end), each with
//! [`Environment::reset_with_waypoints`]; the evaluation counts the first
//! `⌈(K − i)/N⌉` episodes of env `i`, so every one of the K courses is flown exactly once.

use crate::env::perturb::config::Scales;
use crate::env::vec::autoreset::{step_all, Member, Out, Stepped};
use crate::env::vec::waypoint::AutoReset;
use crate::env::{EndReason, Environment, EpisodeSummary, StepInfo, VecEnvironment};
use crate::{Error, Result, Vec3};

/// See the module docs.
pub struct CourseVecEnv {
    envs: Vec<Racer>,
    courses: Vec<Vec<Vec3>>,
    obs_dim: usize,
    action_dim: usize,
    finished: Vec<EpisodeSummary>,
}

/// One env and the index of the next course it flies.
struct Racer {
    env: Box<dyn Environment + Send>,
    next: usize,
}

/// What the envs of one [`CourseVecEnv`] share: the courses and their number.
struct Courses<'a> {
    courses: &'a [Vec<Vec3>],
    n: usize,
}

impl Member<Courses<'_>> for Racer {
    fn step(&mut self, _: &Courses<'_>, action: &[f64]) -> Stepped {
        match self.env.step(action) {
            Ok(s) => Stepped {
                reward: s.reward,
                done: s.done(),
                truncated: s.truncated,
                end: s.info.end,
            },
            Err(_) => Stepped {
                reward: 0.0,
                done: true,
                truncated: false,
                end: Some(EndReason::InvalidAction),
            },
        }
    }

    fn summary(&self, _: &Courses<'_>, s: &Stepped) -> EpisodeSummary {
        let info = self.env.info();
        summary(&info, s.truncated, s.end.or(info.end), self.env.drawn())
    }

    fn reset(&mut self, c: &Courses<'_>) {
        let course = &c.courses[self.next % c.courses.len()];
        self.next += c.n;
        self.env
            .reset_with_waypoints(course)
            .expect("course validated in CourseVecEnv::new");
    }

    fn observe(&self, _: &Courses<'_>, out: &mut [f64]) {
        out.copy_from_slice(self.env.observation());
    }
}

fn summary(
    info: &StepInfo,
    truncated: bool,
    end: Option<EndReason>,
    drawn: Option<Scales>,
) -> EpisodeSummary {
    EpisodeSummary {
        episode_return: info.episode_return,
        length: info.steps,
        success: info.completion_time.is_some(),
        t_end: info.t,
        path_length: info.path_length,
        truncated,
        end_reason: end,
        drawn,
    }
}

impl CourseVecEnv {
    /// `envs` (identically configured, at least one) flying `courses` (each N + 1 points
    /// `[x, y, z]`, the last one the dummy point). Every course is checked up front.
    pub fn new(mut envs: Vec<Box<dyn Environment + Send>>, courses: &[Vec<[f64; 3]>]) -> Result<Self> {
        if envs.is_empty() || courses.is_empty() {
            return Err(Error::invalid(
                "trajectories",
                courses.len(),
                "need at least one course and one env",
            ));
        }
        let courses: Vec<Vec<Vec3>> = courses
            .iter()
            .map(|c| c.iter().map(|p| Vec3::from(*p)).collect())
            .collect();
        for (k, c) in courses.iter().enumerate() {
            envs[0]
                .reset_with_waypoints(c)
                .map_err(|e| Error::invalid(format!("trajectories[{k}]"), "rejected", e.to_string()))?;
        }
        let spec = envs[0].spec();
        let n = envs.len();
        Ok(CourseVecEnv {
            envs: envs
                .into_iter()
                .enumerate()
                .map(|(next, env)| Racer { env, next })
                .collect(),
            courses,
            obs_dim: spec.obs_dim(),
            action_dim: spec.action_dim(),
            finished: Vec::with_capacity(n),
        })
    }
}

impl VecEnvironment for CourseVecEnv {
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    fn action_dim(&self) -> usize {
        self.action_dim
    }

    fn reset_all(&mut self, obs: &mut [f64]) {
        let shared = Courses {
            courses: &self.courses,
            n: self.envs.len(),
        };
        for (e, o) in self.envs.iter_mut().zip(obs.chunks_exact_mut(self.obs_dim)) {
            e.reset(&shared);
            e.observe(&shared, o);
        }
    }

    fn step(
        &mut self,
        actions: &[f64],
        obs: &mut [f64],
        rewards: &mut [f64],
        dones: &mut [bool],
        truncated: &mut [bool],
    ) {
        let shared = Courses {
            courses: &self.courses,
            n: self.envs.len(),
        };
        let out = Out::new(obs, rewards, dones, truncated, &mut self.finished);
        let dims = (self.obs_dim, self.action_dim);
        step_all(&mut self.envs, &shared, AutoReset::SameStep, actions, dims, out);
    }

    fn drain_finished(&mut self, out: &mut Vec<EpisodeSummary>) {
        out.append(&mut self.finished);
    }
}
