//! The faithful configs hold the original's hyper-parameters, and every run in `results/paper/` was
//! made from its phase's faithful config with nothing changed but step counts, evaluation
//! cadence, seed, threads and the start model.
//!
//! The expected values are transcribed from the original training scripts and RLZoo 0.5.12's PPO
//! defaults as `docs/training.md` lists them, not read from the crate's own defaults.

use flyonic::config::{ActionTiming, EntropyFormula, InitLoad, LrSchedule, SquashKind, TrainConfig};
use flyonic::policy::{Activation, LogStdMode};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load(path: &Path) -> TrainConfig {
    let cfg = TrainConfig::from_toml_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    cfg.validate()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    cfg
}

/// One phase of the paper's curriculum as the original scripts ran it.
struct Phase {
    name: &'static str,
    env: &'static str,
    phase: &'static str,
    hidden: [usize; 2],
    /// Hidden-layer activation of actor and critic.
    activation: Activation,
    lr: f64,
    total_steps: u64,
    save_every: u64,
    test_episodes: usize,
    /// The phase starts from a checkpoint of an earlier phase (weights and ADAM moments).
    warm_start: bool,
}

const PHASES: [Phase; 7] = [
    Phase {
        name: "vtol2d_slow",
        env: "vtol2d",
        phase: "slow",
        hidden: [128, 128],
        activation: Activation::Tanh,
        lr: 1e-3,
        total_steps: 1_500_000,
        save_every: 10_000,
        test_episodes: 200,
        warm_start: false,
    },
    Phase {
        name: "vtol2d_fast",
        env: "vtol2d",
        phase: "fast",
        hidden: [128, 128],
        activation: Activation::Tanh,
        lr: 1e-3,
        total_steps: 1_500_000,
        save_every: 10_000,
        test_episodes: 200,
        warm_start: true,
    },
    Phase {
        name: "quadrotor3d_slow",
        env: "quadrotor3d",
        phase: "slow",
        hidden: [256, 256],
        activation: Activation::Tanh,
        lr: 1e-4,
        total_steps: 40_000_000,
        save_every: 100_000,
        test_episodes: 200,
        warm_start: false,
    },
    Phase {
        // The second faithful variant: the network of the original's trained 3D checkpoint
        // (docs/quirks.md, Q3), everything else as `quadrotor3d_slow`.
        name: "quadrotor3d_slow_relu",
        env: "quadrotor3d",
        phase: "slow",
        hidden: [256, 128],
        activation: Activation::Relu,
        lr: 1e-4,
        total_steps: 40_000_000,
        save_every: 100_000,
        test_episodes: 200,
        warm_start: false,
    },
    Phase {
        name: "quadrotor3d_fast",
        env: "quadrotor3d",
        phase: "fast",
        hidden: [256, 256],
        activation: Activation::Tanh,
        lr: 1e-4,
        total_steps: 60_000_000,
        save_every: 100_000,
        test_episodes: 200,
        warm_start: true,
    },
    Phase {
        name: "office_slow",
        env: "office",
        phase: "slow",
        hidden: [256, 256],
        activation: Activation::Tanh,
        lr: 1e-4,
        total_steps: 2_000_000,
        save_every: 100_000,
        test_episodes: 30,
        warm_start: true,
    },
    Phase {
        name: "office_fast",
        env: "office",
        phase: "fast",
        hidden: [256, 256],
        activation: Activation::Tanh,
        lr: 1e-4,
        total_steps: 4_000_000,
        save_every: 100_000,
        test_episodes: 30,
        warm_start: true,
    },
];

#[test]
fn faithful_configs_hold_the_originals_values() {
    for p in &PHASES {
        let c = load(&root().join("configs/paper").join(format!("{}.toml", p.name)));
        let what = p.name;
        // The env table names the environment and the reward phase and nothing else: every
        // environment key keeps its faithful default.
        let keys: Vec<&str> = c.env.keys().map(String::as_str).collect();
        assert_eq!(keys, ["env", "phase"], "{what}: [env] overrides {keys:?}");
        assert_eq!(c.env["env"].as_str(), Some(p.env), "{what}");
        assert_eq!(c.env["phase"].as_str(), Some(p.phase), "{what}");
        // Networks: two hidden layers, state-dependent logσ head, raw Gaussian samples.
        assert_eq!(c.policy.hidden, p.hidden.to_vec(), "{what}");
        assert_eq!(c.policy.activation, p.activation, "{what}");
        assert_eq!(c.policy.log_std, LogStdMode::StateDependent, "{what}");
        assert_eq!(c.policy.squash, SquashKind::None, "{what}");
        assert!(!c.policy.obs_norm, "{what}");
        // RLZoo 0.5.12 PPO defaults, 8 envs, update every 1024 vector steps.
        let o = &c.ppo;
        assert_eq!(
            (o.num_envs, o.rollout_steps, o.epochs, o.minibatches),
            (8, 1024, 4, 4),
            "{what}"
        );
        assert_eq!((o.gamma, o.gae_lambda, o.clip_range), (0.99, 0.95, 0.2), "{what}");
        assert_eq!(
            (o.actor_weight, o.critic_weight, o.entropy_weight),
            (1.0, 0.5, 0.01),
            "{what}"
        );
        assert_eq!(o.entropy, EntropyFormula::Rlzoo, "{what}");
        assert_eq!(o.max_grad_norm, 0.5, "{what}");
        assert_eq!((o.lr, o.lr_schedule), (p.lr, LrSchedule::Constant), "{what}");
        assert_eq!(
            (o.adam_beta1, o.adam_beta2, o.adam_eps),
            (0.9, 0.999, 1e-8),
            "{what}"
        );
        assert!(!o.normalize_advantages && o.value_clip.is_none(), "{what}");
        assert_eq!(o.action_timing, ActionTiming::Rlzoo, "{what}");
        // Schedule: length, save/validate cadence, test episodes (stochastic), warm start.
        assert_eq!(c.train.total_steps, p.total_steps, "{what}");
        assert_eq!(
            (c.train.checkpoint_every, c.eval.every),
            (p.save_every, p.save_every),
            "{what}"
        );
        assert_eq!(c.eval.episodes, p.test_episodes, "{what}");
        assert!(!c.eval.deterministic, "{what}");
        assert_eq!(c.train.init_from.is_some(), p.warm_start, "{what}");
        assert_eq!(c.train.init_load, InitLoad::WeightsAndOptimizer, "{what}");
    }
}

/// Every leaf of a config as `dotted.key → value`.
fn leaves(cfg: &TrainConfig) -> BTreeMap<String, toml::Value> {
    crate::toml_leaves(&toml::Value::try_from(cfg).unwrap())
}

/// What a reproduction run may change: step counts, evaluation cadence, seed, threads, start model.
const MAY_DIFFER: [&str; 7] = [
    "seed",
    "threads",
    "train.total_steps",
    "train.checkpoint_every",
    "train.keep_checkpoints",
    "train.init_from",
    "eval.every",
];

/// The faithful config a run directory of `results/paper/` was made from: its name, or its name
/// less a `_seed<N>` suffix (a repeat of the phase with another seed).
fn phase_of(dir_name: &str) -> Option<&'static Phase> {
    let base = match dir_name.rsplit_once("_seed") {
        Some((base, n)) if !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()) => base,
        _ => dir_name,
    };
    PHASES.iter().find(|p| p.name == base)
}

#[test]
fn paper_runs_differ_from_their_faithful_config_only_in_schedule_keys() {
    let dir = root().join("results/paper");
    let mut checked = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let entry = entry.unwrap();
        let run = entry.path().join("config.toml");
        if !run.exists() {
            continue;
        }
        let name = entry.file_name().into_string().unwrap();
        let p = phase_of(&name).unwrap_or_else(|| {
            panic!(
                "{}: no faithful config configs/paper/<phase>.toml for this run",
                run.display()
            )
        });
        let shipped = leaves(&load(
            &root().join("configs/paper").join(format!("{}.toml", p.name)),
        ));
        let used = leaves(&load(&run));
        let keys: std::collections::BTreeSet<&String> = shipped.keys().chain(used.keys()).collect();
        for k in keys {
            if shipped.get(k) != used.get(k) {
                assert!(
                    MAY_DIFFER.contains(&k.as_str()),
                    "{}: `{k}` is {:?} in the run but {:?} in configs/paper/{}.toml",
                    run.display(),
                    used.get(k),
                    shipped.get(k),
                    p.name
                );
            }
        }
        checked.push(name);
    }
    // Every phase of the curriculum has its run.
    for p in &PHASES {
        assert!(
            checked.iter().any(|c| c == p.name),
            "results/paper/{}/config.toml is missing",
            p.name
        );
    }
    assert_eq!(
        phase_of("quadrotor3d_slow_seed2").map(|p| p.name),
        Some("quadrotor3d_slow")
    );
    assert!(phase_of("quadrotor3d_slow_seed").is_none() && phase_of("tuned").is_none());
}
