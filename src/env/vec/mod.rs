//! The interface a learner uses to step many environments at once.

pub(crate) mod autoreset;
pub mod course_list;
pub mod point_mass;
pub mod waypoint;

/// N environments stepped together with auto-reset.
///
/// Buffers are flat and row-major: observation of env `i` is `obs[i*obs_dim..(i+1)*obs_dim]`,
/// its action `actions[i*action_dim..(i+1)*action_dim]`. Implementations must not allocate in
/// [`VecEnvironment::step`] and must never write a non-finite observation: an env whose state or
/// action becomes non-finite ends its episode (`done = true`) and is reset. (The exception is
/// [`VecEnv`](crate::env::VecEnv)'s opt-in next-step auto-reset, [`AutoReset::NextStep`](crate::env::AutoReset),
/// whose ending step leaves the final observation in `obs`, non-finite if the state became so.)
pub trait VecEnvironment {
    /// Number of environments N.
    fn num_envs(&self) -> usize;
    /// Length of one observation.
    fn obs_dim(&self) -> usize;
    /// Length of one action.
    fn action_dim(&self) -> usize;
    /// Reset every env (each from its own seeded RNG stream) and write the N observations.
    fn reset_all(&mut self, obs: &mut [f64]);
    /// Step every env with its action; write per-env reward, `done` (terminated or truncated:
    /// faithful default treats both as terminal; terminated = `done && !truncated`) and
    /// `truncated`, then auto-reset the finished envs so that `obs` holds the first observation of
    /// their next episode.
    fn step(
        &mut self,
        actions: &[f64],
        obs: &mut [f64],
        rewards: &mut [f64],
        dones: &mut [bool],
        truncated: &mut [bool],
    );
    /// Move the summaries of the episodes that ended since the last call into `out`
    /// (in env order within a step, steps in order).
    fn drain_finished(&mut self, out: &mut Vec<EpisodeSummary>);
    /// What a privileged critic sees of each env's course beyond the observation (trainer key
    /// `policy.critic_course = m`; [`Course::course_ahead`](crate::env::course::Course::course_ahead)):
    /// `3m + 1` values per env, in env order, for the states the last written `obs` shows. Returns
    /// false, writing nothing, when this implementation has no course to show (the default).
    fn course_ahead(&self, m: usize, out: &mut [f64]) -> bool {
        let _ = (m, out);
        false
    }
    /// The full internal state (every env's episode in progress and RNG stream) for an exact
    /// `flyonic train --resume`, or `None` if this implementation cannot save it (the trainer then
    /// resumes with fresh episodes). Added for the trainer; the default keeps existing
    /// implementations valid.
    fn save_state(&self) -> Option<serde_json::Value> {
        None
    }
    /// Restore a state returned by [`VecEnvironment::save_state`] of an identically built env.
    fn load_state(&mut self, state: &serde_json::Value) -> crate::Result<()> {
        let _ = state;
        Err(crate::Error::Other(
            "this environment cannot restore a saved state".into(),
        ))
    }
    /// Whether the run this env serves was asked to stop (Ctrl-C, SIGTERM): the evaluation loop
    /// [`run_actor_episodes`](crate::eval::protocol::run_actor_episodes) asks once per vector
    /// step and returns the episodes so far at once, however many are left. Never (the default).
    fn stop_requested(&self) -> bool {
        false
    }
}

/// What a finished episode reports to the learner (the metrics of docs/training.md are built from these).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EpisodeSummary {
    /// Sum of the per-step rewards.
    pub episode_return: f64,
    /// Number of steps taken.
    pub length: usize,
    /// Every waypoint reached in order.
    pub success: bool,
    /// Simulated time at the end of the episode \[s\].
    pub t_end: f64,
    /// Length of the waypoint polyline without the dummy segment (`norm_way`) \[m\].
    pub path_length: f64,
    /// The episode ended on the time limit.
    pub truncated: bool,
    /// Why it ended (added by the env helper; `None` only for summaries built elsewhere).
    pub end_reason: Option<crate::env::termination::EndReason>,
    /// The parameter scales drawn for the episode, when the env randomises any (docs/environments.md,
    /// Domain randomisation).
    pub drawn: Option<crate::env::perturb::config::Scales>,
}
