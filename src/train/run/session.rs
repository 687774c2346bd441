//! The run in progress: its state, the loop body (a vector step, the update row, evaluations,
//! phase changes, checkpoints) and the stop request seen by the evaluation.

use super::*;

/// The loop's bookkeeping saved in checkpoints.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(super) struct RunState {
    pub(super) episodes: EpisodeAccumulator,
    pub(super) last_eval_step: Option<u64>,
    /// NaN entries (an evaluation without a successful episode) go through JSON as `"NaN"`; the
    /// `null` that older checkpoints hold there reads back as NaN too.
    pub(super) last_eval: Option<[Num; 7]>,
    /// The evaluation due at the checkpoint's step was abandoned on a stop request; resume runs
    /// it first. (Absent in older checkpoints: false.)
    #[serde(default)]
    pub(super) eval_pending: bool,
    /// The run's place in its curriculum (absent without one, and in older checkpoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) curriculum: Option<CurriculumState>,
}

impl RunState {
    /// The bookkeeping saved in `ck`, checked against the checkpoint it belongs to: a file whose
    /// bookkeeping does not parse or does not fit its step is refused, not replaced.
    pub(super) fn from_checkpoint(ck: &Checkpoint) -> Result<Self> {
        let bad = |what: String| Error::Checkpoint {
            path: ck.path.clone(),
            message: format!("the run bookkeeping {what}; the checkpoint is corrupt"),
        };
        let s: RunState =
            serde_json::from_value(ck.meta.run.clone()).map_err(|e| bad(format!("does not parse ({e})")))?;
        let step = ck.meta.step;
        if let Some(e) = s.last_eval_step.filter(|&e| e > step) {
            return Err(bad(format!(
                "has its last evaluation at step {e}, after the checkpoint's step {step}"
            )));
        }
        let ep = &s.episodes;
        if ep.successes > ep.count
            || !ep.return_sum.is_finite()
            || !(ep.length_sum.is_finite() && ep.length_sum >= 0.0)
        {
            return Err(bad(format!("holds impossible episode statistics ({ep:?})")));
        }
        if let Some(c) = &s.curriculum {
            let ordered = c.starts.first() == Some(&0) && c.starts.windows(2).all(|w| w[0] <= w[1]);
            if !ordered || c.starts.last().is_some_and(|&l| l > step) || c.starts.len() != c.phase + 1 {
                return Err(bad(format!(
                    "holds phase starts {:?} that do not fit phase {} at step {step}",
                    c.starts, c.phase
                )));
            }
        }
        Ok(s)
    }
}

pub(super) struct Run<'a> {
    /// The run's config as given; `learner.cfg` is the current phase's ([`TrainConfig::phase_config`]).
    pub(super) cfg: TrainConfig,
    /// The current phase's training environment.
    pub(super) choice: EnvChoice,
    /// The current phase's evaluation environment.
    pub(super) eval_choice: EnvChoice,
    /// The run's phases, resolved once.
    pub(super) plan: RunPlan,
    pub(super) out: PathBuf,
    pub(super) learner: Learner,
    pub(super) env: Box<dyn VecEnvironment + Send>,
    pub(super) obs: Vec<f64>,
    pub(super) state: RunState,
    /// The columns of train.csv and eval.csv (with the phase columns in a curriculum run).
    pub(super) train_header: Vec<&'static str>,
    pub(super) eval_header: Vec<&'static str>,
    pub(super) train_csv: CsvLog,
    pub(super) eval_csv: CsvLog,
    pub(super) tensorboard: EventWriter,
    pub(super) finished: Vec<EpisodeSummary>,
    pub(super) stop: Option<Arc<AtomicBool>>,
    pub(super) observer: &'a mut dyn TrainObserver,
}

/// The evaluation env of a run that may be asked to stop: once `stop` is set, the step ends every
/// episode at once (an empty summary, nothing simulated) and [`VecEnvironment::stop_requested`]
/// ends the evaluation loop after that step, however many episodes are left; `abandoned` says so
/// and the run discards the result.
pub(super) struct StopOnRequest<'a> {
    pub(super) env: &'a mut dyn VecEnvironment,
    pub(super) stop: Option<&'a AtomicBool>,
    pub(super) abandoned: bool,
}

impl VecEnvironment for StopOnRequest<'_> {
    fn num_envs(&self) -> usize {
        self.env.num_envs()
    }

    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    fn action_dim(&self) -> usize {
        self.env.action_dim()
    }

    fn reset_all(&mut self, obs: &mut [f64]) {
        self.env.reset_all(obs)
    }

    fn step(
        &mut self,
        actions: &[f64],
        obs: &mut [f64],
        rewards: &mut [f64],
        dones: &mut [bool],
        truncated: &mut [bool],
    ) {
        self.abandoned = self.abandoned || self.stop.is_some_and(|s| s.load(Ordering::SeqCst));
        if self.abandoned {
            rewards.fill(0.0);
            dones.fill(true);
            truncated.fill(true);
        } else {
            self.env.step(actions, obs, rewards, dones, truncated);
        }
    }

    fn stop_requested(&self) -> bool {
        self.abandoned
    }

    fn drain_finished(&mut self, out: &mut Vec<EpisodeSummary>) {
        if self.abandoned {
            out.extend(std::iter::repeat_n(
                EpisodeSummary::default(),
                self.env.num_envs(),
            ));
        } else {
            self.env.drain_finished(out);
        }
    }
}

impl Run<'_> {
    pub(super) fn checkpoint_path(&self) -> PathBuf {
        self.out.join("checkpoint.safetensors")
    }

    /// The current phase's advance rule ([`Advance::Never`] without a curriculum).
    pub(super) fn rule(&self) -> Advance {
        match &self.state.curriculum {
            Some(c) => self.cfg.phases()[c.phase].advance(),
            None => Advance::Never,
        }
    }

    /// The vector step at which the current phase began (0 without a curriculum).
    pub(super) fn phase_start(&self) -> u64 {
        self.state.curriculum.as_ref().map_or(0, CurriculumState::start)
    }

    /// Whether the periodic evaluation is due at `step` (every `eval.every` steps of the phase).
    pub(super) fn eval_due(&self, step: u64) -> bool {
        let every = self.cfg.eval.every;
        every > 0 && (step - self.phase_start()) % every == 0
    }

    /// `row` with the phase columns appended in a curriculum run.
    pub(super) fn with_phase(&self, mut row: Vec<String>) -> Vec<String> {
        if let Some(c) = &self.state.curriculum {
            row.extend([c.phase.to_string(), c.name.clone()]);
        }
        row
    }

    /// Evaluate at the current step; false if a stop request abandoned it (module docs). An
    /// evaluation on the phase's schedule counts towards its `success` rule; another one (the
    /// last of a run, or the one closing a phase) does not, so that a run cut short and resumed
    /// advances where the uninterrupted one does.
    pub(super) fn evaluate(&mut self) -> Result<bool> {
        let cfg = &self.cfg;
        let seed = cfg.eval.validation_seed.unwrap_or(cfg.eval.seed);
        let mut inner = self
            .eval_choice
            .make_vec_env(cfg.ppo.num_envs, seed, cfg.threads)?;
        let mut env = StopOnRequest {
            env: inner.as_mut(),
            stop: self.stop.as_deref(),
            abandoned: false,
        };
        let mut policy = self.learner.policy();
        let mut rng = stream(seed, STREAM_EVAL);
        let m = evaluate(
            &mut policy,
            &mut env,
            cfg.eval.episodes,
            cfg.eval.deterministic,
            &mut rng,
        )?;
        self.state.eval_pending = env.abandoned;
        if env.abandoned {
            self.observer.on_message(&format!(
                "stop requested: the evaluation at step {} is abandoned; --resume runs it again",
                self.learner.step
            ));
            return Ok(false);
        }
        let step = self.learner.step;
        let row = self.with_phase(eval_row(step, step * cfg.ppo.num_envs as u64, &m));
        self.eval_csv.row(&row)?;
        self.eval_csv.flush()?;
        self.train_csv.flush()?;
        self.tensorboard.row("eval", &self.eval_header, &row)?;
        self.observer.on_csv_row("eval.csv", &self.eval_header, &row);
        self.state.last_eval_step = Some(step);
        self.state.last_eval = Some(m.to_array().map(Num));
        let (rule, due) = (self.rule(), self.eval_due(step));
        if let Some(c) = self.state.curriculum.as_mut().filter(|_| due) {
            c.record_eval(rule, m.success_rate);
        }
        self.observer.on_metrics_written(&self.out, &self.phase_marks())?;
        self.observer.on_eval(step, &m);
        self.observer.on_eval_policy(step, &m, &mut policy)?;
        Ok(true)
    }

    /// The starts of the phases after the first, for the plots.
    pub(super) fn phase_marks(&self) -> Vec<(f64, String)> {
        let Some(c) = &self.state.curriculum else {
            return Vec::new();
        };
        c.starts
            .iter()
            .zip(self.cfg.phases())
            .skip(1)
            .map(|(&s, p)| (s as f64, p.name.clone()))
            .collect()
    }

    /// After a vector step: the evaluation if `due`, then the end of the phase if its rule says
    /// so. False if a stop request abandoned an evaluation.
    pub(super) fn evaluate_and_advance(&mut self, due: bool) -> Result<bool> {
        if due && !self.evaluate()? {
            return Ok(false);
        }
        let step = self.learner.step;
        let over = self
            .state
            .curriculum
            .as_ref()
            .is_some_and(|c| !c.complete && c.phase_over(self.rule(), step));
        if !over {
            return Ok(true);
        }
        // Every phase ends with an evaluation of its final policy on its own env.
        if self.state.last_eval_step != Some(step) && !self.evaluate()? {
            return Ok(false);
        }
        self.next_phase()?;
        Ok(true)
    }

    /// Enter the next phase at the current step (module docs of [`crate::train::curriculum`]), or mark
    /// the curriculum complete after the last.
    pub(super) fn next_phase(&mut self) -> Result<()> {
        let step = self.learner.step;
        let Some(c) = self.state.curriculum.as_mut() else {
            return Ok(());
        };
        let k = c.phase + 1;
        if k == self.cfg.phases().len() {
            c.complete = true;
            self.observer.on_message(&format!(
                "curriculum complete at step {step}: the last phase `{}` met its rule",
                c.name
            ));
            return Ok(());
        }
        let phase = &self.cfg.phases()[k];
        let next = self.plan.phase(k);
        let (pc, choice) = (next.config.clone(), next.env.clone());
        let n = self.cfg.ppo.num_envs;
        let mut env = choice.make_vec_env(n, pc.seed, self.cfg.threads)?;
        if phase.restart {
            env.reset_all(&mut self.obs);
            self.learner.buffer.clear();
            self.learner.policy_rng = stream(pc.seed, STREAM_POLICY);
            self.learner.shuffle_rng = stream(pc.seed, STREAM_SHUFFLE);
        } else {
            carry_episodes(self.env.as_ref(), env.as_mut(), k)?;
        }
        let noise_cut = phase
            .init_log_std
            .filter(|&v| self.learner.net.set_log_std(v as f32));
        self.eval_choice = next.eval_env.clone();
        self.learner.cfg = pc;
        self.choice = choice;
        self.env = env;
        // A train.csv row counts the episodes that ended in its own phase.
        self.state.episodes = EpisodeAccumulator::default();
        c.enter(&self.cfg, k, step);
        self.observer.on_message(&format!(
            "phase {k} `{}` starts at step {step}{}",
            phase.name,
            if phase.restart {
                format!(
                    " (restart: fresh episodes and streams of seed {})",
                    self.learner.cfg.seed
                )
            } else {
                String::new()
            }
        ));
        if let Some(v) = noise_cut {
            self.observer.on_message(&format!(
                "logσ of every action set to {v} (curriculum.phase[{k}].init_log_std)"
            ));
        }
        Ok(())
    }

    pub(super) fn save(&mut self) -> Result<()> {
        self.train_csv.flush()?;
        self.eval_csv.flush()?;
        let path = self.checkpoint_path();
        let run = serde_json::to_value(&self.state).map_err(|e| Error::Other(e.to_string()))?;
        let bytes = learner_checkpoint::encode(
            &self.learner,
            self.choice.kind_name(),
            &self.obs,
            self.env.save_state(),
            run,
        )?;
        let step = self.learner.step;
        // The snapshot first (module docs).
        if let Some(snap) = snapshot_path(&self.out, &self.cfg, step) {
            write_atomic(&snap, &bytes)?;
        }
        write_atomic(&path, &bytes)?;
        self.observer.on_checkpoint(step, &path);
        Ok(())
    }
}

/// Move every env's random stream and episode in flight from `from` into `to`, the envs of phase
/// `k` (a phase without `restart`).
pub(super) fn carry_episodes(from: &dyn VecEnvironment, to: &mut dyn VecEnvironment, k: usize) -> Result<()> {
    let refuse = |why: String| {
        Error::invalid(
            format!("curriculum.phase[{k}].restart"),
            false,
            format!(
                "the episodes in flight cannot go on in this phase's env ({why}); set restart = true to \
                 start fresh episodes"
            ),
        )
    };
    let state = from
        .save_state()
        .ok_or_else(|| refuse("the env cannot save its state".into()))?;
    to.load_state(&state).map_err(|e| refuse(e.to_string()))
}
