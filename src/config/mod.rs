//! The training configuration: one TOML file holds every hyper-parameter of a run.
//!
//! Defaults are the faithful 3D slow phase (docs/training.md); a file overrides only what it
//! lists. Unknown keys and wrong types are parse errors that quote the line; out-of-range values
//! are errors naming the field, the value and the allowed range.
//!
//! ```toml
//! seed = 1
//! threads = 2
//!
//! [env]                        # the environment: `env = KIND` and that kind's keys
//! env = "quadrotor3d"          # quadrotor3d | vtol2d | office | point_mass (toy)
//! phase = "slow"
//!
//! [policy]
//! hidden = [256, 256]
//! activation = "tanh"
//!
//! [ppo]
//! lr = 1e-4
//! rollout_steps = 1024         # vector steps between updates
//! num_envs = 8
//!
//! [train]
//! total_steps = 40_000_000     # vector steps (each = num_envs transitions)
//! checkpoint_every = 100_000
//!
//! [eval]
//! every = 100_000
//! episodes = 200
//! env = { r_tol = 0.3 }        # optional: evaluate on another env (default: the training env)
//!
//! [[curriculum.phase]]         # optional: phases run in order (crate::config::curriculum)
//! name = "slow"
//! steps = 500_000
//! ```

pub mod curriculum;
pub mod imitation;
pub mod memory;
pub mod plan;

pub use memory::{MemoryEstimate, DEFAULT_MAX_MEMORY_GIB};

use crate::config::curriculum::Curriculum;
use crate::config::imitation::ImitationConfig;
use crate::policy::{Activation, ActorCriticSpec, LogStdMode};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The built-in default run of `flyonic train` without a CONFIG: the quick 3D slow-phase recipe
/// `configs/recipes/quickstart.toml` (flies within a minute of CPU time; see docs/training.md). The per-key defaults of
/// [`TrainConfig`] stay the faithful setup (`configs/paper/quadrotor3d_slow.toml`).
pub const DEFAULT_CONFIG_TOML: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/configs/recipes/quickstart.toml"
));

/// What `flyonic train` prints when it runs the built-in default: the recipe and when it is
/// expected to fly (measured, docs/training.md "The quick default").
pub const BUILTIN_NOTE: &str = "built-in quick recipe (configs/recipes/quickstart.toml): the 3D quadrotor, \
slow phase, evaluated on 200 validation courses every 10 k vector steps (640 k transitions, a few \
seconds; `flyonic eval` reports 200 other, test courses). Expected: ≥ 90 % success after 60–80 k \
vector steps (3.8–5.1 M transitions, 21–31 CPU-seconds for seeds 1–5; about as many seconds on an \
idle core), long before the bar's ETA, which counts the whole 1.5 M-step schedule: Ctrl-C \
whenever it flies well enough (a checkpoint is written). The faithful paper setup: flyonic train \
configs/paper/quadrotor3d_slow.toml";

/// Everything a training run needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Seed of every random stream: network init, action sampling, minibatch shuffling and the
    /// training environments (the evaluation set has its own `eval.seed`).
    pub seed: u64,
    /// Threads for the PPO update and the value pass. Results do not depend on it (the gradient is
    /// always summed over `ppo.grad_shards` shards in the same order).
    pub threads: usize,
    /// The environment table: `env = KIND` plus that kind's own keys, checked by
    /// [`crate::env::choice`].
    pub env: toml::Table,
    /// Networks and action distribution.
    pub policy: PolicyConfig,
    /// PPO hyper-parameters.
    pub ppo: PpoConfig,
    /// Length of the run, checkpoints, warm start.
    pub train: RunConfig,
    /// Periodic evaluation (docs/training.md, Evaluation protocol).
    pub eval: EvalConfig,
    /// Phases run in order in one run ([`crate::config::curriculum`]; default: none, one phase of the
    /// config as it is).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub curriculum: Option<Curriculum>,
    /// A behaviour-cloning term towards a recorded lap added to the PPO loss
    /// (the trainer adds it; default: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imitation: Option<ImitationConfig>,
}

/// Networks and action distribution (docs/training.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PolicyConfig {
    /// Hidden widths of the actor trunk and the critic (3D: [256, 256]; 2D: [128, 128]).
    pub hidden: Vec<usize>,
    /// Hidden activation: `tanh` (the code) or `relu` (the trained 3D checkpoint, docs/quirks.md Q3).
    pub activation: Activation,
    /// `state_dependent` (faithful: a linear head) or `state_independent` (a free vector).
    pub log_std: LogStdMode,
    /// Initial `logσ` for `state_independent`.
    pub log_std_init: f64,
    /// Sample → env action: `none` (faithful: raw samples), `clip` or `tanh` into
    /// `[action_low, action_high]`.
    pub squash: SquashKind,
    /// Lower action bounds for `squash = "clip" | "tanh"`, one per action dimension.
    pub action_low: Vec<f64>,
    /// Upper action bounds.
    pub action_high: Vec<f64>,
    /// Normalise observations with running statistics (off in the original).
    pub obs_norm: bool,
    /// A privileged critic (not in the original; default 0, off): the critic also sees up to this
    /// many course segments after the two targets the observation shows, and the number of
    /// targets left ([`crate::env::course::Course::course_ahead`]; docs/training.md, A critic that
    /// sees the course). The actor, and so every exported policy, is unchanged.
    #[serde(skip_serializing_if = "is_zero")]
    pub critic_course: usize,
    /// Scale of the initial `μ`-head weights, in [0, 1] (default 1: the faithful Glorot init;
    /// CleanRL's PPO uses 0.01). A small scale starts every observation at the centre of the
    /// action range (with `squash`, the middle of `[action_low, action_high]`), so the first
    /// rollouts explore around one action instead of a random linear map of the observation.
    #[serde(skip_serializing_if = "is_one")]
    pub mean_init_scale: f64,
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// Sample → env action map (see [`crate::policy::ActionSquash`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SquashKind {
    /// Raw samples (faithful).
    None,
    /// `clamp(u, low, high)`.
    Clip,
    /// `low + (tanh u + 1)/2·(high − low)`.
    Tanh,
}

/// Learning-rate schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LrSchedule {
    /// `η` throughout (faithful).
    Constant,
    /// `η·(1 − t/total_steps)` at each update, `t` = vector steps taken before it (CleanRL's
    /// `anneal_lr`). Since the schedule depends on `train.total_steps`, a resume may not change
    /// it (the learning rate would jump); train longer with a new run and `train.init_from`.
    Linear,
    /// `η·(1 − (t − t₀)/(t₁ − t₀))` with `[t₀, t₁)` the vector steps of the current curriculum
    /// phase ([`TrainConfig::phase_window`]; the last phase ends at `train.total_steps`): each
    /// phase anneals its own `lr` to zero, as a chain of warm-started runs with `linear` did, run
    /// by run. Every phase but the last must advance by `steps`. Without a curriculum: `linear`.
    LinearPerPhase,
}

/// Which entropy enters the loss.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EntropyFormula {
    /// RLZoo 0.5.12's `(n_a(ln 2π + 1) + Σ logσ)/2` (faithful; the logσ sum is halved).
    Rlzoo,
    /// The exact Gaussian entropy `Σ (logσ + ½(1 + ln 2π))`.
    Exact,
}

/// When the first action of each rollout is sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionTiming {
    /// RLZoo: the action of the update step is sampled *before* the update and flown after it,
    /// and its log-probability (from the pre-update policy) is the old log-prob of the first
    /// transition of the next rollout (faithful, docs/training.md).
    Rlzoo,
    /// CleanRL: update first, then sample that step's action with the new policy.
    Fresh,
}

/// What `train.init_from` loads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitLoad {
    /// Weights and ADAM moments (faithful: the original replaced the whole `ActorCritic`).
    WeightsAndOptimizer,
    /// Weights only, fresh ADAM.
    Weights,
}

/// PPO hyper-parameters (docs/training.md; RLZoo 0.5.12 defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// Parallel environments N.
    pub num_envs: usize,
    /// Vector steps between updates (the trajectory capacity, 1024).
    pub rollout_steps: usize,
    /// Discount γ.
    pub gamma: f64,
    /// GAE λ.
    pub gae_lambda: f64,
    /// PPO clip ε (ratio clamped to [1 − ε, 1 + ε]).
    pub clip_range: f64,
    /// Passes over each rollout.
    pub epochs: usize,
    /// Minibatches per pass (RLZoo's `n_microbatches`); must divide `num_envs · rollout_steps`
    /// (an uneven split is refused rather than dropping rows).
    pub minibatches: usize,
    /// Weight of the clipped surrogate loss.
    pub actor_weight: f64,
    /// Weight of the value loss `mean((R − V)²)`.
    pub critic_weight: f64,
    /// Weight of the entropy bonus.
    pub entropy_weight: f64,
    /// Entropy formula in the loss.
    pub entropy: EntropyFormula,
    /// Global gradient-norm limit.
    pub max_grad_norm: f64,
    /// ADAM learning rate η (3D 1e-4, 2D 1e-3).
    pub lr: f64,
    /// Learning-rate schedule.
    pub lr_schedule: LrSchedule,
    /// ADAM β₁.
    pub adam_beta1: f64,
    /// ADAM β₂.
    pub adam_beta2: f64,
    /// ADAM ε.
    pub adam_eps: f64,
    /// Normalise advantages per minibatch (off in the original).
    pub normalize_advantages: bool,
    /// Clip the value change to ±this around the rollout's value (off when absent).
    pub value_clip: Option<f64>,
    /// Action timing around updates.
    pub action_timing: ActionTiming,
    /// The gradient is computed in this many equal parts and summed in order, so results are
    /// the same for any thread count (and the parts run in parallel).
    pub grad_shards: usize,
}

/// Length of the run, checkpoints and warm start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Vector steps to train for (each = `ppo.num_envs` transitions).
    pub total_steps: u64,
    /// Write a checkpoint every this many vector steps (and at the end, and on Ctrl-C).
    pub checkpoint_every: u64,
    /// Keep every periodic checkpoint under `checkpoints/` (the latest is always `checkpoint.safetensors`).
    pub keep_checkpoints: bool,
    /// Start from this checkpoint (curriculum: the fast phase starts from the slow one).
    pub init_from: Option<PathBuf>,
    /// What `init_from` loads.
    pub init_load: InitLoad,
    /// On a warm start, set the state-independent `logσ` of every action dimension to this value
    /// instead of the loaded one (default: none, keep it). A continuation with less action noise:
    /// the lap that is best under a narrower σ can run closer to the balls' edges.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init_log_std: Option<f64>,
    /// Refuse a config whose estimated memory ([`TrainConfig::memory_estimate`]) exceeds this
    /// many GiB (default: 8); raise it to run larger networks or rollouts. Does not change results.
    pub max_memory_gib: f64,
}

/// Periodic evaluation on a fixed, seeded test set (docs/training.md, Evaluation protocol).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalConfig {
    /// Evaluate every this many vector steps (0 = never; always once at the end).
    pub every: u64,
    /// Test episodes per evaluation (200; office 30).
    pub episodes: usize,
    /// Seed of the test set and of the evaluation's action noise (fixed, so every evaluation
    /// flies the same courses with the same noise).
    pub seed: u64,
    /// Fly the mean action instead of sampling (the original samples).
    pub deterministic: bool,
    /// The periodic evaluation (eval.csv, the progress bar, a phase's `success` rule) flies the
    /// courses of this seed instead of `eval.seed`'s: a validation set, so that no decision of a
    /// run reads the test courses that `flyonic eval` reports (those of `eval.seed`). Required by
    /// a `success` rule; must differ from `eval.seed`. Default: none (the test courses, watched
    /// but never acted on).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation_seed: Option<u64>,
    /// Evaluate on another environment than the training one: keys merged over the training
    /// `[env]` table (of the current phase, in a curriculum), or a whole env table when it names
    /// `env` (e.g. `env = { env = "office" }`). Default: none (the training env).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub env: Option<toml::Table>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        let mut env = toml::Table::new();
        env.insert("env".into(), toml::Value::String("quadrotor3d".into()));
        TrainConfig {
            seed: 1,
            threads: 2,
            env,
            policy: PolicyConfig::default(),
            ppo: PpoConfig::default(),
            train: RunConfig::default(),
            eval: EvalConfig::default(),
            curriculum: None,
            imitation: None,
        }
    }
}

impl Default for PolicyConfig {
    fn default() -> Self {
        PolicyConfig {
            hidden: vec![256, 256],
            activation: Activation::Tanh,
            log_std: LogStdMode::StateDependent,
            log_std_init: 0.0,
            squash: SquashKind::None,
            action_low: Vec::new(),
            action_high: Vec::new(),
            obs_norm: false,
            critic_course: 0,
            mean_init_scale: 1.0,
        }
    }
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            num_envs: 8,
            rollout_steps: 1024,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip_range: 0.2,
            epochs: 4,
            minibatches: 4,
            actor_weight: 1.0,
            critic_weight: 0.5,
            entropy_weight: 0.01,
            entropy: EntropyFormula::Rlzoo,
            max_grad_norm: 0.5,
            lr: 1e-4,
            lr_schedule: LrSchedule::Constant,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            normalize_advantages: false,
            value_clip: None,
            action_timing: ActionTiming::Rlzoo,
            grad_shards: 2,
        }
    }
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            total_steps: 40_000_000,
            checkpoint_every: 100_000,
            keep_checkpoints: true,
            init_from: None,
            init_load: InitLoad::WeightsAndOptimizer,
            init_log_std: None,
            max_memory_gib: DEFAULT_MAX_MEMORY_GIB,
        }
    }
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            every: 100_000,
            episodes: 200,
            seed: 1_000_003,
            deterministic: false,
            validation_seed: None,
            env: None,
        }
    }
}

/// The TOML of `path` (a table) with its `extends` chain merged in (see
/// [`TrainConfig::from_toml_file`]); `seen` holds the files already on the chain, to refuse a
/// cycle.
fn resolve_extends(path: &Path, seen: &mut Vec<PathBuf>) -> Result<toml::Value> {
    let parse = |message: String| Error::Parse {
        path: path.to_path_buf(),
        message,
    };
    let text = crate::io::read_config_text(path)?;
    let mut table: toml::Table = toml::from_str(&text).map_err(|e| parse(e.to_string()))?;
    let Some(base) = table.remove("extends") else {
        return Ok(toml::Value::Table(table));
    };
    let toml::Value::String(rel) = base else {
        return Err(Error::invalid(
            format!("extends (in {})", path.display()),
            base,
            "must be the path of a config file, relative to this one",
        ));
    };
    let base_path = path.parent().unwrap_or(Path::new("")).join(&rel);
    let here = std::fs::canonicalize(path).map_err(|e| Error::io(path, e))?;
    seen.push(here);
    let key = std::fs::canonicalize(&base_path).map_err(|e| {
        parse(format!(
            "extends = {rel:?}: cannot read {}: {e}",
            base_path.display()
        ))
    })?;
    if let Some(start) = seen.iter().position(|p| *p == key) {
        let chain: Vec<String> = seen[start..]
            .iter()
            .chain([&key])
            .map(|p| p.display().to_string())
            .collect();
        return Err(parse(format!("extends makes a cycle: {}", chain.join(" → "))));
    }
    let mut merged = resolve_extends(&base_path, seen)?;
    crate::env::config::merge(&mut merged, toml::Value::Table(table));
    Ok(merged)
}

pub(crate) fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(Error::invalid(field, v, format!("must be in [{lo}, {hi}]")))
    }
}

fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(field, v, "must be a finite number > 0"))
    }
}

fn count(field: &str, v: u64, lo: u64, hi: u64) -> Result<()> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            v,
            format!("must be an integer in {lo}..={hi}"),
        ))
    }
}

impl TrainConfig {
    /// Parse and validate TOML text; `origin` names the source in error messages.
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<Self> {
        let parse = |e: toml::de::Error| Error::Parse {
            path: origin.to_path_buf(),
            message: e.to_string(),
        };
        let mut cfg: TrainConfig = toml::from_str(text).map_err(parse)?;
        if cfg.has_kind_defaults() {
            // Which keys the file sets: the text is read a second time only for such a kind.
            let written: toml::Table = toml::from_str(text).map_err(parse)?;
            cfg.apply_kind_defaults(&written);
        }
        cfg.validate().map_err(|e| match e {
            Error::Invalid {
                field,
                value,
                allowed,
            } => Error::Invalid {
                field: format!("{field} (in {})", origin.display()),
                value,
                allowed,
            },
            other => other,
        })?;
        Ok(cfg)
    }

    /// Whether the env kind named in `[env]` has training defaults of its own
    /// ([`Self::apply_kind_defaults`]): vtol2d.
    fn has_kind_defaults(&self) -> bool {
        self.env.get("env").and_then(|v| v.as_str()) == Some("vtol2d")
    }

    /// Give every key that `written` (the file as written) leaves out the default of the env kind
    /// it names in `[env]`, where the original's training setup differs by kind: the 2D notebook
    /// (`vtol2d`) trains 128-unit networks with `ppo.lr = 1e-3` for 1.5 M vector steps, saving and
    /// evaluating every 10 000 (docs/training.md, The faithful setup). The 3D kinds keep the
    /// struct defaults.
    fn apply_kind_defaults(&mut self, written: &toml::Table) {
        let set = |table: &str, key: &str| {
            written
                .get(table)
                .and_then(|t| t.as_table())
                .is_some_and(|t| t.contains_key(key))
        };
        if !set("policy", "hidden") {
            self.policy.hidden = vec![128, 128];
        }
        if !set("ppo", "lr") {
            self.ppo.lr = 1e-3;
        }
        if !set("train", "total_steps") {
            self.train.total_steps = 1_500_000;
        }
        if !set("train", "checkpoint_every") {
            self.train.checkpoint_every = 10_000;
        }
        if !set("eval", "every") {
            self.eval.every = 10_000;
        }
    }

    /// Read, parse and validate a TOML file (a regular file of at most
    /// [`crate::io::MAX_CONFIG_BYTES`]). A file may start from another one with
    /// `extends = "PATH"` (relative to the file; the named file may extend another in turn): the
    /// base's tables are merged key by key with this file's, whose arrays and values replace the
    /// base's (the rule of an `[env]` overlay). The result is the config the run uses and its
    /// checkpoint embeds; a missing base, a cycle or an `extends` that is not a string is an error
    /// naming the files.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = crate::io::read_config_text(path)?;
        if !toml::from_str::<toml::Table>(&text).is_ok_and(|t| t.contains_key("extends")) {
            return Self::from_toml_str(&text, path);
        }
        let resolved = resolve_extends(path, &mut Vec::new())?;
        let text = toml::to_string(&resolved).map_err(|e| Error::Parse {
            path: path.to_path_buf(),
            message: format!("cannot write the config resolved from its extends chain: {e}"),
        })?;
        Self::from_toml_str(&text, path)
    }

    /// The built-in default of `flyonic train` without a CONFIG: `configs/recipes/quickstart.toml`, the
    /// 3D slow phase with the recipe of issue #29 (docs/training.md, "The quick default").
    pub fn builtin() -> Self {
        Self::from_toml_str(
            DEFAULT_CONFIG_TOML,
            Path::new("<built-in configs/recipes/quickstart.toml>"),
        )
        .expect("the shipped default config is valid")
    }

    /// The config as TOML (every field written out).
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string(self)
            .map_err(|e| Error::Other(format!("cannot write the training config as TOML: {e}")))
    }

    /// The environment kind named by `env.env`.
    pub fn env_kind(&self) -> Result<&str> {
        match self.env.get("env") {
            Some(toml::Value::String(s)) => Ok(s),
            Some(v) => Err(Error::invalid(
                "env.env",
                v,
                "must be a string naming the environment",
            )),
            None => Err(Error::invalid(
                "env.env",
                "missing",
                "the [env] table must name the environment: env = \"…\"",
            )),
        }
    }

    /// Check every value that does not depend on the environment's sizes (those are checked when
    /// the environment is built: see [`TrainConfig::validate_for_env`]).
    pub fn validate(&self) -> Result<()> {
        count("threads", self.threads as u64, 1, 256)?;
        if self.env_kind()? == "point_mass" && self.policy.critic_course > 0 {
            return Err(Error::invalid(
                "policy.critic_course",
                self.policy.critic_course,
                "needs a flight env with a waypoint course (the point-mass env has none); set it to 0",
            ));
        }
        if let Some(im) = &self.imitation {
            im.validate()?;
        }
        if let Some(v) = self.train.init_log_std {
            if !(v.is_finite() && (-20.0..=2.0).contains(&v)) {
                return Err(Error::invalid("train.init_log_std", v, "must be in [-20, 2]"));
            }
            if self.train.init_from.is_none() || self.policy.log_std != LogStdMode::StateIndependent {
                return Err(Error::invalid(
                    "train.init_log_std",
                    v,
                    "needs a warm start (train.init_from) and policy.log_std = \"state_independent\"",
                ));
            }
        }
        let p = &self.policy;
        if p.hidden.len() > 16 {
            return Err(Error::invalid(
                "policy.hidden",
                format!("{:?}", p.hidden),
                "at most 16 hidden layers",
            ));
        }
        for (i, &w) in p.hidden.iter().enumerate() {
            count(&format!("policy.hidden[{i}]"), w as u64, 1, 65_536)?;
        }
        crate::error::ensure_finite("policy.log_std_init", p.log_std_init)?;
        count("policy.critic_course", p.critic_course as u64, 0, 64)?;
        in_range("policy.mean_init_scale", p.mean_init_scale, 0.0, 1.0)?;
        if p.squash == SquashKind::None && !(p.action_low.is_empty() && p.action_high.is_empty()) {
            return Err(Error::invalid(
                "policy.action_low/action_high",
                "given",
                "only used with squash = \"clip\" or \"tanh\" (remove them, or set squash)",
            ));
        }
        if p.squash != SquashKind::None && (p.action_low.is_empty() || p.action_high.is_empty()) {
            return Err(Error::invalid(
                "policy.action_low/action_high",
                "missing",
                "squash = \"clip\" / \"tanh\" needs action_low and action_high, one value per action",
            ));
        }

        let o = &self.ppo;
        count("ppo.num_envs", o.num_envs as u64, 1, 4096)?;
        count("ppo.rollout_steps", o.rollout_steps as u64, 1, 1_000_000)?;
        in_range("ppo.gamma", o.gamma, 0.0, 1.0)?;
        in_range("ppo.gae_lambda", o.gae_lambda, 0.0, 1.0)?;
        in_range("ppo.clip_range", o.clip_range, 1e-6, 10.0)?;
        count("ppo.epochs", o.epochs as u64, 1, 10_000)?;
        let batch = (o.rollout_steps * o.num_envs) as u64;
        count("ppo.minibatches", o.minibatches as u64, 1, batch)?;
        for (f, v) in [
            ("ppo.actor_weight", o.actor_weight),
            ("ppo.critic_weight", o.critic_weight),
            ("ppo.entropy_weight", o.entropy_weight),
        ] {
            in_range(f, v, 0.0, 1e6)?;
        }
        positive("ppo.max_grad_norm", o.max_grad_norm)?;
        in_range("ppo.lr", o.lr, 1e-12, 10.0)?;
        in_range("ppo.adam_beta1", o.adam_beta1, 0.0, 0.999_999_999)?;
        in_range("ppo.adam_beta2", o.adam_beta2, 0.0, 0.999_999_999)?;
        positive("ppo.adam_eps", o.adam_eps)?;
        if let Some(c) = o.value_clip {
            positive("ppo.value_clip", c)?;
        }
        if batch % o.minibatches as u64 != 0 {
            return Err(Error::invalid(
                "ppo.minibatches",
                o.minibatches,
                format!(
                    "must divide the batch ppo.num_envs · ppo.rollout_steps = {} · {} = {batch} (the uneven \
                     split would leave {} rows out of every epoch)",
                    o.num_envs,
                    o.rollout_steps,
                    batch % o.minibatches as u64
                ),
            ));
        }
        let minibatch = batch / o.minibatches as u64;
        count("ppo.grad_shards", o.grad_shards as u64, 1, 64.min(minibatch))?;

        let t = &self.train;
        count("train.total_steps", t.total_steps, 1, u64::MAX / 2)?;
        count("train.checkpoint_every", t.checkpoint_every, 1, u64::MAX / 2)?;
        in_range("train.max_memory_gib", t.max_memory_gib, 1e-3, 1e6)?;
        count("eval.episodes", self.eval.episodes as u64, 1, 10_000_000)?;
        if self.eval.validation_seed == Some(self.eval.seed) {
            return Err(Error::invalid(
                "eval.validation_seed",
                self.eval.seed,
                "must differ from eval.seed (the validation courses are not the test courses)",
            ));
        }
        self.validate_curriculum()?;
        // The environment's sizes are not known yet: one observation and one action give a lower
        // bound (the estimate grows with both), enough to refuse huge networks and rollouts here.
        self.check_memory(1, 1, false)
    }

    /// Checks that need the environment's sizes.
    pub fn validate_for_env(&self, obs_dim: usize, action_dim: usize) -> Result<()> {
        if obs_dim == 0 || action_dim == 0 {
            return Err(Error::invalid(
                "env",
                format!("observation length {obs_dim}, action length {action_dim}"),
                "both must be ≥ 1",
            ));
        }
        self.check_memory(obs_dim, action_dim, true)?;
        self.action_squash().validate(action_dim)
    }

    /// The network sizes for an environment with these dimensions.
    pub fn network_spec(&self, obs_dim: usize, action_dim: usize) -> ActorCriticSpec {
        ActorCriticSpec {
            obs_dim,
            action_dim,
            hidden: self.policy.hidden.clone(),
            activation: self.policy.activation,
            log_std: self.policy.log_std,
            log_std_init: self.policy.log_std_init,
            critic_extra: self.critic_extra(),
        }
    }

    /// Inputs the critic sees beyond the observation: `3m + 1` for `policy.critic_course = m ≥ 1`
    /// (m segments and the count of targets left), else 0.
    pub fn critic_extra(&self) -> usize {
        match self.policy.critic_course {
            0 => 0,
            m => 3 * m + 1,
        }
    }

    /// The sample → action map.
    pub fn action_squash(&self) -> crate::policy::ActionSquash {
        let (low, high) = (self.policy.action_low.clone(), self.policy.action_high.clone());
        match self.policy.squash {
            SquashKind::None => crate::policy::ActionSquash::None,
            SquashKind::Clip => crate::policy::ActionSquash::Clip { low, high },
            SquashKind::Tanh => crate::policy::ActionSquash::Tanh { low, high },
        }
    }

    /// Transitions per rollout, `rollout_steps · num_envs`.
    pub fn batch_size(&self) -> usize {
        self.ppo.rollout_steps * self.ppo.num_envs
    }

    /// Minibatch size `batch / minibatches` (validation makes the split even).
    pub fn minibatch_size(&self) -> usize {
        self.batch_size() / self.ppo.minibatches
    }

    /// Dotted paths of the fields where `self` and `other` differ, ignoring those a resumed run may
    /// change (`train.total_steps`, `train.checkpoint_every`, `train.keep_checkpoints`,
    /// `train.max_memory_gib`, `eval.every`, `threads`). With a linear `ppo.lr_schedule` the
    /// learning rate is a function of `train.total_steps`, so there it may not change either.
    pub fn resume_differences(&self, other: &TrainConfig) -> Vec<String> {
        let strip = |c: &TrainConfig| {
            let mut c = c.clone();
            if c.ppo.lr_schedule == LrSchedule::Constant {
                c.train.total_steps = 0;
            }
            c.train.checkpoint_every = 1;
            c.train.keep_checkpoints = true;
            c.train.max_memory_gib = DEFAULT_MAX_MEMORY_GIB;
            c.eval.every = 0;
            c.threads = 1;
            toml::Value::try_from(c).unwrap_or(toml::Value::Boolean(false))
        };
        let mut out = Vec::new();
        diff_values("", &strip(self), &strip(other), &mut out);
        for d in &mut out {
            if d == "train.total_steps" {
                let schedule =
                    toml::Value::try_from(self.ppo.lr_schedule).map_or(String::new(), |v| v.to_string());
                d.push_str(&format!(
                    " (ppo.lr_schedule = {schedule} anneals the learning rate over it, so a resume cannot \
                     change it; to train longer start a new run with train.init_from)"
                ));
            }
        }
        out
    }
}

/// Collect the dotted paths where two TOML values differ.
fn diff_values(path: &str, a: &toml::Value, b: &toml::Value, out: &mut Vec<String>) {
    match (a, b) {
        (toml::Value::Table(x), toml::Value::Table(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => diff_values(&p, u, v, out),
                    _ => out.push(p),
                }
            }
        }
        _ if a != b => out.push(path.to_string()),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<TrainConfig> {
        TrainConfig::from_toml_str(s, Path::new("test.toml"))
    }

    /// A config that names only its env kind trains with that kind's original setup; a key it
    /// sets stays as set, and a checkpoint's embedded config (every key written) reads back as is.
    #[test]
    fn an_env_kind_alone_gets_the_originals_training_setup_for_that_kind() {
        let two_d = parse("[env]\nenv = \"vtol2d\"\n").unwrap();
        assert_eq!(two_d.policy.hidden, [128, 128]);
        assert_eq!(two_d.ppo.lr, 1e-3);
        assert_eq!(
            (
                two_d.train.total_steps,
                two_d.train.checkpoint_every,
                two_d.eval.every
            ),
            (1_500_000, 10_000, 10_000)
        );
        let three_d = parse("[env]\nenv = \"quadrotor3d\"\n").unwrap();
        assert_eq!(
            (three_d.policy.hidden.as_slice(), three_d.ppo.lr),
            (&[256, 256][..], 1e-4)
        );
        assert_eq!(three_d.train.total_steps, 40_000_000);
        let set = parse("[env]\nenv = \"vtol2d\"\n[policy]\nhidden = [64]\n[ppo]\nlr = 5e-4\n").unwrap();
        assert_eq!((set.policy.hidden.as_slice(), set.ppo.lr), (&[64][..], 5e-4));
        assert_eq!(set.train.total_steps, 1_500_000);
        let mut embedded = two_d.clone();
        embedded.policy.hidden = vec![256, 256];
        embedded.ppo.lr = 1e-4;
        let again = parse(&embedded.to_toml_string().unwrap()).unwrap();
        assert_eq!((again.policy.hidden, again.ppo.lr), (vec![256, 256], 1e-4));
    }

    #[test]
    fn defaults_are_the_faithful_3d_setup() {
        let c = parse("[env]\nenv = \"quadrotor3d\"\n").unwrap();
        assert_eq!(c.ppo.gamma, 0.99);
        assert_eq!(
            (
                c.ppo.epochs,
                c.ppo.minibatches,
                c.ppo.rollout_steps,
                c.ppo.num_envs
            ),
            (4, 4, 1024, 8)
        );
        assert_eq!(
            (c.ppo.actor_weight, c.ppo.critic_weight, c.ppo.entropy_weight),
            (1.0, 0.5, 0.01)
        );
        assert_eq!((c.ppo.max_grad_norm, c.ppo.lr, c.ppo.adam_eps), (0.5, 1e-4, 1e-8));
        assert_eq!(c.policy.hidden, vec![256, 256]);
        assert_eq!(c.minibatch_size(), 2048);
        assert_eq!(TrainConfig::builtin().env_kind().unwrap(), "quadrotor3d");
    }

    #[test]
    fn the_builtin_default_is_the_quick_recipe_on_the_faithful_env() {
        let b = TrainConfig::builtin();
        let faithful = TrainConfig::from_toml_str(
            include_str!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/configs/paper/quadrotor3d_slow.toml"
            )),
            Path::new("quadrotor3d_slow.toml"),
        )
        .unwrap();
        // Same environment and reward phase, same test set (200 courses of the same seed).
        assert_eq!(b.env.get("env"), faithful.env.get("env"));
        assert_eq!(b.env.get("phase"), faithful.env.get("phase"));
        assert_eq!((b.eval.episodes, b.eval.seed), (200, faithful.eval.seed));
        // The first evaluation after 10 k vector steps × 64 envs = 640 k transitions (a few
        // CPU-seconds, not the faithful 100 k-step interval).
        assert_eq!(b.eval.every * b.ppo.num_envs as u64, 640_000);
        assert!(b.eval.deterministic && b.policy.obs_norm);
        // The recipe of issue #29 (docs/training.md, "The quick default"): a small network, many
        // short rollouts, a constant learning rate, a μ head that starts near zero and an action
        // range whose middle is the hover command (HoverController; tests/suite/quick_default.rs
        // checks it against the model).
        assert_eq!(b.policy.hidden, vec![64, 64]);
        assert_eq!((b.ppo.num_envs, b.ppo.rollout_steps), (64, 128));
        assert_eq!((b.ppo.lr, b.ppo.lr_schedule), (1e-3, LrSchedule::Constant));
        assert_eq!(b.policy.mean_init_scale, 0.01);
        let mid = (b.policy.action_low[0] + b.policy.action_high[0]) / 2.0;
        assert!((mid - 1.6948607235617068).abs() < 1e-12, "{mid}");
        assert_eq!(
            b.env.get("rotation_coefficients").and_then(|v| v.as_str()),
            Some("quotient")
        );
        assert_eq!(faithful.train.total_steps, 40_000_000);
        // The per-key defaults stay the faithful ones: a file naming only the env gets them.
        let bare =
            TrainConfig::from_toml_str("[env]\nenv = \"quadrotor3d\"\n", Path::new("bare.toml")).unwrap();
        assert_eq!((bare.train.total_steps, bare.eval.every), (40_000_000, 100_000));
        assert!(!bare.policy.obs_norm && !bare.eval.deterministic);
        assert!(BUILTIN_NOTE.contains("configs/recipes/quickstart.toml"));
        assert!(BUILTIN_NOTE.contains("configs/paper/quadrotor3d_slow.toml"));
    }

    #[test]
    fn unknown_keys_wrong_types_and_ranges_are_clear_errors() {
        let e = parse("[ppo]\ngama = 0.9\n").unwrap_err().to_string();
        assert!(e.contains("gama") && e.contains("test.toml"), "{e}");
        let e = parse("[ppo]\nepochs = \"four\"\n").unwrap_err().to_string();
        assert!(e.contains("epochs"), "{e}");
        let e = parse("[ppo]\ngamma = 1.5\n").unwrap_err().to_string();
        assert!(
            e.contains("ppo.gamma") && e.contains("1.5") && e.contains("[0, 1]"),
            "{e}"
        );
        let e = parse("[policy]\nhidden = [256, 0]\n").unwrap_err().to_string();
        assert!(e.contains("policy.hidden[1]"), "{e}");
        let e = parse("[policy]\nsquash = \"tanh\"\n").unwrap_err().to_string();
        assert!(e.contains("action_low"), "{e}");
        let e = parse("[env]\nphase = \"slow\"\n").unwrap_err().to_string();
        assert!(e.contains("env.env"), "{e}");
        let e = parse("[ppo]\nlr = -1.0\n").unwrap_err().to_string();
        assert!(e.contains("ppo.lr"), "{e}");
        let e = parse("[policy]\nmean_init_scale = 2.0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("policy.mean_init_scale") && e.contains("[0, 1]"),
            "{e}"
        );
    }

    #[test]
    fn resume_differences_name_the_fields() {
        let a = TrainConfig::default();
        let mut b = a.clone();
        b.train.total_steps = 5;
        b.threads = 1;
        assert!(a.resume_differences(&b).is_empty());
        b.ppo.lr = 3e-4;
        b.env.insert("phase".into(), toml::Value::String("fast".into()));
        assert_eq!(
            a.resume_differences(&b),
            vec!["env.phase".to_string(), "ppo.lr".to_string()]
        );
    }

    #[test]
    fn round_trips_through_toml() {
        let mut c = TrainConfig::default();
        c.ppo.value_clip = Some(0.2);
        c.train.init_from = Some("runs/x/checkpoint.safetensors".into());
        let back = parse(&c.to_toml_string().unwrap()).unwrap();
        assert_eq!(back, c);
    }

    /// Files for an `extends` test in a fresh directory: (name, text) pairs.
    fn config_files(test: &str, files: &[(&str, &str)]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("flyonic-extends-{test}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for (name, text) in files {
            let p = dir.join(name);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        }
        dir
    }

    #[test]
    fn extends_merges_tables_and_replaces_values_along_a_chain() {
        let dir = config_files(
            "chain",
            &[
                (
                    "recipes/base.toml",
                    "seed = 3\n[env]\nenv = \"quadrotor3d\"\nphase = \"slow\"\noff_path_limit = 1.0\n\
                     [policy]\nhidden = [64, 64]\n[ppo]\nlr = 1e-4\ngamma = 0.99\n",
                ),
                ("recipes/mid.toml", "extends = \"base.toml\"\n[ppo]\nlr = 3e-4\n"),
                (
                    "experiments/top.toml",
                    "extends = \"../recipes/mid.toml\"\n[env]\nphase = \"fast\"\n[policy]\nhidden = [32]\n",
                ),
            ],
        );
        let c = TrainConfig::from_toml_file(&dir.join("experiments/top.toml")).unwrap();
        assert_eq!(c.seed, 3);
        assert_eq!(c.env["env"].as_str(), Some("quadrotor3d"));
        assert_eq!(c.env["phase"].as_str(), Some("fast"));
        assert_eq!(c.env["off_path_limit"].as_float(), Some(1.0));
        assert_eq!(c.policy.hidden, vec![32], "an array replaces the base's");
        assert_eq!((c.ppo.lr, c.ppo.gamma), (3e-4, 0.99));
        // The resolved config is what a checkpoint embeds: no `extends` left in it.
        let written = c.to_toml_string().unwrap();
        assert!(!written.contains("extends"), "{written}");
        assert_eq!(parse(&written).unwrap(), c);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn extends_refuses_a_missing_base_a_cycle_and_a_non_string() {
        let dir = config_files(
            "errors",
            &[
                ("missing.toml", "extends = \"nowhere.toml\"\n"),
                ("a.toml", "extends = \"b.toml\"\n"),
                ("b.toml", "extends = \"a.toml\"\n"),
                ("self.toml", "extends = \"self.toml\"\n"),
                ("number.toml", "extends = 3\n"),
            ],
        );
        let err = |name: &str| {
            TrainConfig::from_toml_file(&dir.join(name))
                .unwrap_err()
                .to_string()
        };
        let e = err("missing.toml");
        assert!(e.contains("missing.toml") && e.contains("nowhere.toml"), "{e}");
        let e = err("a.toml");
        assert!(
            e.contains("cycle") && e.contains("a.toml") && e.contains("b.toml"),
            "{e}"
        );
        let e = err("self.toml");
        assert!(e.contains("cycle") && e.contains("self.toml"), "{e}");
        let e = err("number.toml");
        assert!(e.contains("extends") && e.contains("number.toml"), "{e}");
        std::fs::remove_dir_all(dir).unwrap();
    }
}
