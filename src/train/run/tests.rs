use super::*;

fn toy(total: u64) -> TrainConfig {
    let mut c = TrainConfig::from_toml_str(
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/configs/recipes/point_mass.toml"
        )),
        Path::new("point_mass.toml"),
    )
    .unwrap();
    c.train.total_steps = total;
    c
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn read(d: &Path, f: &str) -> String {
    std::fs::read_to_string(d.join(f)).unwrap()
}

/// Same config and seed ⇒ byte-identical metrics, for 1 and 2 threads; an interrupted and
/// resumed run writes the same files as an uninterrupted one.
#[test]
fn runs_are_deterministic_and_resume_exactly() {
    let cfg = toy(640);
    let a = dir("a");
    let sa = train(
        &cfg,
        &TrainOptions {
            out_dir: a.clone(),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    assert_eq!(
        (sa.steps, sa.updates),
        (640, 9),
        "updates at steps 65, 129, …, 577"
    );
    let mut one = cfg.clone();
    one.threads = 1;
    let b = dir("b");
    train(
        &one,
        &TrainOptions {
            out_dir: b.clone(),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    for f in ["train.csv", "eval.csv"] {
        assert_eq!(read(&a, f), read(&b, f), "{f} differs between 2 and 1 threads");
    }
    assert_eq!(read(&a, "train.csv").lines().count(), 10);
    // eval.every = 1600 > 640: only the final evaluation (header + 1 row).
    assert_eq!(read(&a, "eval.csv").lines().count(), 2);

    // Stop after 300 steps (mid-rollout), then resume to 640.
    let c = dir("c");
    let mut part = cfg.clone();
    part.train.total_steps = 300;
    let s1 = train(
        &part,
        &TrainOptions {
            out_dir: c.clone(),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    assert_eq!(s1.steps, 300);
    // total_steps may change on resume; nothing else.
    let s2 = train(
        &cfg,
        &TrainOptions {
            out_dir: c.clone(),
            resume: true,
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    assert_eq!(s2.steps, 640);
    assert_eq!(read(&a, "train.csv"), read(&c, "train.csv"));
    // The uninterrupted run evaluated only at the end; the interrupted one also at 300.
    let ea: Vec<String> = read(&a, "eval.csv").lines().map(String::from).collect();
    let ec: Vec<String> = read(&c, "eval.csv").lines().map(String::from).collect();
    assert_eq!(ea.last(), ec.last());
    assert!(a.join("eval.csv").exists() && !a.join("checkpoints/step_640.safetensors").exists());
    let wa = Checkpoint::read(&a.join("checkpoint.safetensors")).unwrap();
    let wc = Checkpoint::read(&c.join("checkpoint.safetensors")).unwrap();
    assert_eq!(wa.policy().unwrap().net.params, wc.policy().unwrap().net.params);
}

/// An evaluation without successes has NaN metrics; the run state still goes through JSON
/// (the checkpoint's metadata) and back, and so do the episode statistics next to it.
#[test]
fn run_state_with_nan_metrics_round_trips() {
    let st = RunState {
        episodes: EpisodeAccumulator {
            count: 3,
            return_sum: -1.25,
            length_sum: 40.0,
            successes: 0,
        },
        last_eval_step: Some(80),
        last_eval: Some([4.0, 0.0, f64::NAN, f64::NAN, f64::NAN, -17.5, 12.25].map(Num)),
        eval_pending: false,
        curriculum: None,
    };
    let text = serde_json::to_string(&serde_json::to_value(&st).unwrap()).unwrap();
    let back: RunState = serde_json::from_value(serde_json::from_str(&text).unwrap()).unwrap();
    assert_eq!((back.episodes, back.last_eval_step), (st.episodes, Some(80)));
    let (a, b) = (
        back.last_eval.unwrap().map(|n| n.0),
        st.last_eval.unwrap().map(|n| n.0),
    );
    for (x, y) in a.iter().zip(&b) {
        assert!(x == y || (x.is_nan() && y.is_nan()), "{a:?} vs {b:?}");
    }
    // Checkpoints written before NaN was stored as "NaN" hold `null` there (serde_json's NaN).
    let mut old = serde_json::to_value(&st).unwrap();
    old["last_eval"][2] = serde_json::Value::Null;
    let back: RunState = serde_json::from_value(old).unwrap();
    assert!(back.last_eval.unwrap()[2].0.is_nan());
    let none: RunState = serde_json::from_str(&serde_json::to_string(&RunState::default()).unwrap()).unwrap();
    assert!(none.last_eval.is_none());
}

#[test]
fn stop_flag_leaves_a_resumable_checkpoint_and_bad_resumes_are_refused() {
    let cfg = toy(640);
    let d = dir("stop");
    let stop = Arc::new(AtomicBool::new(true));
    let s = train(
        &cfg,
        &TrainOptions {
            out_dir: d.clone(),
            stop: Some(stop),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    assert!(s.stopped && s.steps == 0 && d.join("checkpoint.safetensors").exists());
    // A fresh run into the same directory is refused.
    let e = train(
        &cfg,
        &TrainOptions {
            out_dir: d.clone(),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap_err();
    assert!(e.to_string().contains("--resume"), "{e}");
    // Resuming with another learning rate is refused, naming the field.
    let mut other = cfg.clone();
    other.ppo.lr = 1e-2;
    let e = train(
        &other,
        &TrainOptions {
            out_dir: d.clone(),
            resume: true,
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("ppo.lr"), "{e}");
    // Warm start into fewer hidden layers is refused, naming the key and both widths.
    let mut warm = cfg.clone();
    warm.policy.hidden = vec![8];
    warm.train.init_from = Some(d.join("checkpoint.safetensors"));
    let e = train(
        &warm,
        &TrainOptions {
            out_dir: dir("warm"),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("policy.hidden") && e.contains("[8]") && e.contains("[32, 32]"),
        "{e}"
    );
}

/// Curriculum warm start: weights and ADAM moments come from the checkpoint, the step count
/// restarts at 0 (docs/training.md, curriculum).
#[test]
fn init_from_copies_weights_and_adam_and_restarts_the_step_count() {
    let cfg = toy(200);
    let d = dir("slow");
    train(
        &cfg,
        &TrainOptions {
            out_dir: d.clone(),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    let ck = Checkpoint::read(&d.join("checkpoint.safetensors")).unwrap();
    let mut fast = cfg.clone();
    fast.train.init_from = Some(d.join("checkpoint.safetensors"));
    let mut l = Learner::new(&fast, 2, 1).unwrap();
    init_from(
        &fast,
        &EnvChoice::parse(&fast.env).unwrap(),
        &mut l,
        "point_mass",
        &mut Silent,
    )
    .unwrap();
    let mut expect = Learner::new(&cfg, 2, 1).unwrap();
    ck.restore(&mut expect).unwrap();
    assert_eq!(l.net.params, expect.net.params);
    assert_eq!(
        (l.adam.m.clone(), l.adam.v.clone(), l.adam.steps),
        (expect.adam.m, expect.adam.v, 3 * 4 * 4)
    );
    assert_eq!((l.step, l.updates, l.buffer.len), (0, 0, 0));
    fast.train.init_load = InitLoad::Weights;
    let mut w = Learner::new(&fast, 2, 1).unwrap();
    init_from(
        &fast,
        &EnvChoice::parse(&fast.env).unwrap(),
        &mut w,
        "point_mass",
        &mut Silent,
    )
    .unwrap();
    assert_eq!((w.adam.steps, w.net.params == expect.net.params), (0, true));
    // Same tensor shapes but another activation: refused before any weight is copied.
    let mut relu = fast.clone();
    relu.policy.activation = match cfg.policy.activation {
        crate::policy::Activation::Relu => crate::policy::Activation::Tanh,
        _ => crate::policy::Activation::Relu,
    };
    let mut r = Learner::new(&relu, 2, 1).unwrap();
    let before = r.net.params.clone();
    let e = init_from(
        &relu,
        &EnvChoice::parse(&relu.env).unwrap(),
        &mut r,
        "point_mass",
        &mut Silent,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("policy.activation"), "{e}");
    assert_eq!(r.net.params, before);
}

/// A warm start into wider layers says so and trains the new units: after a few updates the
/// outputs read them (the new columns of `actor.mu.weight` are no longer 0).
#[test]
fn a_widened_warm_start_trains_the_new_units() {
    let cfg = toy(200);
    let d = dir("narrow");
    train(&cfg, &fresh_opts(&d), &mut Silent).unwrap();
    let mut wide = cfg.clone();
    wide.policy.hidden = vec![40, 36];
    wide.train.init_from = Some(d.join("checkpoint.safetensors"));
    let d2 = dir("wide");
    let mut log = Script::default();
    train(&wide, &fresh_opts(&d2), &mut log).unwrap();
    assert!(
        log.messages
            .iter()
            .any(|m| m.contains("wider hidden layers [32, 32] → [40, 36]")),
        "{:?}",
        log.messages
    );
    let net = Checkpoint::read(&d2.join("checkpoint.safetensors"))
        .unwrap()
        .policy()
        .unwrap()
        .net;
    let mu = net
        .tensors()
        .iter()
        .find(|t| t.name == "actor.mu.weight")
        .unwrap();
    assert_eq!(mu.shape, [1, 36]);
    assert!(net.params[mu.offset + 32..mu.offset + 36]
        .iter()
        .all(|&w| w != 0.0));
}

fn resume_opts(d: &Path) -> TrainOptions {
    TrainOptions {
        out_dir: d.to_path_buf(),
        resume: true,
        ..Default::default()
    }
}

fn fresh_opts(d: &Path) -> TrainOptions {
    TrainOptions {
        out_dir: d.to_path_buf(),
        ..Default::default()
    }
}

/// Records messages; sets `stop` when the update at `stop_at` is reported (that is, just
/// before the evaluation of the same step starts).
#[derive(Default)]
struct Script {
    messages: Vec<String>,
    stop_at: Option<(u64, Arc<AtomicBool>)>,
}

impl TrainObserver for Script {
    fn on_update(&mut self, step: u64, _: &UpdateStats, _: &EpisodeAccumulator) {
        if let Some((at, stop)) = &self.stop_at {
            if *at == step {
                stop.store(true, Ordering::SeqCst);
            }
        }
    }

    fn on_message(&mut self, msg: &str) {
        self.messages.push(msg.to_string());
    }
}

#[test]
fn the_run_directory_lock_is_exclusive_and_names_the_holder() {
    let d = dir("lock");
    std::fs::create_dir_all(&d).unwrap();
    let (held, warning) = lock_run_dir(&d).unwrap();
    assert_eq!(warning, None);
    assert_eq!(read(&d, ".lock"), format!("{}\n", std::process::id()));
    // A second lock (here from the same process: flock locks belong to the open file) fails,
    // after the retries for a holder under our own PID (49 sleeps of 20 ms), naming this process.
    let t = std::time::Instant::now();
    let e = lock_run_dir(&d).unwrap_err().to_string();
    assert!(t.elapsed() >= Duration::from_millis(980), "{:?}", t.elapsed());
    assert!(
        e.contains(&format!(
            "another run in this process (PID {})",
            std::process::id()
        )) && e.contains("--out"),
        "{e}"
    );
    let e = train(&toy(10), &fresh_opts(&d), &mut Silent)
        .unwrap_err()
        .to_string();
    assert!(e.contains("in use by another"), "{e}");
    drop(held);
    train(&toy(10), &fresh_opts(&d), &mut Silent).unwrap();
}

/// Snapshots go first, a missing one is written on resume, and stale temporaries of our own
/// names are removed (others are left alone).
#[test]
fn snapshots_survive_and_stale_temporaries_are_removed() {
    let mut cfg = toy(320);
    cfg.train.checkpoint_every = 160;
    let d = dir("snap");
    // The latest checkpoint cannot be written (a directory in the way of its temporary):
    // the snapshot of the same step is already on disk.
    std::fs::create_dir_all(d.join("checkpoint.safetensors.tmp")).unwrap();
    let e = train(&cfg, &fresh_opts(&d), &mut Silent).unwrap_err().to_string();
    assert!(e.contains("checkpoint.safetensors.tmp"), "{e}");
    assert!(d.join("checkpoints/step_160.safetensors").exists());
    assert!(!d.join("checkpoint.safetensors").exists());
    std::fs::remove_dir(d.join("checkpoint.safetensors.tmp")).unwrap();

    train(&cfg, &fresh_opts(&d), &mut Silent).unwrap();
    let latest = std::fs::read(d.join("checkpoint.safetensors")).unwrap();
    assert_eq!(
        std::fs::read(d.join("checkpoints/step_320.safetensors")).unwrap(),
        latest
    );
    // As if killed between the two writes of an older build, and with temporaries left over.
    std::fs::remove_file(d.join("checkpoints/step_320.safetensors")).unwrap();
    let ours = [
        "checkpoint.safetensors.tmp",
        "train.csv.tmp",
        "config.toml.tmp",
        "checkpoints/step_480.safetensors.tmp",
        "plots/return.svg.tmp",
    ];
    let theirs = [
        "notes.tmp",
        "checkpoints/mine.tmp",
        "checkpoints/step_x.safetensors.tmp",
    ];
    for f in ours.iter().chain(&theirs) {
        std::fs::create_dir_all(d.join(f).parent().unwrap()).unwrap();
        std::fs::write(d.join(f), "partial").unwrap();
    }
    let mut script = Script::default();
    let mut more = cfg.clone();
    more.train.total_steps = 400;
    train(&more, &resume_opts(&d), &mut script).unwrap();
    assert_eq!(
        std::fs::read(d.join("checkpoints/step_320.safetensors")).unwrap(),
        latest
    );
    assert!(ours.iter().all(|f| !d.join(f).exists()));
    assert!(theirs.iter().all(|f| d.join(f).exists()));
    assert!(
        script
            .messages
            .iter()
            .any(|m| m.contains("removed 5 temporary file(s)"))
            && script.messages.iter().any(|m| m.contains("missing snapshot")),
        "{:?}",
        script.messages
    );
}

#[test]
fn an_unrestorable_environment_state_is_an_error_unless_accepted() {
    let cfg = toy(100);
    let d = dir("envstate");
    train(&cfg, &fresh_opts(&d), &mut Silent).unwrap();
    // Rewrite the checkpoint with a garbled environment state.
    let p = d.join("checkpoint.safetensors");
    let ck = Checkpoint::read(&p).unwrap();
    let mut l = Learner::new(&cfg, 2, 1).unwrap();
    let obs = ck.restore(&mut l).unwrap();
    let garbled = Some(serde_json::json!({"format": "something else"}));
    learner_checkpoint::save(&p, &l, "point_mass", &obs, garbled, ck.meta.run.clone()).unwrap();
    let more = toy(200);
    let e = train(&more, &resume_opts(&d), &mut Silent)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("checkpoint.safetensors") && e.contains("--accept-fresh-episodes"),
        "{e}"
    );
    let mut script = Script::default();
    let opts = TrainOptions {
        accept_fresh_episodes: true,
        ..resume_opts(&d)
    };
    assert_eq!(train(&more, &opts, &mut script).unwrap().steps, 200);
    assert!(
        script.messages.iter().any(|m| m.contains("fresh episodes")),
        "{:?}",
        script.messages
    );
}

/// A stop request ends even the largest evaluation (10⁷ episodes) after one vector step: the
/// loop asks the env, not the episode count, when to end (it used to fly 10⁷/N cheap but
/// policy-driven steps, 10–13 s under load).
#[test]
fn a_stop_request_ends_a_ten_million_episode_evaluation_after_one_step() {
    use crate::env::vec::point_mass::{PointMassConfig, PointMassVec};
    use crate::eval::protocol::{run_actor_episodes, MAX_EPISODES};
    let mut inner = PointMassVec::new(&PointMassConfig::default(), 4, 1);
    let stop = AtomicBool::new(true);
    let mut env = StopOnRequest {
        env: &mut inner,
        stop: Some(&stop),
        abandoned: false,
    };
    let mut calls = 0;
    let eps = run_actor_episodes(&mut env, MAX_EPISODES, |_, _, _| {
        calls += 1;
        Ok(())
    })
    .unwrap();
    assert!(env.abandoned);
    assert_eq!((calls, eps.len()), (1, 4));
}

/// A stop request during an evaluation abandons it (no row, the checkpoint owes it); the
/// resumed run evaluates first and writes what an uninterrupted run writes.
#[test]
fn a_stop_during_an_evaluation_abandons_it_and_resume_redoes_it_exactly() {
    let mut cfg = toy(200);
    cfg.eval.every = 65; // the first update is at step 65 too, so the stop comes just before it
    let a = dir("eval-a");
    train(&cfg, &fresh_opts(&a), &mut Silent).unwrap();
    assert_eq!(
        read(&a, "eval.csv").lines().count(),
        1 + 4,
        "evaluations at 65, 130, 195, 200"
    );

    let b = dir("eval-b");
    let stop = Arc::new(AtomicBool::new(false));
    let mut script = Script {
        stop_at: Some((65, Arc::clone(&stop))),
        ..Default::default()
    };
    let opts = TrainOptions {
        stop: Some(stop),
        ..fresh_opts(&b)
    };
    let s = train(&cfg, &opts, &mut script).unwrap();
    assert!(s.stopped && s.steps == 65 && s.last_eval.is_none());
    assert_eq!(
        read(&b, "eval.csv").lines().count(),
        1,
        "no row for the abandoned evaluation"
    );
    assert!(
        script
            .messages
            .iter()
            .any(|m| m.contains("evaluation at step 65 is abandoned")),
        "{:?}",
        script.messages
    );
    let ck = Checkpoint::read(&b.join("checkpoint.safetensors")).unwrap();
    assert_eq!(ck.meta.run["eval_pending"], true);
    train(&cfg, &resume_opts(&b), &mut Silent).unwrap();
    for f in ["train.csv", "eval.csv"] {
        assert_eq!(read(&a, f), read(&b, f), "{f}");
    }
    let wa = Checkpoint::read(&a.join("checkpoint.safetensors")).unwrap();
    let wb = Checkpoint::read(&b.join("checkpoint.safetensors")).unwrap();
    assert_eq!(wa.policy().unwrap().net.params, wb.policy().unwrap().net.params);
    assert_eq!(wb.meta.run["eval_pending"], false);
}

/// Killed while the latest checkpoint was first written (so it is missing), or with it damaged:
/// `resume` continues from the newest complete snapshot, says so, and writes what an
/// uninterrupted run writes.
#[test]
fn a_resume_without_a_usable_latest_checkpoint_continues_from_the_newest_snapshot() {
    let mut cfg = toy(640);
    cfg.train.checkpoint_every = 160;
    let a = dir("snapfallback-a");
    train(&cfg, &fresh_opts(&a), &mut Silent).unwrap();
    for (name, spoil) in [
        (
            "missing",
            (|p: &Path| std::fs::remove_file(p).unwrap()) as fn(&Path),
        ),
        ("truncated", |p: &Path| {
            let bytes = std::fs::read(p).unwrap();
            std::fs::write(p, &bytes[..bytes.len() / 2]).unwrap();
        }),
    ] {
        let b = dir(&format!("snapfallback-{name}"));
        let mut first = cfg.clone();
        first.train.total_steps = 480;
        train(&first, &fresh_opts(&b), &mut Silent).unwrap();
        spoil(&b.join("checkpoint.safetensors"));
        let mut script = Script::default();
        train(&cfg, &resume_opts(&b), &mut script).unwrap();
        assert!(
            script
                .messages
                .iter()
                .any(|m| m.contains("resuming from the newest complete snapshot") && m.contains("step_480")),
            "{name}: {:?}",
            script.messages
        );
        assert_eq!(read(&a, "train.csv"), read(&b, "train.csv"), "{name}");
        // The shorter first run also evaluated at its end (480); the final evaluations agree.
        assert_eq!(
            read(&a, "eval.csv").lines().last(),
            read(&b, "eval.csv").lines().last(),
            "{name}"
        );
    }
    // With neither a checkpoint nor a snapshot there is nothing to resume.
    let c = dir("snapfallback-none");
    std::fs::create_dir_all(&c).unwrap();
    let e = train(&cfg, &resume_opts(&c), &mut Silent).unwrap_err();
    assert!(
        matches!(e, Error::RunDirectory(_)) && e.to_string().contains("nothing to resume"),
        "{e}"
    );
}

/// Records the steps at which checkpoints are written.
#[derive(Default)]
struct Checkpoints(Vec<u64>);

impl TrainObserver for Checkpoints {
    fn on_checkpoint(&mut self, step: u64, _: &Path) {
        self.0.push(step);
    }
}

/// A run whose first checkpoint would come late writes one at its first evaluation, so that a
/// run killed in its first minutes can be resumed; later evaluations do not add any.
#[test]
fn the_first_evaluation_writes_a_checkpoint_when_there_is_none_yet() {
    let mut cfg = toy(400);
    cfg.train.checkpoint_every = 1_000;
    cfg.eval.every = 100;
    let d = dir("first-eval-checkpoint");
    let mut seen = Checkpoints::default();
    train(&cfg, &fresh_opts(&d), &mut seen).unwrap();
    assert_eq!(seen.0, [100, 400]);
}

/// Bookkeeping edited into a checkpoint is refused on resume, naming the checkpoint, instead of
/// being replaced by zeros.
#[test]
fn forged_run_bookkeeping_is_refused_on_resume() {
    let cfg = toy(320);
    let d = dir("forged-bookkeeping");
    train(&cfg, &fresh_opts(&d), &mut Silent).unwrap();
    let path = d.join("checkpoint.safetensors");
    let ck = Checkpoint::read(&path).unwrap();
    let mut learner = Learner::new(&cfg, 2, 1).unwrap();
    let obs = ck.restore(&mut learner).unwrap();
    for (run, expect) in [
        (serde_json::json!({"episodes": "many"}), "does not parse"),
        (
            serde_json::json!({"episodes": {"count": 1, "return_sum": 0.0, "length_sum": 1.0, "successes": 2},
                               "last_eval_step": null, "last_eval": null}),
            "impossible episode statistics",
        ),
        (
            serde_json::json!({"episodes": {"count": 0, "return_sum": 0.0, "length_sum": 0.0, "successes": 0},
                               "last_eval_step": 100_000, "last_eval": null}),
            "after the checkpoint's step 320",
        ),
    ] {
        learner_checkpoint::save(
            &path,
            &learner,
            "point_mass",
            &obs,
            ck.meta.env_state.clone(),
            run,
        )
        .unwrap();
        let e = train(&toy(400), &resume_opts(&d), &mut Silent).unwrap_err();
        assert!(
            matches!(e, Error::Checkpoint { .. }) && e.to_string().contains(expect),
            "{e}\nexpected: {expect}"
        );
    }
}
