//! N flight environments flying a given list of courses in turn (`flyonic eval --trajectories`).
//!
//! Env `i` flies courses `i, i + N, i + 2N, …` (cycling past the end), each with
//! [`Environment::reset_with_waypoints`]; the evaluation counts the first
//! `⌈(K − i)/N⌉` episodes of env `i`, so every one of the K courses is flown exactly once.

use crate::env::perturb::config::Scales;
use crate::env::{EndReason, Environment, EpisodeSummary, StepInfo, VecEnvironment};
use crate::{Error, Result, Vec3};

/// See the module docs.
pub struct CourseVecEnv {
    envs: Vec<Box<dyn Environment + Send>>,
    courses: Vec<Vec<Vec3>>,
    next: Vec<usize>,
    obs_dim: usize,
    action_dim: usize,
    finished: Vec<EpisodeSummary>,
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
            envs,
            courses,
            next: (0..n).collect(),
            obs_dim: spec.obs_dim(),
            action_dim: spec.action_dim(),
            finished: Vec::with_capacity(n),
        })
    }

    fn start(&mut self, i: usize, obs: &mut [f64]) {
        let n = self.envs.len();
        let c = &self.courses[self.next[i] % self.courses.len()];
        self.next[i] += n;
        let o = self.envs[i]
            .reset_with_waypoints(c)
            .expect("course validated in CourseVecEnv::new");
        obs[i * self.obs_dim..(i + 1) * self.obs_dim].copy_from_slice(o);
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
        for i in 0..self.envs.len() {
            self.start(i, obs);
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
        let (od, ad) = (self.obs_dim, self.action_dim);
        for i in 0..self.envs.len() {
            let env = &mut self.envs[i];
            let (r, done, trunc, end) = match env.step(&actions[i * ad..(i + 1) * ad]) {
                Ok(s) => {
                    obs[i * od..(i + 1) * od].copy_from_slice(s.obs);
                    (s.reward, s.done(), s.truncated, s.info.end)
                }
                Err(_) => (0.0, true, false, Some(EndReason::InvalidAction)),
            };
            rewards[i] = r;
            dones[i] = done;
            truncated[i] = trunc;
            if done {
                let info = env.info();
                self.finished
                    .push(summary(&info, trunc, end.or(info.end), env.drawn()));
                self.start(i, obs);
            }
        }
    }

    fn drain_finished(&mut self, out: &mut Vec<EpisodeSummary>) {
        out.append(&mut self.finished);
    }
}
