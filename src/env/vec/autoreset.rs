//! The auto-reset loop that every vector env of [`crate::env::vec`] steps its envs with: one step
//! of each env with its action, the episode summary of each env whose episode ended, its reset
//! (at once, or on its next step in [`AutoReset::NextStep`] mode), and the observation each env
//! shows afterwards. A vector env only says how one of its envs steps, resets and observes
//! ([`Member`]).

use crate::env::termination::EndReason;
use crate::env::vec::waypoint::AutoReset;
use crate::env::vec::EpisodeSummary;

/// What one env's step reports to the loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Stepped {
    /// The step's reward.
    pub reward: f64,
    /// The episode ended with this step (terminated or truncated).
    pub done: bool,
    /// It ended on the time limit.
    pub truncated: bool,
    /// Why it ended, if it did.
    pub end: Option<EndReason>,
}

/// One env of a vector env; `S` is what the vector env shares between its envs (its config, a
/// list of courses).
pub(crate) trait Member<S: ?Sized> {
    /// One step with `action`.
    fn step(&mut self, shared: &S, action: &[f64]) -> Stepped;
    /// The summary of the episode that `stepped` ended (called before the reset).
    fn summary(&self, shared: &S, stepped: &Stepped) -> EpisodeSummary;
    /// Keep what the ended episode leaves behind before the reset replaces it (the vector env's
    /// final observation and info); default: nothing.
    fn keep_final(&mut self) {}
    /// Start the next episode.
    fn reset(&mut self, shared: &S);
    /// Write the current observation into `out`.
    fn observe(&self, shared: &S, out: &mut [f64]);
    /// The flag of a reset owed to the next step ([`AutoReset::NextStep`]); `None` for envs that
    /// only reset at once.
    fn pending_reset(&mut self) -> Option<&mut bool> {
        None
    }
}

/// Output buffers of one step, for the envs of one call of [`step_all`].
pub(crate) struct Out<'a> {
    /// Observations, `obs_dim` per env.
    pub obs: &'a mut [f64],
    /// Rewards, one per env.
    pub rewards: &'a mut [f64],
    /// Episode ends, one per env.
    pub dones: &'a mut [bool],
    /// Time-limit ends, one per env.
    pub truncated: &'a mut [bool],
    /// Summaries of the episodes that ended, appended in env order.
    pub finished: &'a mut Vec<EpisodeSummary>,
}

impl<'a> Out<'a> {
    /// The buffers of one step (fields in order).
    pub fn new(
        obs: &'a mut [f64],
        rewards: &'a mut [f64],
        dones: &'a mut [bool],
        truncated: &'a mut [bool],
        finished: &'a mut Vec<EpisodeSummary>,
    ) -> Self {
        Out {
            obs,
            rewards,
            dones,
            truncated,
            finished,
        }
    }
}

/// Step every member with its row of `actions` (`action_dim` per env) and auto-reset the ended
/// ones (module docs). A member owing a next-step reset resets instead of stepping and reports
/// reward 0, not done. Allocates nothing beyond the summaries pushed to `out.finished`.
#[inline]
pub(crate) fn step_all<S: ?Sized, M: Member<S>>(
    members: &mut [M],
    shared: &S,
    mode: AutoReset,
    actions: &[f64],
    (obs_dim, action_dim): (usize, usize),
    out: Out<'_>,
) {
    for (i, m) in members.iter_mut().enumerate() {
        let row = i * obs_dim..(i + 1) * obs_dim;
        if let Some(p) = m.pending_reset().filter(|p| **p) {
            *p = false;
            m.reset(shared);
            out.rewards[i] = 0.0;
            out.dones[i] = false;
            out.truncated[i] = false;
            m.observe(shared, &mut out.obs[row]);
            continue;
        }
        let r = m.step(shared, &actions[i * action_dim..(i + 1) * action_dim]);
        out.rewards[i] = r.reward;
        out.dones[i] = r.done;
        out.truncated[i] = r.truncated;
        if r.done {
            out.finished.push(m.summary(shared, &r));
            m.keep_final();
            match (mode, m.pending_reset()) {
                (AutoReset::NextStep, Some(p)) => *p = true,
                _ => m.reset(shared),
            }
        }
        m.observe(shared, &mut out.obs[row]);
    }
}
