//! Demonstration-augmented PPO (config `[imitation]`, off by default; docs/training.md,
//! "Learning from a demonstration lap"): a behaviour-cloning term added to every PPO minibatch
//! gradient, pulling the policy's mean towards the actions of a recorded lap of the training
//! env's fixed course, with a weight that decays geometrically over the updates. This is the
//! augmented loss of DAPG (Rajeswaran et al., "Learning Complex Dexterous Manipulation with Deep
//! Reinforcement Learning and Demonstrations", RSS 2018), with the demonstration's
//! log-likelihood replaced by the squared error of the mean, so that it does not shrink σ:
//!
//! `L = L_PPO + w_u · (1/K) Σ_k ½ ‖μ(s_k) − u_k‖²`, `w_u = weight · decay^u` at update u,
//!
//! where `s_k` is the network input (normalised with the run's current observation statistics)
//! of the state before step k of the lap and `u_k` the pre-squash action that gives the lap's
//! action `a_k`: `u = atanh(clamp(2(a − low)/(high − low) − 1, −1 + 10⁻³, 1 − 10⁻³))` with
//! `policy.squash = "tanh"`, `clamp(a, low, high)` with `clip`, `a` with `none`.
//!
//! The states are the env's own: the lap's actions are replayed from the start through the
//! training env (its nominal model: without `reference_starts`, `[randomize]`, `[noise]`,
//! `[motor]`, `[delay]`) when the learner is built, as `reference_starts` replays them.

use crate::config::imitation::ImitationConfig;
use crate::env::choice::prefix_env;
use crate::env::config::EnvConfig;
use crate::env::reference_starts::read_lap_actions;
use crate::env::{EnvKind, PlanarTailsitter, Quadrotor, Vehicle, WaypointEnv};
use crate::policy::{ActionSquash, ActorCritic, MlpWorkspace, RunningMeanStd};
use crate::{Error, Result};

/// Margin that keeps the tanh inverse finite for actions at the bounds.
const TANH_MARGIN: f64 = 1e-3;

/// The demonstration of a run: the lap's observations and target pre-squash actions, and the
/// buffers of its forward and backward pass (allocated once).
#[derive(Clone, Debug)]
pub struct Demonstration {
    cfg: ImitationConfig,
    rows: usize,
    action_dim: usize,
    /// Raw observations, `rows × obs_dim`.
    obs: Vec<f64>,
    /// Pre-squash targets `u_k`, `rows × action_dim`.
    targets: Vec<f32>,
    /// Network inputs of the current update.
    inputs: Vec<f32>,
    ws: MlpWorkspace<f32>,
}

/// The observations before each step of the lap, flown on the nominal model of `env_cfg` (one
/// per action up to the step that completes the course).
fn record<V: Vehicle>(env_cfg: &EnvConfig, file: &str, actions: &[Vec<f64>]) -> Result<Vec<f64>> {
    let mut nominal = env_cfg.clone();
    nominal.reference_starts = None;
    nominal.randomize = None;
    nominal.noise = None;
    nominal.motor = None;
    nominal.delay = None;
    let mut env = WaypointEnv::<V>::new(&nominal).map_err(prefix_env)?;
    let mut obs = Vec::new();
    env.replay_lap(actions, file, "imitation", |e, _| obs.extend_from_slice(e.obs()))?;
    Ok(obs)
}

impl Demonstration {
    /// Replay the lap of `cfg` through the training env `env_cfg` and turn its actions into
    /// pre-squash targets for `squash`; the buffers are sized for `net`.
    pub fn new(
        cfg: &ImitationConfig,
        env_cfg: &EnvConfig,
        squash: &ActionSquash,
        net: &ActorCritic<f32>,
    ) -> Result<Self> {
        cfg.validate()?;
        let (obs_dim, action_dim) = (net.obs_dim(), net.action_dim());
        let actions = read_lap_actions(&cfg.actions, action_dim, "imitation")?;
        let obs = match env_cfg.env {
            EnvKind::Quadrotor3d | EnvKind::Office => record::<Quadrotor>(env_cfg, &cfg.actions, &actions)?,
            EnvKind::Vtol2d => record::<PlanarTailsitter>(env_cfg, &cfg.actions, &actions)?,
            EnvKind::Vtol3d => record::<crate::env::Tailsitter>(env_cfg, &cfg.actions, &actions)?,
        };
        if obs.len() % obs_dim != 0 {
            return Err(Error::invalid(
                "imitation",
                format!("observations of {} values", obs.len()),
                format!("the policy takes {obs_dim} per step"),
            ));
        }
        // The replay visits the actions in order, so the used ones are the first `rows`.
        let rows = obs.len() / obs_dim;
        let mut targets = Vec::with_capacity(rows * action_dim);
        for a in &actions[..rows] {
            for (d, &v) in a.iter().enumerate() {
                targets.push(pre_squash(squash, d, v) as f32);
            }
        }
        Ok(Demonstration {
            cfg: cfg.clone(),
            rows,
            action_dim,
            obs,
            targets,
            inputs: vec![0.0; rows * obs_dim],
            ws: MlpWorkspace::new(net.actor(), rows),
        })
    }

    /// Number of demonstrated steps K.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The config it was built from.
    pub fn config(&self) -> &ImitationConfig {
        &self.cfg
    }

    /// Normalise the lap's observations with the run's current statistics (before an update).
    pub fn prepare(&mut self, obs_norm: Option<&RunningMeanStd>) {
        match obs_norm {
            Some(s) => s.normalize(&self.obs, self.rows, &mut self.inputs),
            None => self
                .inputs
                .iter_mut()
                .zip(&self.obs)
                .for_each(|(x, &o)| *x = o as f32),
        }
    }

    /// The imitation loss `w·(1/K) Σ_k ½‖μ(s_k) − u_k‖²` at the prepared inputs, its gradient
    /// **added** into `grads` (the layout of `net.params`). Allocation-free.
    pub fn loss_and_grad(&mut self, net: &ActorCritic<f32>, w: f64, grads: &mut [f32]) -> f64 {
        let (k, na) = (self.rows, self.action_dim);
        net.actor().forward(&net.params, &self.inputs, k, &mut self.ws);
        let mut loss = 0.0;
        {
            let (out, dout) = self.ws.output_and_grad_mut(k);
            dout.iter_mut().for_each(|g| *g = 0.0);
            let width = out.len() / k;
            for i in 0..k {
                let (mu, _) = net.dist_row(out, i);
                for d in 0..na {
                    let e = mu[d] as f64 - self.targets[i * na + d] as f64;
                    loss += 0.5 * e * e;
                    dout[i * width + d] = (w * e / k as f64) as f32;
                }
            }
        }
        net.actor()
            .backward(&net.params, &self.inputs, k, &mut self.ws, grads);
        w * loss / k as f64
    }
}

/// The pre-squash value that `squash` maps to action `a` in dimension `d` (module docs).
pub fn pre_squash(squash: &ActionSquash, d: usize, a: f64) -> f64 {
    match squash {
        ActionSquash::None => a,
        ActionSquash::Clip { low, high } => a.clamp(low[d], high[d]),
        ActionSquash::Tanh { low, high } => {
            let y = 2.0 * (a - low[d]) / (high[d] - low[d]) - 1.0;
            y.clamp(-1.0 + TANH_MARGIN, 1.0 - TANH_MARGIN).atanh()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pre_squash_inverts_the_squash_inside_the_margin() {
        let t = ActionSquash::Tanh {
            low: vec![0.0],
            high: vec![3.0],
        };
        for a in [0.1, 1.0, 1.5, 2.9] {
            let u = pre_squash(&t, 0, a);
            let mut back = [0.0];
            t.apply(&[u as f32], 1, &mut back);
            assert!((back[0] - a).abs() < 1e-6, "{a} → {u} → {}", back[0]);
        }
        // At and beyond the bounds: atanh(±(1 − 1e-3)) = ±3.8002.
        assert!((pre_squash(&t, 0, 3.0) - 3.800_201_8).abs() < 1e-6);
        assert!((pre_squash(&t, 0, 3.1) - 3.800_201_8).abs() < 1e-6);
        assert!((pre_squash(&t, 0, -1.0) + 3.800_201_8).abs() < 1e-6);
        let c = ActionSquash::Clip {
            low: vec![0.0],
            high: vec![1.0],
        };
        assert_eq!(pre_squash(&c, 0, 1.5), 1.0);
        assert_eq!(pre_squash(&ActionSquash::None, 0, 1.5), 1.5);
    }

    const LAP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/office_min_time_lap.csv");

    fn office_cfg(extra: &str) -> crate::config::TrainConfig {
        let text = format!(
            "seed = 3\nthreads = 1\n[env]\nenv = \"office\"\nphase = \"fast\"\n{extra}\n\
             [policy]\nhidden = [16]\nobs_norm = true\nlog_std = \"state_independent\"\nsquash = \"tanh\"\n\
             action_low = [0.0, 0.0, 0.0, 0.0]\naction_high = [2.9788636363636364, 2.9788636363636364, 2.9788636363636364, 2.9788636363636364]\n\
             [ppo]\nnum_envs = 2\nrollout_steps = 64\nminibatches = 2\nepochs = 2\nlr = 1e-3\n\
             [imitation]\nactions = \"{LAP}\"\nweight = 1.0\ndecay = 1.0\n"
        );
        crate::config::TrainConfig::from_toml_str(&text, std::path::Path::new("test.toml")).unwrap()
    }

    fn demo_and_net() -> (Demonstration, ActorCritic<f32>) {
        let cfg = office_cfg("");
        let net = ActorCritic::<f32>::new(
            &cfg.network_spec(21, 4),
            &mut crate::policy::streams::stream(3, 0),
        )
        .unwrap();
        let env = match crate::env::EnvChoice::parse(&cfg.env).unwrap() {
            crate::env::EnvChoice::Flight(e) => e,
            _ => unreachable!(),
        };
        let d =
            Demonstration::new(cfg.imitation.as_ref().unwrap(), &env, &cfg.action_squash(), &net).unwrap();
        (d, net)
    }

    /// The lap's 107 states are replayed, and the gradient of the term matches central
    /// differences of its loss (f32 network, f64 sums; perturbations of 1e-2 on the weights of
    /// the output layer, whose loss is exactly quadratic in them up to f32 rounding).
    #[test]
    fn the_lap_is_replayed_and_the_gradient_matches_central_differences() {
        let (mut d, mut net) = demo_and_net();
        assert_eq!(d.rows(), 107);
        // The first observation is the track's start: at rest on (11, 3, 0.4) with R = I.
        assert_eq!(&d.obs[0..3], &[11.0, 3.0, 0.4]);
        // Every target of a full-thrust action is the clamped tanh inverse, 3.8002.
        assert!(d.targets.iter().all(|&u| u.abs() <= 3.800_202));
        d.prepare(None);
        let w = 0.7;
        let mut g = vec![0.0f32; net.num_params()];
        let l0 = d.loss_and_grad(&net, w, &mut g);
        assert!(l0 > 0.0);
        let (mu, first) = {
            let l = net.actor().layers();
            (l.last().unwrap().clone(), l[0].clone())
        };
        // Central differences of the loss in parameter i, against the analytic gradient.
        let mut check = |i: usize, tol: f64| {
            let h = 1e-2f32;
            let p0 = net.params[i];
            let mut scratch = vec![0.0; g.len()];
            net.params[i] = p0 + h;
            let lp = d.loss_and_grad(&net, w, &mut scratch);
            net.params[i] = p0 - h;
            let lm = d.loss_and_grad(&net, w, &mut scratch);
            net.params[i] = p0;
            let fd = (lp - lm) / (2.0 * h as f64);
            assert!(
                (fd - g[i] as f64).abs() <= tol * (1.0 + fd.abs()),
                "param {i}: {fd} vs {}",
                g[i]
            );
        };
        let head: Vec<usize> = (mu.weight..mu.weight + mu.out_dim * mu.in_dim)
            .step_by(7)
            .chain(mu.bias..mu.bias + 4)
            .collect();
        assert!(head.len() > 10);
        head.into_iter().for_each(|i| check(i, 2e-3));
        // Hidden-layer weights, through tanh: looser (f32 rounding of the forward pass).
        (first.weight..first.weight + first.out_dim * first.in_dim)
            .step_by(37)
            .for_each(|i| check(i, 1e-2));
        // The critic gets no gradient.
        let c = net.critic().layers()[0].clone();
        assert!(g[c.weight..c.weight + c.out_dim * c.in_dim]
            .iter()
            .all(|&v| v == 0.0));
    }

    /// With the term on (weight 1, no decay) PPO's updates bring the policy's mean to the lap:
    /// the imitation loss of the last of 40 updates is far below that of the first.
    #[test]
    fn the_term_pulls_the_policy_to_the_lap_and_needs_a_flight_env() {
        let cfg = office_cfg("");
        let mut env = crate::env::make_vec_env(&crate::env::EnvConfig::office(), 2, 3, 1).unwrap();
        let mut l = crate::train::learner::Learner::new(&cfg, 21, 4).unwrap();
        let mut obs = vec![0.0; 2 * 21];
        env.reset_all(&mut obs);
        let mut losses = Vec::new();
        while l.updates < 40 {
            if let Some(st) = l.step(env.as_mut(), &mut obs).unwrap() {
                losses.push(st.imitation_loss);
            }
        }
        let (first, last) = (losses[0], *losses.last().unwrap());
        assert!(first > 0.0 && last < 0.2 * first, "{first} → {last}");
        let mut toy = cfg.clone();
        toy.env = toml::from_str("env = \"point_mass\"").unwrap();
        let e = crate::train::learner::Learner::new(&toy, 2, 4)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("imitation") && e.contains("flight env"), "{e}");
        let mut random = cfg;
        random.env = toml::from_str("env = \"quadrotor3d\"\nphase = \"fast\"").unwrap();
        let e = crate::train::learner::Learner::new(&random, 21, 4)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("imitation") && e.contains("fixed course"), "{e}");
    }

    #[test]
    fn bad_values_name_the_key() {
        let ok = ImitationConfig {
            actions: "lap.csv".into(),
            weight: 1.0,
            decay: 0.99,
        };
        assert!(ok.validate().is_ok());
        assert!((ok.weight_at(2) - 0.9801).abs() < 1e-12);
        let e = ImitationConfig {
            weight: -1.0,
            ..ok.clone()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("imitation.weight") && e.contains("-1"), "{e}");
        let e = ImitationConfig {
            decay: 0.0,
            ..ok.clone()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("imitation.decay") && e.contains("(0, 1]"), "{e}");
        let e = ImitationConfig {
            actions: " ".into(),
            ..ok
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("imitation.actions"), "{e}");
    }
}
