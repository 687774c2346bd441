//! Rollout storage and generalised advantage estimation (docs/training.md, The loop and the update).
//!
//! The buffer holds `T + 1` slots of (network input, unsquashed action, log-prob) for the `N`
//! envs and `T` slots of (reward, done): exactly RLZoo's `PPOTrajectory` with capacity `T`, whose
//! state/action/log-prob traces hold one column more. An update runs when slot `T` has been
//! filled; its state is the bootstrap state `s_{T+1}`. Slot `t`, env `i` lives at row `t·N + i`.
//!
//! GAE, per env, backwards from `A_T = 0` (RLCore's `generalized_advantage_estimation`):
//! ```text
//! δ_t = r_t + γ V(s_{t+1}) (1 − d_t) − V(s_t)
//! A_t = δ_t + γ λ (1 − d_t) A_{t+1}
//! R_t = A_t + V(s_t)
//! ```
//! with `d_t` the episode end after step `t` (timeouts included: faithful, no bootstrapping), so
//! `s_{t+1}` after an end is the next episode's first state and is masked out. Values are
//! computed for all `T + 1` slots by the critic at update time, as the original does.

/// Rollout of `T` vector steps of `N` envs (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct RolloutBuffer {
    /// Envs N.
    pub num_envs: usize,
    /// Vector steps T per rollout.
    pub steps: usize,
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub action_dim: usize,
    /// Network inputs (normalised observations), `(T+1)·N × obs_dim`.
    pub obs: Vec<f32>,
    /// Width of a privileged critic's input row (`obs_dim + critic_extra`), 0 when the critic
    /// reads `obs` (the original).
    pub critic_dim: usize,
    /// A privileged critic's inputs (the normalised observation, then the normalised course
    /// values), `(T+1)·N × critic_dim`; empty when `critic_dim = 0`.
    pub critic_obs: Vec<f32>,
    /// Unsquashed Gaussian samples, `(T+1)·N × action_dim`.
    pub actions: Vec<f32>,
    /// `log π_old(u | s)`, `(T+1)·N`.
    pub log_probs: Vec<f32>,
    /// Rewards, `T·N`.
    pub rewards: Vec<f64>,
    /// Episode ended after the step, `T·N`.
    pub dones: Vec<bool>,
    /// `V(s)` for every slot, `(T+1)·N` (filled by the update).
    pub values: Vec<f64>,
    /// GAE advantages, `T·N`.
    pub advantages: Vec<f64>,
    /// Returns `A + V`, `T·N`.
    pub returns: Vec<f64>,
    /// Slots holding (obs, action, log-prob): `0..=T+1`.
    pub len: usize,
}

impl RolloutBuffer {
    /// Empty buffer.
    pub fn new(steps: usize, num_envs: usize, obs_dim: usize, action_dim: usize) -> Self {
        let (s1, s) = ((steps + 1) * num_envs, steps * num_envs);
        RolloutBuffer {
            num_envs,
            steps,
            obs_dim,
            action_dim,
            obs: vec![0.0; s1 * obs_dim],
            critic_dim: 0,
            critic_obs: Vec::new(),
            actions: vec![0.0; s1 * action_dim],
            log_probs: vec![0.0; s1],
            rewards: vec![0.0; s],
            dones: vec![false; s],
            values: vec![0.0; s1],
            advantages: vec![0.0; s],
            returns: vec![0.0; s],
            len: 0,
        }
    }

    /// The same buffer with room for a privileged critic's input rows of `critic_dim` values
    /// (`obs_dim + critic_extra`; 0 keeps the critic on `obs`).
    pub fn with_critic_inputs(mut self, critic_dim: usize) -> Self {
        self.critic_dim = critic_dim;
        self.critic_obs = vec![0.0; (self.steps + 1) * self.num_envs * critic_dim];
        self
    }

    /// Store the acting results for the next slot; `critic` holds the slot's privileged critic
    /// inputs (`N × critic_dim`, empty when `critic_dim = 0`).
    pub fn push_act(&mut self, obs: &[f32], critic: &[f32], actions: &[f32], log_probs: &[f32]) {
        assert!(
            self.len <= self.steps,
            "rollout buffer full: update before acting again"
        );
        let (n, t) = (self.num_envs, self.len);
        self.obs[t * n * self.obs_dim..(t + 1) * n * self.obs_dim].copy_from_slice(obs);
        let cd = self.critic_dim;
        self.critic_obs[t * n * cd..(t + 1) * n * cd].copy_from_slice(critic);
        self.actions[t * n * self.action_dim..(t + 1) * n * self.action_dim].copy_from_slice(actions);
        self.log_probs[t * n..(t + 1) * n].copy_from_slice(log_probs);
        self.len += 1;
    }

    /// Store reward and done of the step taken from the last filled slot.
    pub fn push_outcome(&mut self, rewards: &[f64], dones: &[bool]) {
        assert!(self.len >= 1 && self.len <= self.steps, "no open step to record");
        let (n, t) = (self.num_envs, self.len - 1);
        self.rewards[t * n..(t + 1) * n].copy_from_slice(rewards);
        self.dones[t * n..(t + 1) * n].copy_from_slice(dones);
    }

    /// The unsquashed actions of the last filled slot.
    pub fn last_actions(&self) -> &[f32] {
        let (n, t) = (self.num_envs, self.len - 1);
        &self.actions[t * n * self.action_dim..(t + 1) * n * self.action_dim]
    }

    /// All `T + 1` slots filled: time to update.
    pub fn is_full(&self) -> bool {
        self.len == self.steps + 1
    }

    /// Transitions `T·N` of a full rollout.
    pub fn batch_size(&self) -> usize {
        self.steps * self.num_envs
    }

    /// RLZoo timing: after an update, slot `T` (its action already chosen) becomes slot 0.
    pub fn carry_last(&mut self) {
        let (n, t) = (self.num_envs, self.steps);
        let (od, na) = (self.obs_dim, self.action_dim);
        self.obs.copy_within(t * n * od..(t + 1) * n * od, 0);
        let cd = self.critic_dim;
        self.critic_obs.copy_within(t * n * cd..(t + 1) * n * cd, 0);
        self.actions.copy_within(t * n * na..(t + 1) * n * na, 0);
        self.log_probs.copy_within(t * n..(t + 1) * n, 0);
        self.len = 1;
    }

    /// Forget everything (fresh timing re-acts after the update).
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// GAE and returns from `values` (module docs).
    pub fn compute_gae(&mut self, gamma: f64, lambda: f64) {
        let n = self.num_envs;
        for i in 0..n {
            let mut gae = 0.0;
            for t in (0..self.steps).rev() {
                let k = t * n + i;
                let cont = if self.dones[k] { 0.0 } else { 1.0 };
                let delta = self.rewards[k] + gamma * self.values[k + n] * cont - self.values[k];
                gae = delta + gamma * lambda * cont * gae;
                self.advantages[k] = gae;
                self.returns[k] = gae + self.values[k];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gae_by_hand() {
        // One env, T = 3, γ = 0.5, λ = 0.5, V = [1, 2, 3, 4], r = [1, 1, 1], done after step 1.
        // t = 2: δ = 1 + 0.5·4 − 3 = 0,  A = 0
        // t = 1: done ⇒ δ = 1 − 2 = −1,  A = −1
        // t = 0: δ = 1 + 0.5·2 − 1 = 1,  A = 1 + 0.25·(−1) = 0.75
        let mut b = RolloutBuffer::new(3, 1, 1, 1);
        b.values.copy_from_slice(&[1.0, 2.0, 3.0, 4.0]);
        b.rewards.copy_from_slice(&[1.0, 1.0, 1.0]);
        b.dones.copy_from_slice(&[false, true, false]);
        b.compute_gae(0.5, 0.5);
        assert_eq!(b.advantages, vec![0.75, -1.0, 0.0]);
        assert_eq!(b.returns, vec![1.75, 1.0, 3.0]);
    }

    #[test]
    fn gae_with_lambda_one_and_no_dones_is_the_discounted_return_minus_v() {
        // λ = 1: A_t = Σ_k γ^k r_{t+k} + γ^{T−t} V_T − V_t. Two envs interleaved must not mix.
        let mut b = RolloutBuffer::new(2, 2, 1, 1);
        b.values.copy_from_slice(&[0.5, -1.0, 0.25, 2.0, 1.0, 3.0]);
        b.rewards.copy_from_slice(&[1.0, 10.0, 2.0, 20.0]);
        b.compute_gae(0.9, 1.0);
        let a0_env0 = 1.0 + 0.9 * 2.0 + 0.81 * 1.0 - 0.5;
        let a0_env1 = 10.0 + 0.9 * 20.0 + 0.81 * 3.0 - (-1.0);
        assert!((b.advantages[0] - a0_env0).abs() < 1e-12);
        assert!((b.advantages[1] - a0_env1).abs() < 1e-12);
        assert!((b.returns[2] - (2.0 + 0.9 * 1.0)).abs() < 1e-12);
    }

    #[test]
    fn slots_fill_carry_and_clear() {
        let mut b = RolloutBuffer::new(2, 1, 2, 1);
        for t in 0..3 {
            let v = t as f32;
            b.push_act(&[v, v], &[], &[v + 0.5], &[-v]);
            if !b.is_full() {
                b.push_outcome(&[t as f64], &[false]);
            }
        }
        assert!(b.is_full());
        b.carry_last();
        assert_eq!(
            (b.len, &b.obs[..2], b.actions[0], b.log_probs[0]),
            (1, &[2.0f32, 2.0][..], 2.5, -2.0)
        );
        assert_eq!(b.last_actions(), &[2.5]);
        b.clear();
        assert_eq!(b.len, 0);
    }

    #[test]
    fn critic_inputs_fill_and_carry_with_their_slot() {
        let mut b = RolloutBuffer::new(2, 1, 1, 1).with_critic_inputs(3);
        assert_eq!(b.critic_obs.len(), 3 * 3);
        for t in 0..3 {
            let v = t as f32;
            b.push_act(&[v], &[v, 10.0 + v, 20.0 + v], &[0.0], &[0.0]);
            if !b.is_full() {
                b.push_outcome(&[0.0], &[false]);
            }
        }
        assert_eq!(
            b.critic_obs,
            vec![0.0, 10.0, 20.0, 1.0, 11.0, 21.0, 2.0, 12.0, 22.0]
        );
        b.carry_last();
        assert_eq!(&b.critic_obs[..3], &[2.0, 12.0, 22.0]);
        let plain = RolloutBuffer::new(2, 1, 2, 1);
        assert_eq!((plain.critic_dim, plain.critic_obs.len()), (0, 0));
    }
}
