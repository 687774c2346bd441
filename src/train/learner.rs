//! The learner: networks, optimiser, random streams and the rollout, advanced one vector step at
//! a time (the RLZoo `_run` loop: docs/training.md, The loop and the update).
//!
//! One [`Learner::step`]:
//! 1. (optional) merge the observations into the running statistics;
//! 2. act: `u ~ π(·|s)` for all N envs with the policy RNG; store (s, u, log π(u|s)) in the next slot;
//! 3. if the rollout is full (T + 1 slots): run the PPO update; then with RLZoo timing the slot
//!    just filled becomes slot 0 of the next rollout and its (pre-update) action is flown, with
//!    fresh timing the rollout restarts and the action is re-sampled from the updated policy;
//! 4. step the envs with the squashed actions (auto-reset) and store reward and done.
//!
//! Random streams (all `ChaCha8Rng::seed_from_u64(seed)` with their own stream number): network
//! initialisation 0, action sampling 1, minibatch shuffling 2; the envs draw from their own
//! streams of `seed` (see [`crate::env::env_rng`]).

use crate::config::{ActionTiming, LrSchedule, TrainConfig};
use crate::env::choice::EnvChoice;
use crate::env::VecEnvironment;
use crate::policy::streams::{stream, STREAM_INIT, STREAM_POLICY, STREAM_SHUFFLE};
use crate::policy::{Acting, ActionSquash, ActorCritic, Adam, Policy, RunningMeanStd};
use crate::train::imitation::Demonstration;
use crate::train::ppo::{PpoUpdater, UpdateStats};
use crate::train::rollout_buffer::RolloutBuffer;
use crate::{Error, Result};
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};

/// Wall time spent in each phase (for benchmarks and the progress line).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// Acting (normalise, forward, sample).
    pub act: Duration,
    /// Stepping the environments.
    pub env: Duration,
    /// PPO updates (values, GAE and the epochs).
    pub update: Duration,
}

/// Networks, optimiser, RNGs, rollout and counters (see the module docs).
pub struct Learner {
    /// The run's configuration.
    pub cfg: TrainConfig,
    /// Actor and critic.
    pub net: ActorCritic<f32>,
    /// ADAM over all parameters.
    pub adam: Adam<f32>,
    /// Running observation statistics (when `policy.obs_norm`).
    pub obs_norm: Option<RunningMeanStd>,
    /// Running statistics of a privileged critic's course values (when `policy.obs_norm` and
    /// `policy.critic_course ≥ 1`).
    pub critic_norm: Option<RunningMeanStd>,
    /// Action-sampling RNG.
    pub policy_rng: ChaCha8Rng,
    /// Minibatch-shuffle RNG.
    pub shuffle_rng: ChaCha8Rng,
    /// The rollout in progress.
    pub buffer: RolloutBuffer,
    /// Vector steps taken in this run.
    pub step: u64,
    /// Updates done in this run.
    pub updates: u64,
    /// Time per phase.
    pub times: PhaseTimes,
    squash: ActionSquash,
    acting: Acting,
    updater: PpoUpdater,
    actions: Vec<f64>,
    rewards: Vec<f64>,
    dones: Vec<bool>,
    truncated: Vec<bool>,
    /// The `[imitation]` demonstration, when configured.
    demo: Option<Demonstration>,
    /// The course values of the current states, `N × critic_extra` (privileged critic only).
    course: Vec<f64>,
    /// Their normalised form, and the critic input rows `N × (obs_dim + critic_extra)`.
    course_inputs: Vec<f32>,
    critic_rows: Vec<f32>,
}

impl Learner {
    /// Fresh networks (Glorot init from stream 0 of `cfg.seed`) for an env of these sizes.
    pub fn new(cfg: &TrainConfig, obs_dim: usize, action_dim: usize) -> Result<Self> {
        cfg.validate_for_env(obs_dim, action_dim)?;
        let mut net = ActorCritic::<f32>::new(
            &cfg.network_spec(obs_dim, action_dim),
            &mut stream(cfg.seed, STREAM_INIT),
        )?;
        net.scale_mean_head(cfg.policy.mean_init_scale);
        let p = &cfg.ppo;
        let n = p.num_envs;
        let demo = match &cfg.imitation {
            None => None,
            Some(im) => match EnvChoice::parse(&cfg.env)? {
                EnvChoice::Flight(env) => Some(Demonstration::new(im, &env, &cfg.action_squash(), &net)?),
                EnvChoice::PointMass(_) => {
                    return Err(Error::invalid(
                        "imitation",
                        "set",
                        "needs a flight env with a fixed course (env = \"office\", or fixed waypoints)",
                    ))
                }
            },
        };
        let extra = cfg.critic_extra();
        let critic_dim = if extra > 0 { obs_dim + extra } else { 0 };
        Ok(Learner {
            adam: Adam::new(net.num_params(), p.lr, p.adam_beta1, p.adam_beta2, p.adam_eps),
            obs_norm: cfg.policy.obs_norm.then(|| RunningMeanStd::new(obs_dim)),
            critic_norm: (cfg.policy.obs_norm && extra > 0).then(|| RunningMeanStd::new(extra)),
            course: vec![0.0; n * extra],
            course_inputs: vec![0.0; n * extra],
            critic_rows: vec![0.0; n * critic_dim],
            policy_rng: stream(cfg.seed, STREAM_POLICY),
            shuffle_rng: stream(cfg.seed, STREAM_SHUFFLE),
            buffer: RolloutBuffer::new(p.rollout_steps, n, obs_dim, action_dim)
                .with_critic_inputs(critic_dim),
            step: 0,
            updates: 0,
            times: PhaseTimes::default(),
            squash: cfg.action_squash(),
            acting: Acting::new(&net, n),
            updater: PpoUpdater::new(&net, cfg),
            actions: vec![0.0; n * action_dim],
            rewards: vec![0.0; n],
            dones: vec![false; n],
            truncated: vec![false; n],
            demo,
            net,
            cfg: cfg.clone(),
        })
    }

    /// Set ADAM's η, β₁, β₂ and ε to this run's config. For a warm start that loaded another
    /// run's optimiser state: its moments `m`, `v` and bias-correction powers `βp` carry on (and
    /// `βp` is multiplied by the new β from the next step on), while the hyper-parameters are the
    /// new config's. Returns a note naming each setting that changed, if any did.
    pub fn adopt_optimizer_settings(&mut self) -> Option<String> {
        let p = &self.cfg.ppo;
        let a = &mut self.adam;
        let mut changed = Vec::new();
        for (name, slot, new) in [
            ("ppo.adam_beta1", &mut a.beta1, p.adam_beta1),
            ("ppo.adam_beta2", &mut a.beta2, p.adam_beta2),
            ("ppo.adam_eps", &mut a.eps, p.adam_eps),
            ("ppo.lr", &mut a.lr, p.lr),
        ] {
            if *slot != new {
                changed.push(format!("{name} {:?} → {new:?}", *slot));
                *slot = new;
            }
        }
        (!changed.is_empty()).then(|| {
            format!(
                "the loaded optimiser state was trained with other settings; this run uses its config's \
                 ({}) with the loaded ADAM moments",
                changed.join(", ")
            )
        })
    }

    /// Rewards of the last step.
    pub fn last_rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// Episode ends of the last step.
    pub fn last_dones(&self) -> &[bool] {
        &self.dones
    }

    /// The learning rate for the update at the current step.
    fn lr_now(&self) -> f64 {
        match self.cfg.ppo.lr_schedule {
            LrSchedule::Constant => self.cfg.ppo.lr,
            LrSchedule::Linear => {
                self.cfg.ppo.lr * (1.0 - self.step as f64 / self.cfg.train.total_steps as f64).max(0.0)
            }
            LrSchedule::LinearPerPhase => {
                let (t0, t1) = self.cfg.phase_window(self.step);
                let done = self.step.saturating_sub(t0) as f64 / t1.saturating_sub(t0).max(1) as f64;
                self.cfg.ppo.lr * (1.0 - done).max(0.0)
            }
        }
    }

    fn act(&mut self, obs: &[f64]) {
        let n = self.cfg.ppo.num_envs;
        self.acting.act(
            &self.net,
            self.obs_norm.as_ref(),
            &self.squash,
            obs,
            n,
            false,
            &mut self.policy_rng,
            &mut self.actions,
        );
        let x = self.acting.net_inputs(n);
        let extra = self.cfg.critic_extra();
        if extra > 0 {
            let od = x.len() / n;
            match &self.critic_norm {
                Some(s) => s.normalize(&self.course, n, &mut self.course_inputs),
                None => self
                    .course_inputs
                    .iter_mut()
                    .zip(&self.course)
                    .for_each(|(o, &c)| *o = c as f32),
            }
            for (i, row) in self.critic_rows.chunks_exact_mut(od + extra).enumerate() {
                row[..od].copy_from_slice(&x[i * od..(i + 1) * od]);
                row[od..].copy_from_slice(&self.course_inputs[i * extra..(i + 1) * extra]);
            }
        }
        self.buffer.push_act(
            x,
            &self.critic_rows,
            self.acting.raw_actions(n),
            self.acting.log_probs(n),
        );
    }

    /// Read the privileged critic's course values of the current states from `env` (module
    /// docs; nothing without `policy.critic_course`).
    fn read_course(&mut self, env: &dyn VecEnvironment) -> Result<()> {
        let m = self.cfg.policy.critic_course;
        if m == 0 {
            return Ok(());
        }
        if !env.course_ahead(m, &mut self.course) {
            return Err(Error::invalid(
                "policy.critic_course",
                m,
                "needs a flight env with a waypoint course (this env shows none); set it to 0",
            ));
        }
        if let Some(s) = &mut self.critic_norm {
            s.update(&self.course, self.cfg.ppo.num_envs);
        }
        Ok(())
    }

    /// One vector step (module docs). `obs` holds the current observations and is overwritten with
    /// the next ones. Returns the update's statistics when an update ran.
    pub fn step(&mut self, env: &mut dyn VecEnvironment, obs: &mut [f64]) -> Result<Option<UpdateStats>> {
        let n = self.cfg.ppo.num_envs;
        let t0 = Instant::now();
        if let Some(s) = &mut self.obs_norm {
            s.update(obs, n);
        }
        self.read_course(env)?;
        self.act(obs);
        let mut stats = None;
        let t1 = Instant::now();
        self.times.act += t1 - t0;
        if self.buffer.is_full() {
            self.adam.lr = self.lr_now();
            let imitation = self.demo.as_mut().map(|d| {
                d.prepare(self.obs_norm.as_ref());
                let w = d.config().weight_at(self.updates);
                (d, w)
            });
            stats = Some(self.updater.update(
                &mut self.net,
                &mut self.adam,
                &mut self.buffer,
                &self.cfg,
                &mut self.shuffle_rng,
                imitation,
            )?);
            self.updates += 1;
            match self.cfg.ppo.action_timing {
                ActionTiming::Rlzoo => self.buffer.carry_last(),
                ActionTiming::Fresh => {
                    self.buffer.clear();
                    self.act(obs);
                }
            }
        }
        let t2 = Instant::now();
        self.times.update += t2 - t1;
        env.step(
            &self.actions,
            obs,
            &mut self.rewards,
            &mut self.dones,
            &mut self.truncated,
        );
        self.buffer.push_outcome(&self.rewards, &self.dones);
        self.step += 1;
        self.times.env += t2.elapsed();
        Ok(stats)
    }

    /// A copy of the current policy for acting (evaluation).
    pub fn policy(&self) -> Policy {
        Policy::new(self.net.clone(), self.obs_norm.clone(), self.squash.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::vec::point_mass::{PointMassConfig, PointMassVec};
    use crate::eval::protocol::evaluate;

    fn toy_cfg() -> TrainConfig {
        TrainConfig::from_toml_str(
            include_str!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/configs/recipes/point_mass.toml"
            )),
            std::path::Path::new("point_mass.toml"),
        )
        .unwrap()
    }

    fn eval_success(l: &Learner) -> f64 {
        let mut env = PointMassVec::new(&PointMassConfig::default(), 8, 999);
        let mut p = l.policy();
        evaluate(
            &mut p,
            &mut env,
            64,
            true,
            &mut stream(5, crate::policy::streams::STREAM_EVAL),
        )
        .unwrap()
        .success_rate
    }

    /// PPO on the 1-D point mass: the deterministic policy goes from mostly failing to reaching
    /// (nearly) every target within 30 updates.
    #[test]
    fn ppo_learns_the_point_mass() {
        let mut cfg = toy_cfg();
        // A seed whose freshly initialised deterministic policy fails every evaluation episode
        // (with the config's seed 7 it already succeeds, so "learning" would not be shown).
        cfg.seed = 1;
        let mut env = PointMassVec::new(&PointMassConfig::default(), 8, cfg.seed);
        let mut l = Learner::new(&cfg, 2, 1).unwrap();
        let before = eval_success(&l);
        let mut obs = vec![0.0; 16];
        env.reset_all(&mut obs);
        let mut kl = Vec::new();
        while l.updates < 30 {
            if let Some(st) = l.step(&mut env, &mut obs).unwrap() {
                assert!(st.grad_norm.is_finite() && st.approx_kl.is_finite());
                kl.push(st.approx_kl);
            }
        }
        let after = eval_success(&l);
        assert!(before < 0.6 && after > 0.9, "success {before} → {after}");
        assert_eq!(
            l.step,
            30 * 64 + 1,
            "the k-th update runs at vector step k·T + 1 (RLZoo timing)"
        );
    }

    /// Every named improvement switched on at once still trains (and each code path runs):
    /// observation normalisation, state-independent logσ, tanh squashing into [−1, 1], linear
    /// learning-rate annealing, value clipping, advantage normalisation, exact entropy, fresh
    /// action timing.
    #[test]
    fn the_improvements_together_also_learn() {
        use crate::config::{ActionTiming, EntropyFormula, SquashKind};
        use crate::policy::LogStdMode;
        let mut cfg = toy_cfg();
        cfg.policy.obs_norm = true;
        cfg.policy.log_std = LogStdMode::StateIndependent;
        cfg.policy.squash = SquashKind::Tanh;
        (cfg.policy.action_low, cfg.policy.action_high) = (vec![-1.0], vec![1.0]);
        cfg.ppo.lr_schedule = LrSchedule::Linear;
        cfg.ppo.value_clip = Some(0.2);
        cfg.ppo.normalize_advantages = true;
        cfg.ppo.entropy = EntropyFormula::Exact;
        cfg.ppo.action_timing = ActionTiming::Fresh;
        cfg.train.total_steps = 30 * 64;
        cfg.validate().unwrap();
        let mut env = PointMassVec::new(&PointMassConfig::default(), 8, cfg.seed);
        let mut l = Learner::new(&cfg, 2, 1).unwrap();
        let mut obs = vec![0.0; 16];
        env.reset_all(&mut obs);
        let mut lrs = Vec::new();
        while l.updates < 30 {
            if let Some(st) = l.step(&mut env, &mut obs).unwrap() {
                lrs.push(st.lr);
            }
        }
        // Linear annealing: η(1 − t/total) with t = 64k vector steps taken before update k.
        assert!((lrs[0] - cfg.ppo.lr * (1.0 - 64.0 / 1920.0)).abs() < 1e-15);
        assert!(lrs.windows(2).all(|w| w[1] < w[0]));
        assert!(l.obs_norm.as_ref().unwrap().count > 1000.0);
        let after = eval_success(&l);
        assert!(after > 0.9, "success {after}");
    }
}
