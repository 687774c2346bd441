//! A curriculum in one run (`[[curriculum.phase]]`, docs/training.md): the phase boundary equals
//! running the configs one after the other, advance by steps and by success, exact resume inside
//! a later phase, the phase in the CSV files, plots and checkpoint; the shipped curriculum and
//! generalisation configs.

use flyonic::checkpoint::Checkpoint;
use flyonic::config::{InitLoad, TrainConfig};
use flyonic::env::choice::EnvChoice;
use flyonic::env::config::WaypointSource;
use flyonic::env::{EnvKind, Phase};
use flyonic::plot::curves::PlotCurves;
use flyonic::train::{train, Silent, TrainObserver, TrainOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-curriculum-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn opts(d: &Path) -> TrainOptions {
    TrainOptions {
        out_dir: d.to_path_buf(),
        ..Default::default()
    }
}

fn read(d: &Path, f: &str) -> String {
    std::fs::read_to_string(d.join(f)).unwrap()
}

/// The data rows of a CSV file, split into cells.
fn rows(d: &Path, f: &str) -> Vec<Vec<String>> {
    read(d, f)
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

fn parse(text: &str) -> TrainConfig {
    TrainConfig::from_toml_str(text, Path::new("test.toml")).unwrap()
}

/// The toy point mass with observation statistics on (so that their carry-over is tested too),
/// 8 envs × 64-step rollouts, an evaluation every 100 vector steps.
const TOY: &str = r#"
seed = 7
threads = 2
[env]
env = "point_mass"
[policy]
hidden = [16, 16]
obs_norm = true
[ppo]
lr = 3e-3
num_envs = 8
rollout_steps = 64
[train]
total_steps = 300
checkpoint_every = 300
[eval]
every = 100
episodes = 16
"#;

/// Phase `a` (300 steps of the toy as it is); phase `b` (restart with seed 9, other env settings,
/// learning rate, γ and λ, 200 steps); phase `c` (carries on from `b` with other settings, to the end).
fn curriculum(total: u64) -> TrainConfig {
    let mut c = parse(&format!(
        "{TOY}
[[curriculum.phase]]
name = \"a\"
steps = 300
[[curriculum.phase]]
name = \"b\"
env = {{ tolerance = 0.2, max_steps = 30 }}
ppo = {{ lr = 1e-3, gamma = 0.95, gae_lambda = 0.9 }}
restart = true
seed = 9
steps = 200
[[curriculum.phase]]
name = \"c\"
env = {{ max_steps = 20 }}
ppo = {{ entropy_weight = 0.0 }}
"
    ));
    c.train.total_steps = total;
    c.train.checkpoint_every = 100;
    c
}

/// The standalone config of phase `b`: the toy with `b`'s settings and seed, 200 steps, started
/// from the checkpoint of the standalone phase `a` (weights, ADAM moments, observation statistics).
fn standalone_b(init: &Path) -> TrainConfig {
    let mut b = parse(TOY);
    b.env.insert("tolerance".into(), toml::Value::Float(0.2));
    b.env.insert("max_steps".into(), toml::Value::Integer(30));
    b.ppo.lr = 1e-3;
    b.ppo.gamma = 0.95;
    b.ppo.gae_lambda = 0.9;
    b.seed = 9;
    b.train.total_steps = 200;
    b.train.init_from = Some(init.to_path_buf());
    b.train.init_load = InitLoad::WeightsAndOptimizer;
    b
}

/// Cells with the step-like counters shifted (`step`, `transitions`, and `update` for train.csv)
/// and the phase columns appended: what the curriculum writes for a row of a standalone run.
fn shifted(
    row: &[String],
    step: u64,
    transitions: u64,
    update: Option<u64>,
    phase: (&str, &str),
) -> Vec<String> {
    let mut r = row.to_vec();
    r[0] = (r[0].parse::<u64>().unwrap() + step).to_string();
    r[1] = (r[1].parse::<u64>().unwrap() + transitions).to_string();
    if let Some(u) = update {
        r[2] = (r[2].parse::<u64>().unwrap() + u).to_string();
    }
    r.extend([phase.0.to_string(), phase.1.to_string()]);
    r
}

/// Stops the run after the update at `at` (the checkpoint is then written at that step).
struct StopAt(u64, Arc<AtomicBool>, Vec<String>);

impl TrainObserver for StopAt {
    fn on_update(
        &mut self,
        step: u64,
        _: &flyonic::train::ppo::UpdateStats,
        _: &flyonic::train::metrics::EpisodeAccumulator,
    ) {
        if step == self.0 {
            self.1.store(true, Ordering::SeqCst);
        }
    }

    fn on_message(&mut self, msg: &str) {
        self.2.push(msg.to_string());
    }
}

/// Which configuration equals which: the curriculum's rows up to step 300 are those of the toy
/// config run alone for 300 steps (`A`, seed 7); its rows in (300, 500] are those of `B`: the toy
/// with phase b's env settings, `ppo.lr = 1e-3`, `gamma = 0.95`, `gae_lambda = 0.9` and `seed = 9`, 200 steps, `train.init_from = A's
/// checkpoint` with `init_load = "weights_and_optimizer"`, with step and transitions shifted by
/// 300 steps and update by A's 4 updates. For that the phase has `restart = true` (new env
/// streams, action and shuffle streams of seed 9, the partial rollout dropped, the update cycle
/// and the evaluation schedule counted from the phase start), while weights, ADAM's moments and
/// step count, and the observation statistics carry on, as `init_from` loads them. Then phase c
/// carries on and a run stopped inside it resumes exactly.
#[test]
fn a_curriculum_equals_its_configs_run_one_after_the_other_and_resumes_exactly_in_a_later_phase() {
    let a = dir("A");
    let sa = train(&parse(TOY), &opts(&a), &mut PlotCurves(&mut Silent)).unwrap();
    assert_eq!(
        (sa.steps, sa.updates),
        (300, 4),
        "updates at steps 65, 129, 193, 257"
    );
    let b = dir("B");
    train(
        &standalone_b(&a.join("checkpoint.safetensors")),
        &opts(&b),
        &mut Silent,
    )
    .unwrap();

    let c = dir("C");
    let mut messages = StopAt(u64::MAX, Arc::new(AtomicBool::new(false)), Vec::new());
    let sc = train(&curriculum(800), &opts(&c), &mut PlotCurves(&mut messages)).unwrap();
    assert_eq!(sc.steps, 800);
    for m in [
        "phase 1 `b` starts at step 300 (restart: fresh episodes and streams of seed 9)",
        "phase 2 `c` starts at step 500",
    ] {
        assert!(messages.2.iter().any(|x| x == m), "{m}: {:?}", messages.2);
    }
    let (ct, ce) = (rows(&c, "train.csv"), rows(&c, "eval.csv"));
    let header = read(&c, "train.csv").lines().next().unwrap().to_string();
    assert!(header.ends_with(",advantage_mean,phase,phase_name"), "{header}");
    assert!(read(&a, "train.csv")
        .lines()
        .next()
        .unwrap()
        .ends_with(",advantage_mean"));
    let step = |r: &Vec<String>| r[0].parse::<u64>().unwrap();

    // Phase a: A's rows exactly.
    let expect_a: Vec<Vec<String>> = rows(&a, "train.csv")
        .iter()
        .map(|r| shifted(r, 0, 0, Some(0), ("0", "a")))
        .collect();
    let got_a: Vec<Vec<String>> = ct.iter().filter(|r| step(r) <= 300).cloned().collect();
    assert_eq!(got_a, expect_a);
    let expect_ae: Vec<Vec<String>> = rows(&a, "eval.csv")
        .iter()
        .map(|r| shifted(r, 0, 0, None, ("0", "a")))
        .collect();
    assert_eq!(
        ce.iter().filter(|r| step(r) <= 300).cloned().collect::<Vec<_>>(),
        expect_ae
    );
    // Phase b: B's rows, shifted (updates at 300 + 65, 300 + 129, 300 + 193; evaluations at 300 +
    // 100, 200, the last one also closing the phase).
    let expect_b: Vec<Vec<String>> = rows(&b, "train.csv")
        .iter()
        .map(|r| shifted(r, 300, 2400, Some(4), ("1", "b")))
        .collect();
    assert_eq!(expect_b.len(), 3);
    let got_b: Vec<Vec<String>> = ct
        .iter()
        .filter(|r| (301..=500).contains(&step(r)))
        .cloned()
        .collect();
    assert_eq!(got_b, expect_b);
    let expect_be: Vec<Vec<String>> = rows(&b, "eval.csv")
        .iter()
        .map(|r| shifted(r, 300, 2400, None, ("1", "b")))
        .collect();
    assert_eq!(expect_be.len(), 2);
    assert_eq!(
        ce.iter()
            .filter(|r| (301..=500).contains(&step(r)))
            .cloned()
            .collect::<Vec<_>>(),
        expect_be
    );
    assert!(ct.iter().filter(|r| step(r) > 500).all(|r| r[18..] == ["2", "c"]));
    // The checkpoint at the end of phase b holds B's final weights; the last one is in phase c.
    let cb = Checkpoint::read(&c.join("checkpoints/step_500.safetensors")).unwrap();
    let bb = Checkpoint::read(&b.join("checkpoint.safetensors")).unwrap();
    assert_eq!(cb.policy().unwrap().net.params, bb.policy().unwrap().net.params);
    let last = Checkpoint::read(&c.join("checkpoint.safetensors")).unwrap();
    let cur = &last.meta.run["curriculum"];
    assert_eq!(
        (cur["phase"].as_u64(), cur["name"].as_str()),
        (Some(2), Some("c"))
    );
    assert_eq!(cur["starts"], serde_json::json!([0, 300, 500]));
    // The checkpoint's config is phase c's, so that `flyonic eval` flies phase c's env.
    assert_eq!(last.config.ppo.entropy_weight, 0.0);
    assert_eq!(
        last.config.env.get("max_steps").and_then(|v| v.as_integer()),
        Some(20)
    );
    // The plots mark the starts of phases b and c; a run without a curriculum has no marks.
    let svg = read(&c, "plots/success_rate.svg");
    assert_eq!(svg.matches(r#"<line class="marker""#).count(), 2, "{svg}");
    assert!(svg.contains(">b</text>") && svg.contains(">c</text>"));
    assert!(!read(&a, "plots/success_rate.svg").contains("marker"));

    // Stopped inside phase c (at its update at step 300 + 6·64 + 1 = 685, mid-rollout of the
    // carried-on envs) and resumed: byte-identical files.
    let d = dir("D");
    let stop = Arc::new(AtomicBool::new(false));
    let mut at = StopAt(685, Arc::clone(&stop), Vec::new());
    let s = train(
        &curriculum(800),
        &TrainOptions {
            stop: Some(stop),
            ..opts(&d)
        },
        &mut at,
    )
    .unwrap();
    assert!(s.stopped && s.steps == 685);
    let r = train(
        &curriculum(800),
        &TrainOptions {
            resume: true,
            ..opts(&d)
        },
        &mut Silent,
    )
    .unwrap();
    assert_eq!(r.steps, 800);
    for f in ["train.csv", "eval.csv"] {
        assert_eq!(read(&c, f), read(&d, f), "{f}");
    }
    let ld = Checkpoint::read(&d.join("checkpoint.safetensors")).unwrap();
    assert_eq!(ld.policy().unwrap().net.params, last.policy().unwrap().net.params);
    // Resuming with another curriculum is refused, naming it.
    let mut other = curriculum(900);
    other.curriculum.as_mut().unwrap().phase[2].ppo = None;
    let e = train(
        &other,
        &TrainOptions {
            resume: true,
            ..opts(&d)
        },
        &mut Silent,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("curriculum") && e.contains("ppo.entropy_weight"),
        "{e}"
    );
}

/// Advance by success: phase `learn` ends after the first two evaluations in a row with success ≥
/// 0.3; phase `blocked` (max_steps = 1: the first step moves at most dt = 0.1 towards a target ≥
/// 2·tolerance = 0.2 away, so no episode can succeed) ends by its max_steps; the last phase's
/// rule ends the run before train.total_steps.
/// A phase's `init_log_std` is the noise cut of a warm start: the toy with a free logσ, phase b
/// cut to logσ = −1.5, writes in phase b the rows of the standalone B started from A's checkpoint
/// with `train.init_log_std = -1.5`; and the key is refused on the first phase and without a free
/// logσ.
#[test]
fn a_phase_noise_cut_equals_a_warm_start_with_init_log_std() {
    let toy = TOY.replace(
        "obs_norm = true",
        "obs_norm = true\nlog_std = \"state_independent\"",
    );
    let a = dir("cut-A");
    train(&parse(&toy), &opts(&a), &mut Silent).unwrap();
    let b = dir("cut-B");
    let mut sb = parse(&toy);
    sb.seed = 9;
    sb.train.total_steps = 200;
    sb.train.init_from = Some(a.join("checkpoint.safetensors"));
    sb.train.init_load = InitLoad::WeightsAndOptimizer;
    sb.train.init_log_std = Some(-1.5);
    train(&sb, &opts(&b), &mut Silent).unwrap();
    let two = |extra: &str| {
        format!(
            "{toy}
[[curriculum.phase]]
name = \"a\"
steps = 300
[[curriculum.phase]]
name = \"b\"
restart = true
seed = 9
{extra}
"
        )
    };
    let c = dir("cut-C");
    let mut cc = parse(&two("init_log_std = -1.5"));
    cc.train.total_steps = 500;
    let mut messages = StopAt(u64::MAX, Arc::new(AtomicBool::new(false)), Vec::new());
    train(&cc, &opts(&c), &mut messages).unwrap();
    let m = "logσ of every action set to -1.5 (curriculum.phase[1].init_log_std)";
    assert!(messages.2.iter().any(|x| x == m), "{:?}", messages.2);
    let expect: Vec<Vec<String>> = rows(&b, "eval.csv")
        .iter()
        .map(|r| shifted(r, 300, 2400, None, ("1", "b")))
        .collect();
    let step = |r: &Vec<String>| r[0].parse::<u64>().unwrap();
    let got: Vec<Vec<String>> = rows(&c, "eval.csv")
        .into_iter()
        .filter(|r| step(r) > 300)
        .collect();
    assert_eq!((got.len(), &got), (2, &expect));
    // Without the cut phase b flies otherwise: the key is what made the rows equal.
    let d = dir("cut-D");
    let mut plain = parse(&two(""));
    plain.train.total_steps = 500;
    train(&plain, &opts(&d), &mut Silent).unwrap();
    let other: Vec<Vec<String>> = rows(&d, "eval.csv")
        .into_iter()
        .filter(|r| step(r) > 300)
        .collect();
    assert_ne!(other, expect);

    let refused = |text: &str| {
        TrainConfig::from_toml_str(text, Path::new("t.toml"))
            .unwrap_err()
            .to_string()
    };
    let first = toy.clone() + "[[curriculum.phase]]\nname = \"a\"\ninit_log_std = -3.0\n";
    assert!(
        refused(&first).contains("curriculum.phase[0].init_log_std"),
        "{}",
        refused(&first)
    );
    let dependent = two("init_log_std = -3.0").replace("log_std = \"state_independent\"\n", "");
    let e = refused(&dependent);
    assert!(
        e.contains("curriculum.phase[1].init_log_std") && e.contains("state_independent"),
        "{e}"
    );
    let e = refused(&two("init_log_std = 3.0"));
    assert!(e.contains("must be in [-20, 2]"), "{e}");
}

/// `ppo.lr_schedule = "linear_per_phase"`: each phase anneals its own rate (3e-3, 1e-3, 3e-3), η_k·(1 − (t − t₀)/(t₁ −
/// t₀)) at the update after vector step t, over the phases' windows [0, 300), [300, 500), [500,
/// 800); and a phase that advances on its success rate is refused before the last.
#[test]
fn a_per_phase_schedule_anneals_each_phase_over_its_own_steps() {
    let mut cfg = curriculum(800);
    cfg.ppo.lr_schedule = flyonic::config::LrSchedule::LinearPerPhase;
    assert_eq!(
        [0, 299, 300, 499, 500, 799, 900].map(|t| cfg.phase_window(t)),
        [
            (0, 300),
            (0, 300),
            (300, 500),
            (300, 500),
            (500, 800),
            (500, 800),
            (500, 800)
        ]
    );
    let d = dir("per-phase");
    train(&cfg, &opts(&d), &mut Silent).unwrap();
    let header: Vec<String> = read(&d, "train.csv")
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (lr, step) = (col("lr"), col("step"));
    let mut seen = 0;
    for r in rows(&d, "train.csv") {
        let t: u64 = r[step].parse().unwrap();
        let (eta, t0, t1) = match t {
            0..=300 => (3e-3, 0.0, 300.0),
            301..=500 => (1e-3, 300.0, 500.0),
            _ => (3e-3, 500.0, 800.0),
        };
        // The update runs at the row's step, after t − 1 steps of the learner's count.
        let expect = eta * (1.0 - ((t - 1) as f64 - t0) / (t1 - t0));
        let got: f64 = r[lr].parse().unwrap();
        assert!(
            (got - expect).abs() < 1e-12 * eta,
            "step {t}: lr {got}, expected {expect}"
        );
        seen += 1;
    }
    assert!(seen >= 8, "{seen} updates");
    // A phase's lr_steps stretches its window.
    let mut stretched = cfg.clone();
    stretched.curriculum.as_mut().unwrap().phase[0].ppo = Some(flyonic::config::curriculum::PhasePpo {
        lr_steps: Some(1000),
        ..Default::default()
    });
    stretched.validate().unwrap();
    assert_eq!(
        [10, 300].map(|t| stretched.phase_window(t)),
        [(0, 1000), (300, 500)]
    );
    let mut bad = cfg.clone();
    bad.curriculum.as_mut().unwrap().phase[1].steps = None;
    bad.curriculum.as_mut().unwrap().phase[1].success = Some(0.5);
    bad.eval.validation_seed = Some(8);
    let e = bad.validate().unwrap_err().to_string();
    assert!(
        e.contains("curriculum.phase[1]") && e.contains("linear_per_phase"),
        "{e}"
    );
}

#[test]
fn phases_advance_on_success_in_a_row_or_after_max_steps_and_the_last_rule_ends_the_run() {
    let toy = TOY.replace("episodes = 16", "episodes = 16\nvalidation_seed = 8");
    let cfg = parse(&format!(
        "{toy}
[[curriculum.phase]]
name = \"learn\"
success = 0.3
evaluations = 2
max_steps = 3000
[[curriculum.phase]]
name = \"blocked\"
env = {{ max_steps = 1 }}
success = 0.5
max_steps = 300
[[curriculum.phase]]
name = \"last\"
steps = 150
"
    ));
    let mut cfg = cfg;
    cfg.train.total_steps = 100_000;
    let d = dir("success");
    let s = train(&cfg, &opts(&d), &mut Silent).unwrap();
    let ev = rows(&d, "eval.csv");
    let num = |r: &Vec<String>, i: usize| r[i].parse::<f64>().unwrap();
    // The rule, recomputed from the rows of phase 0: the first evaluation that completes a pair.
    let learn: Vec<&Vec<String>> = ev.iter().filter(|r| r[9] == "0").collect();
    let end = (1..learn.len())
        .find(|&i| num(learn[i - 1], 3) >= 0.3 && num(learn[i], 3) >= 0.3)
        .expect("the toy learns to 30 % within 3000 steps");
    assert_eq!(end, learn.len() - 1, "phase 0 ends at the first pair, not later");
    let t1 = num(learn[end], 0) as u64;
    assert!(t1 < 3000 && t1 % 100 == 0, "ended by success at {t1}");
    // Phase 1: never a success; evaluations at t1 + 100, 200, 300, the last one closing it.
    let blocked: Vec<&Vec<String>> = ev.iter().filter(|r| r[9] == "1").collect();
    let steps: Vec<u64> = blocked.iter().map(|r| num(r, 0) as u64).collect();
    assert_eq!(steps, vec![t1 + 100, t1 + 200, t1 + 300]);
    assert!(blocked.iter().all(|r| num(r, 3) == 0.0 && r[10] == "blocked"));
    // Phase 2 runs 150 steps and its rule ends the run (no later row).
    assert_eq!(s.steps, t1 + 450);
    let last: Vec<u64> = ev
        .iter()
        .filter(|r| r[9] == "2")
        .map(|r| num(r, 0) as u64)
        .collect();
    assert_eq!(
        last,
        vec![t1 + 400, t1 + 450],
        "on schedule, then closing the phase"
    );
    let ck = Checkpoint::read(&d.join("checkpoint.safetensors")).unwrap();
    assert_eq!(ck.meta.run["curriculum"]["complete"], true);
    // A resume of the finished curriculum does nothing more.
    let again = train(
        &cfg,
        &TrainOptions {
            resume: true,
            ..opts(&d)
        },
        &mut Silent,
    )
    .unwrap();
    assert_eq!((again.steps, again.steps_this_run), (t1 + 450, 0));
}

/// A config without a curriculum writes the files as before: no phase columns, no curriculum
/// state in the checkpoint, and its effective config is itself.
#[test]
fn a_run_without_a_curriculum_is_unchanged() {
    let cfg = parse(TOY);
    assert_eq!(cfg.phase_config(0), cfg);
    let d = dir("plain");
    train(&cfg, &opts(&d), &mut Silent).unwrap();
    let ck = Checkpoint::read(&d.join("checkpoint.safetensors")).unwrap();
    assert!(ck.meta.run.get("curriculum").is_none());
    assert!(!read(&d, "config.toml").contains("curriculum"));
    let h = read(&d, "eval.csv");
    assert_eq!(
        h.lines().next(),
        Some("step,transitions,episodes,success_rate,avg_velocity,avg_completion_time,best_completion_time,mean_return,mean_length")
    );
}

/// A config of `configs/` by its path there (`paper/vtol2d_fast.toml`).
fn shipped(name: &str) -> TrainConfig {
    TrainConfig::from_toml_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs").join(name)).unwrap()
}

/// The faithful two-phase curriculum is the two faithful configs: phase 0's effective config is
/// configs/paper/vtol2d_slow.toml and phase 1's is configs/paper/vtol2d_fast.toml, up to the keys that a run
/// of reproduce.sh sets on the command line (train.total_steps, train.init_from) and the
/// curriculum itself; phase 0 lasts the 500 000 steps from which the fast run starts.
#[test]
fn the_vtol2d_curriculum_is_the_faithful_slow_then_fast_configs() {
    let cur = shipped("paper/vtol2d_curriculum.toml");
    let ps = cur.phases();
    assert_eq!(ps.len(), 2);
    assert_eq!(ps[0].steps, Some(500_000));
    let fast = shipped("paper/vtol2d_fast.toml");
    assert_eq!(
        fast.train.init_from.as_deref(),
        Some(Path::new("runs/vtol2d_slow/checkpoints/step_500000.safetensors"))
    );
    assert_eq!(fast.train.init_load, InitLoad::WeightsAndOptimizer);
    for (k, file) in [(0, "paper/vtol2d_slow.toml"), (1, "paper/vtol2d_fast.toml")] {
        let mut eff = cur.phase_config(k);
        let mut alone = shipped(file);
        eff.curriculum = None;
        alone.train.init_from = None;
        eff.train.total_steps = alone.train.total_steps;
        assert_eq!(eff.resume_differences(&alone), Vec::<String>::new(), "{file}");
        assert_eq!(eff, alone, "{file}");
    }
    assert!(
        ps[1].restart && ps[1].steps.is_none(),
        "phase 1 runs to train.total_steps"
    );
    assert_eq!(cur.train.total_steps, 500_000 + 1_500_000);
}

/// The improved 3D curriculum raises v_min 1 → 2 → 3 → 4 m/s, advancing on ≥ 95 % success in 2
/// evaluations in a row.
#[test]
fn the_improved_3d_curriculum_raises_v_min_slowly() {
    let cur = shipped("experiments/quadrotor3d_speed_curriculum.toml");
    let mut v_min = Vec::new();
    for (k, p) in cur.phases().iter().enumerate() {
        let Ok(EnvChoice::Flight(e)) = EnvChoice::parse(&cur.phase_config(k).env) else {
            panic!("a flight env")
        };
        v_min.push(e.phase_params().v_min);
        if k + 1 < cur.phases().len() {
            assert_eq!((p.success, p.evaluations), (Some(0.95), Some(2)), "{}", p.name);
        }
    }
    assert_eq!(v_min, vec![1.0, 2.0, 3.0, 4.0]);
}

/// Item 5's protocol: training on the horizontal random courses of the paper (start (11, 3, 0.4),
/// increments U([−8, 0] × [−4, 4] × {0}), nine waypoints), evaluation on the office track; the
/// evaluation env follows each phase's reward.
#[test]
fn the_generalisation_configs_train_on_horizontal_courses_and_evaluate_on_the_office_track() {
    let office = flyonic::env::EnvConfig::office();
    for name in ["paper/office_generalisation.toml"] {
        let cfg = shipped(name);
        for k in 0..cfg.phases().len().max(1) {
            let pc = cfg.phase_config(k);
            let Ok(EnvChoice::Flight(t)) = EnvChoice::parse(&pc.env) else {
                panic!("a flight env")
            };
            let Ok(EnvChoice::Flight(e)) = pc.eval_env() else {
                panic!("a flight env")
            };
            let WaypointSource::Generator(g) = t.waypoints.resolve().unwrap() else {
                panic!("{name}: trains on random courses")
            };
            assert_eq!(g.start, [11.0, 3.0, 0.4]);
            use flyonic::sim::path::Increment::{Constant, Uniform};
            assert_eq!(
                g.increments,
                [
                    Uniform { lo: -8.0, hi: 0.0 },
                    Uniform { lo: -4.0, hi: 4.0 },
                    Constant(0.0)
                ],
                "{name}"
            );
            assert!(!g.flatten_y);
            assert_eq!((t.env, t.num_waypoints), (EnvKind::Office, 9));
            // The evaluation flies the office track and nothing else of it differs from the
            // faithful office env but the phase's reward (and the training's time penalty).
            assert_eq!(e.waypoints, office.waypoints, "{name}");
            assert_eq!(e.phase, t.phase, "{name} phase {k}");
            let same = flyonic::env::EnvConfig {
                phase: office.phase,
                time_penalty: office.time_penalty,
                ..(*e).clone()
            };
            assert_eq!(same, office, "{name}");
            assert_eq!(e.time_penalty, t.time_penalty);
        }
    }
    let faithful = shipped("paper/office_generalisation.toml");
    let phases: Vec<Phase> = (0..2)
        .map(|k| match faithful.phase_config(k).eval_env().unwrap() {
            EnvChoice::Flight(e) => e.phase,
            _ => unreachable!(),
        })
        .collect();
    assert_eq!(phases, vec![Phase::Slow, Phase::Fast]);
}

/// The help of `flyonic train` names the curriculum and how --steps acts on it.
#[test]
fn train_help_mentions_the_curriculum() {
    let (code, out, _) = super::run_flyonic(&["train", "--help"]);
    assert_eq!(code, Some(0));
    assert!(
        out.contains("[[curriculum.phase]]") && out.contains("vtol2d_curriculum.toml"),
        "{out}"
    );
}

/// `flyonic eval CHECKPOINT` flies the run's evaluation env by default (`[eval] env`, here the
/// office track of the generalisation protocol), and `--env` still picks another.
#[test]
fn eval_of_a_checkpoint_defaults_to_the_runs_evaluation_env() {
    let cfg = parse(
        r#"
[env]
env = "quadrotor3d"
[env.waypoints]
generator = "horizontal"
[policy]
hidden = [8, 8]
[ppo]
num_envs = 8
rollout_steps = 16
minibatches = 1
[train]
total_steps = 16
checkpoint_every = 16
[eval]
every = 0
episodes = 1
env = { env = "office" }
"#,
    );
    let d = dir("eval-env");
    train(&cfg, &opts(&d), &mut Silent).unwrap();
    let ck = d.join("checkpoint.safetensors");
    let env_line = |extra: &[&str]| {
        let mut args = vec!["eval", ck.to_str().unwrap(), "--episodes", "1"];
        args.extend_from_slice(extra);
        let (code, out, err) = super::run_flyonic(&args);
        assert_eq!(code, Some(0), "{err}");
        out.lines()
            .find(|l| l.starts_with("env "))
            .unwrap_or_default()
            .to_string()
    };
    assert!(env_line(&[]).contains("office"), "{}", env_line(&[]));
    assert!(env_line(&["--env", "quadrotor3d"]).contains("quadrotor3d"));
}

/// The generalist in one run (configs/recipes/generalist.toml): every phase trains on
/// the horizontal courses of the paper's protocol and evaluates on the office track, with the
/// same observation layout in both; each phase advances after a fixed step count (no decision
/// reads the office track); the two configs differ in the velocity frame and nothing else.
#[test]
fn the_one_run_generalists_train_on_horizontal_courses_in_every_phase() {
    use flyonic::config::curriculum::Advance;
    use flyonic::env::config::VelocityFrame;
    use flyonic::sim::path::WaypointGenerator;
    let office = flyonic::env::EnvConfig::office();
    let body = shipped("experiments/generalist_body_velocity.toml");
    let world = shipped("recipes/generalist.toml");
    for (cfg, frame) in [(&body, VelocityFrame::Body), (&world, VelocityFrame::World)] {
        let phases = cfg.phases();
        assert_eq!(phases.len(), 5);
        for (k, p) in phases.iter().enumerate() {
            assert!(
                matches!(p.advance(), Advance::Steps(_)) || k == phases.len() - 1,
                "phase {k} advances on a step count"
            );
            let pc = cfg.phase_config(k);
            let (Ok(EnvChoice::Flight(t)), Ok(EnvChoice::Flight(e))) =
                (EnvChoice::parse(&pc.env), pc.eval_env())
            else {
                panic!("flight envs")
            };
            let WaypointSource::Generator(g) = t.waypoints.resolve().unwrap() else {
                panic!("phase {k} trains on random courses")
            };
            assert_eq!(g, WaypointGenerator::horizontal(), "phase {k}");
            assert_eq!((t.env, t.num_waypoints), (EnvKind::Office, 9));
            assert_eq!(
                e.waypoints, office.waypoints,
                "phase {k} evaluates on the office track"
            );
            assert_eq!((t.velocity_frame, e.velocity_frame), (frame, frame));
            assert_eq!((t.lookahead_targets, e.lookahead_targets), (3, 3));
            assert_eq!((t.final_lookahead, t.phase), (e.final_lookahead, e.phase));
        }
    }
    let mut same = world.clone();
    same.env.insert("velocity_frame".into(), "body".into());
    if let Some(e) = same.eval.env.as_mut() {
        e.insert("velocity_frame".into(), "body".into());
    }
    assert_eq!(same, body);
}
