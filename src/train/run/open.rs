//! Opening a run: checking every phase's env before anything is allocated, a fresh start or a
//! warm start (`train.init_from`), or a resume from the run directory's checkpoint.

use super::*;

/// Build one env of every phase (training and evaluation) and check that they all have the
/// observation and action sizes of the first, and that a phase without `restart` can take over
/// the episodes of the phase before it. Returns the sizes.
pub(super) fn check_phase_envs(cfg: &TrainConfig, plan: &RunPlan) -> Result<(usize, usize)> {
    let first_choice = EnvChoice::parse(&cfg.env)?;
    let first = first_choice.make_vec_env(1, cfg.seed, 1)?;
    let dims = (first.obs_dim(), first.action_dim());
    let mut prev = first;
    for (k, phase) in plan.phases.iter().enumerate() {
        let pc = &phase.config;
        // The config key an error names: the phase's env (or evaluation env) and `key` in it.
        let field = |what: &str, key: &str| {
            if cfg.curriculum.is_some() {
                format!("curriculum.phase[{k}] {what}{key}")
            } else {
                format!("eval.env{key}")
            }
        };
        let (env_choice, eval_choice) = (&phase.env, &phase.eval_env);
        for (what, c) in [("env", env_choice), ("eval env", eval_choice)] {
            if c.velocity_frame() != first_choice.velocity_frame() {
                return Err(Error::invalid(
                    field(what, ".velocity_frame"),
                    format!("\"{}\"", c.velocity_frame().name()),
                    format!(
                        "every env of a run needs the training env's \"{}\": the velocity entries \
                         would hold another quantity",
                        first_choice.velocity_frame().name()
                    ),
                ));
            }
            if c.lookahead_targets() != first_choice.lookahead_targets() {
                return Err(Error::invalid(
                    field(what, ".lookahead_targets"),
                    c.lookahead_targets(),
                    format!(
                        "every env of a run needs the training env's {}: the observation entries \
                         would mean something else",
                        first_choice.lookahead_targets()
                    ),
                ));
            }
        }
        let env = env_choice.make_vec_env(1, pc.seed, 1)?;
        let eval = eval_choice.make_vec_env(1, pc.eval.seed, 1)?;
        for (what, e) in [("env", &env), ("eval env", &eval)] {
            if (e.obs_dim(), e.action_dim()) != dims {
                return Err(Error::invalid(
                    field(what, ""),
                    format!(
                        "observation length {}, action length {}",
                        e.obs_dim(),
                        e.action_dim()
                    ),
                    format!(
                        "every env of a run needs the first's sizes ({}, {}): the policy is shared",
                        dims.0, dims.1
                    ),
                ));
            }
        }
        let mut env = env;
        if k > 0 && !cfg.phases()[k].restart {
            carry_episodes(prev.as_ref(), env.as_mut(), k)?;
        }
        prev = env;
    }
    Ok(dims)
}

pub(super) fn init_from(
    cfg: &TrainConfig,
    first_env: &EnvChoice,
    learner: &mut Learner,
    kind: &str,
    observer: &mut dyn TrainObserver,
) -> Result<()> {
    let Some(path) = &cfg.train.init_from else {
        return Ok(());
    };
    // A missing or unreadable file names the config key that asked for it.
    let ck = Checkpoint::read(path).map_err(|e| match e {
        Error::Io { path, source } => {
            let msg = format!("train.init_from (or --init-from): {source}");
            Error::io(path, std::io::Error::new(source.kind(), msg))
        }
        other => other,
    })?;
    ck.check_dims(kind, learner.net.obs_dim(), learner.net.action_dim())?;
    ck.check_policy_compat(&cfg.policy)?;
    ck.load_weights(&mut learner.net)?;
    if cfg.train.init_load == InitLoad::WeightsAndOptimizer {
        ck.load_adam(&learner.net, &mut learner.adam)?;
        if let Some(note) = learner.adopt_optimizer_settings() {
            observer.on_message(&note);
        }
    }
    if let Some(v) = cfg
        .train
        .init_log_std
        .filter(|&v| learner.net.set_log_std(v as f32))
    {
        observer.on_message(&format!("logσ of every action set to {v} (train.init_log_std)"));
    }
    match (ck.obs_norm()?, cfg.policy.obs_norm) {
        (Some(s), true) => learner.obs_norm = Some(s),
        (Some(_), false) => {
            return Err(Error::invalid(
                "train.init_from",
                path.display(),
                "was trained with policy.obs_norm = true; set it here too",
            ))
        }
        (None, true) => observer.on_message("init_from has no observation statistics; starting them fresh"),
        (None, false) => {}
    }
    match (ck.config.critic_extra(), cfg.critic_extra()) {
        (0, e) if e > 0 => observer.on_message(&format!(
            "warm start of a critic that saw only the observation: its first layer gets {e} zero columns \
             for the course inputs (policy.critic_course = {}; docs/training.md, A critic that sees the course)",
            cfg.policy.critic_course
        )),
        (a, b) if a == b && a > 0 => {
            learner.critic_norm = ck.critic_norm()?.filter(|_| cfg.policy.obs_norm);
        }
        _ => {}
    }
    if ck.config.policy.hidden != cfg.policy.hidden {
        observer.on_message(&format!(
            "warm start into wider hidden layers {:?} → {:?}: the new units' outgoing weights are 0, so \
             the network computes what the stored one did (docs/training.md, Wider layers on a warm start)",
            ck.config.policy.hidden, cfg.policy.hidden
        ));
    }
    let (trained, first) = (ck.config.trained_env()?, first_env);
    crate::env::observation::check_velocity_frame(
        trained.velocity_frame(),
        first.velocity_frame(),
        &format!("train.init_from {}", path.display()),
    )?;
    let (from, to) = (trained.lookahead_targets(), first.lookahead_targets());
    if let Some(note) = crate::train::warm_start::adapt_lookahead(learner, from, to)? {
        observer.on_message(&note);
    }
    if ck.meta.env_kind != kind {
        observer.on_message(&format!(
            "warm start from a `{}` policy on `{kind}`",
            ck.meta.env_kind
        ));
    }
    observer.on_message(&format!(
        "initialised from {} (step {}, {})",
        path.display(),
        ck.meta.step,
        match cfg.train.init_load {
            InitLoad::WeightsAndOptimizer => "weights and ADAM state",
            InitLoad::Weights => "weights only",
        }
    ));
    Ok(())
}

/// Open the run in `out`: a new one (after `init_from`), or the one its checkpoint continues.
pub(super) fn open_run<'a>(
    cfg: &TrainConfig,
    plan: RunPlan,
    opts: &TrainOptions,
    (od, na): (usize, usize),
    observer: &'a mut dyn TrainObserver,
) -> Result<Run<'a>> {
    let out = opts.out_dir.clone();
    let ckpt_path = out.join("checkpoint.safetensors");
    let n = cfg.ppo.num_envs;
    let ck = if opts.resume {
        let (ck, fallback) = resumable_checkpoint(&out)?;
        if let Some(msg) = fallback {
            observer.on_message(&msg);
        }
        Some(ck)
    } else {
        if ckpt_path.exists() {
            return Err(Error::RunDirectory(format!(
                "{} already holds a run (checkpoint.safetensors); pass --resume to continue it or choose another --out",
                out.display()
            )));
        }
        None
    };
    let mut state = match &ck {
        None => RunState {
            curriculum: CurriculumState::first(cfg),
            ..RunState::default()
        },
        Some(ck) => RunState::from_checkpoint(ck)?,
    };
    if cfg.curriculum.is_some() && state.curriculum.is_none() {
        state.curriculum = CurriculumState::first(cfg);
    }
    if let Some(c) = state
        .curriculum
        .as_ref()
        .filter(|c| c.phase >= cfg.phases().len())
    {
        return Err(Error::RunDirectory(format!(
            "{}: the checkpoint is in phase {} of a curriculum of {} phase(s)",
            ckpt_path.display(),
            c.phase,
            cfg.phases().len()
        )));
    }
    // The phase name goes into every train.csv and eval.csv row: only the config's own
    // (validated) name of that phase is taken from a checkpoint.
    if let Some(c) = state
        .curriculum
        .as_ref()
        .filter(|c| c.name != cfg.phases()[c.phase].name)
    {
        return Err(Error::invalid(
            format!("curriculum.name (run bookkeeping of {})", ckpt_path.display()),
            format!("{:?}", c.name),
            format!(
                "must be the name of curriculum.phase[{}], {:?}: the checkpoint is corrupt",
                c.phase,
                cfg.phases()[c.phase].name
            ),
        ));
    }
    let phase = plan.phase(state.curriculum.as_ref().map_or(0, |c| c.phase));
    let (phase_cfg, choice, eval_choice) = (phase.config.clone(), phase.env.clone(), phase.eval_env.clone());
    let mut env = choice.make_vec_env(n, phase_cfg.seed, cfg.threads)?;
    let mut learner = Learner::new(&phase_cfg, od, na)?;
    let mut obs = vec![0.0; n * od];
    let header = |base| metrics::header(base, cfg.curriculum.is_some());
    let (train_header, eval_header) = (header(TRAIN_HEADER), header(EVAL_HEADER));
    let (train_csv, eval_csv);
    if let Some(ck) = &ck {
        let diffs = ck.config.resume_differences(&phase_cfg);
        if !diffs.is_empty() {
            return Err(Error::RunDirectory(format!(
                "{}: the config differs from the checkpoint's in {}; resume with the original config \
                 (only train.total_steps, train.checkpoint_every, train.keep_checkpoints, eval.every and \
                 threads may change)",
                ckpt_path.display(),
                diffs.join(", ")
            )));
        }
        if ck.meta.env_kind != choice.kind_name() {
            return Err(Error::RunDirectory(format!(
                "checkpoint is for env `{}`",
                ck.meta.env_kind
            )));
        }
        ck.check_dims(choice.kind_name(), od, na)?;
        obs = ck.restore(&mut learner)?;
        let restored = match &ck.meta.env_state {
            Some(s) => env.load_state(s),
            None => Err(Error::Other("the checkpoint holds no environment state".into())),
        };
        if let Err(e) = restored {
            if !opts.accept_fresh_episodes {
                return Err(Error::RunDirectory(format!(
                    "{}: {e}; the environments cannot be restored, so the resumed run would not be exact. \
                     Pass --accept-fresh-episodes to resume with fresh episodes (the {} steps of the \
                     rollout in progress are then discarded)",
                    ckpt_path.display(),
                    learner.buffer.len
                )));
            }
            // Fresh episodes from new streams; the partial rollout belongs to the old ones.
            let seed = phase_cfg.seed ^ learner.step.wrapping_mul(0x9E37_79B9_7F4A_7C15);
            env = choice.make_vec_env(n, seed, cfg.threads)?;
            env.reset_all(&mut obs);
            observer.on_message(&format!(
                "{e}; resuming with fresh episodes (the {} steps of the rollout in progress are discarded)",
                learner.buffer.len
            ));
            learner.buffer.clear();
        }
        let mut resume_csv = |name: &str, header: &[&str]| -> Result<CsvLog> {
            let (log, torn) = CsvLog::resume(&out.join(name), header, learner.step)?;
            if let Some(row) = torn {
                observer.on_message(&format!(
                    "{name}: dropped a partial last row written after the checkpoint: `{row}`"
                ));
            }
            Ok(log)
        };
        train_csv = resume_csv("train.csv", &train_header)?;
        eval_csv = resume_csv("eval.csv", &eval_header)?;
        if let Some(snap) = snapshot_path(&out, cfg, learner.step).filter(|p| !p.exists()) {
            write_atomic(&snap, ck.bytes())?;
            observer.on_message(&format!("wrote the missing snapshot {}", snap.display()));
        }
        observer.on_message(&format!("resumed {} at step {}", out.display(), learner.step));
    } else {
        init_from(
            cfg,
            &plan.phase(0).env,
            &mut learner,
            choice.kind_name(),
            observer,
        )?;
        env.reset_all(&mut obs);
        train_csv = CsvLog::create(&out.join("train.csv"), &train_header)?;
        eval_csv = CsvLog::create(&out.join("eval.csv"), &eval_header)?;
    }
    write_atomic(&out.join("config.toml"), cfg.to_toml_string()?.as_bytes())?;
    let tensorboard = EventWriter::create(&out)?;
    Ok(Run {
        cfg: cfg.clone(),
        eval_choice,
        choice,
        plan,
        out,
        learner,
        env,
        obs,
        state,
        train_header,
        eval_header,
        train_csv,
        eval_csv,
        tensorboard,
        finished: Vec::with_capacity(4 * n),
        stop: opts.stop.clone(),
        observer,
    })
}
