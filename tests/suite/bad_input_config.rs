//! Configs that used to panic, hang or abort for lack of memory are clear errors before anything is
//! allocated; the PPO settings that changed silently (uneven minibatches, a warm start's ADAM
//! settings, a linear schedule on resume) are refused or applied as documented; a non-finite reward
//! keeps the episode's return. (`fly --env` with a policy: tests/suite/env_fly_cli.rs.)

use flyonic::checkpoint::Checkpoint;
use flyonic::config::{LrSchedule, TrainConfig};
use flyonic::env::config::EnvConfig;
use flyonic::env::EnvChoice;
use flyonic::env::{EndReason, Environment, Quadrotor3d};
use flyonic::train::{train, TrainObserver, TrainOptions};
use flyonic::Vec3;
use std::path::{Path, PathBuf};

fn parse(text: &str) -> flyonic::Result<TrainConfig> {
    TrainConfig::from_toml_str(text, Path::new("bad.toml"))
}

fn err_of<T: std::fmt::Debug>(r: flyonic::Result<T>) -> String {
    r.expect_err("must be refused").to_string()
}

fn assert_mentions(msg: &str, needles: &[&str]) {
    for n in needles {
        assert!(msg.contains(n), "{n:?} missing in: {msg}");
    }
}

/// The env table of a training config, checked as `flyonic train` does.
fn env_error(env_table: &str) -> String {
    let cfg = parse(&format!("[env]\n{env_table}\n")).unwrap();
    err_of(EnvChoice::parse(&cfg.env).map(|c| c.kind_name().to_string()))
}

#[test]
fn point_mass_ranges_that_panicked_or_hung_are_refused() {
    // U(−1e308, 1e308) has an infinite width: the draw panicked.
    assert_mentions(
        &env_error("env = \"point_mass\"\nrange = 1e308"),
        &["env.range", "1e308", "≤ 1e6"],
    );
    // range = 2·tolerance in one dimension: no |g| ≥ 2·tolerance exists in (−range, range), the
    // redraw loop never ended.
    assert_mentions(
        &env_error("env = \"point_mass\"\nrange = 0.2\ntolerance = 0.1"),
        &["env.range", "0.2", "4·tolerance = 0.4"],
    );
    assert_mentions(
        &env_error("env = \"point_mass\"\nmax_steps = 100000000"),
        &["env.max_steps", "1000000"],
    );
    // The smallest accepted range draws its targets (each draw is kept with probability ≥ ½).
    let cfg = parse("[env]\nenv = \"point_mass\"\nrange = 0.4\ntolerance = 0.1\ndim = 1\n").unwrap();
    let mut env = EnvChoice::parse(&cfg.env)
        .unwrap()
        .make_vec_env(64, 3, 1)
        .unwrap();
    let mut obs = vec![0.0; 64 * env.obs_dim()];
    env.reset_all(&mut obs);
    for i in 0..64 {
        let g = obs[i * 2]; // g − x with x = 0
        assert!((0.2..0.4).contains(&g.abs()), "target {g}");
    }
}

#[test]
fn a_time_step_that_never_ends_an_episode_is_refused() {
    // dt = 1e-300: 12 s / 1e-300 = 1.2e301 steps, so the first evaluation never ended.
    let e = err_of(EnvConfig::from_toml_str(
        "env = \"quadrotor3d\"\ndt = 1e-300\n",
        "t",
    ));
    assert_mentions(
        &e,
        &[
            "dt",
            "1e-300",
            "1.200e301 steps",
            "at most 10000000",
            "dt must be ≥ 1.2e-6",
        ],
    );
    assert_mentions(&env_error("env = \"office\"\ndt = 1e-300"), &["dt", "1e-300"]);
    let e = err_of(EnvConfig::from_toml_str(
        "env = \"vtol2d\"\ntime_limit_per_waypoint = 1e200\n",
        "t",
    ));
    assert_mentions(&e, &["dt", "4e200 s"]);
    // 10⁷ steps exactly is still allowed: 4 waypoints · 2.5 s / 1e-6 s.
    EnvConfig::from_toml_str(
        "env = \"quadrotor3d\"\ndt = 1e-6\ntime_limit_per_waypoint = 2.5\n",
        "t",
    )
    .unwrap();
}

#[test]
fn configs_that_would_exhaust_memory_are_refused_with_an_estimate() {
    // [65536, 65536]: ≥ 2·65536² ≈ 8.6e9 parameters, (7 + 2)·4 bytes each ≈ 288 GiB.
    let e = err_of(parse(
        "[env]\nenv = \"point_mass\"\n[policy]\nhidden = [65536, 65536]\n",
    ));
    assert_mentions(
        &e,
        &[
            "policy.hidden",
            "[65536, 65536]",
            "at least",
            "GiB",
            "train.max_memory_gib = 8",
        ],
    );
    // 4096 envs × 10⁶ steps with the default 4 minibatches: 1e9-row minibatches (≈ 8 kB of
    // activations each with [256, 256]) dominate the 4.1e9 transitions of the rollout.
    let e = err_of(parse(
        "[env]\nenv = \"point_mass\"\n[ppo]\nnum_envs = 4096\nrollout_steps = 1_000_000\n",
    ));
    assert_mentions(
        &e,
        &[
            "ppo.num_envs × ppo.rollout_steps / ppo.minibatches",
            "4096 × 1000000 / 4",
        ],
    );
    // In 1000 minibatches with a small network the rollout dominates: ≥ 4·(1 + 1 + 1) + 8 + 29
    // = 49 bytes per transition, ≥ 187 GiB.
    let e = err_of(parse(
        "[env]\nenv = \"point_mass\"\n[policy]\nhidden = [8]\n[ppo]\nnum_envs = 4096\n\
         rollout_steps = 1_000_000\nminibatches = 1000\n",
    ));
    assert_mentions(
        &e,
        &[
            "invalid ppo.num_envs × ppo.rollout_steps (in bad.toml) = 4096 × 1000000:",
            "rollout 18",
        ],
    );
    // The override lifts the limit (validation only: nothing is built here).
    parse("[env]\nenv = \"point_mass\"\n[policy]\nhidden = [65536, 65536]\n[train]\nmax_memory_gib = 1e6\n")
        .unwrap();
    let e = err_of(parse(
        "[env]\nenv = \"point_mass\"\n[train]\nmax_memory_gib = 0.0\n",
    ));
    assert_mentions(&e, &["train.max_memory_gib"]);
}

#[test]
fn the_memory_estimate_of_the_faithful_3d_setup_by_hand() {
    let cfg = TrainConfig::default(); // the faithful per-key defaults
    let m = cfg.memory_estimate(21, 4);
    // 73 480 actor + 71 681 critic parameters (docs/training.md), 9 parameter-sized f32 vectors.
    assert_eq!(m.params, 145_161);
    assert_eq!(m.network_bytes, 9.0 * 4.0 * 145_161.0);
    // 1025·8 slots of 4·(21 + 4 + 1) + 8 = 112 bytes, 8192 transitions of 29 bytes.
    assert_eq!(m.rollout_bytes, 8200.0 * 112.0 + 29.0 * 8192.0);
    // Minibatch 2048 + 8 acting rows, H = 512, head 8: 4·(2·520 + 2·513 + 21 + 4 + 4) = 8380 bytes.
    assert_eq!(m.workspace_bytes, 2056.0 * 8380.0);
    assert!(m.total_gib() < 0.03, "{}", m.total_gib());
    // The sizes found when the env is built are checked again, exactly.
    let mut small = cfg.clone();
    small.train.max_memory_gib = 0.001;
    assert_mentions(
        &err_of(small.validate_for_env(21, 4)),
        &["about 0.0 GiB", "train.max_memory_gib = 0.001"],
    );
}

#[test]
fn an_uneven_minibatch_split_is_refused() {
    let e = err_of(parse("[env]\nenv = \"point_mass\"\n[ppo]\nminibatches = 3\n"));
    // 8·1024 = 8192 = 3·2730 + 2.
    assert_mentions(&e, &["ppo.minibatches", "= 3", "8 · 1024 = 8192", "2 rows"]);
    parse("[env]\nenv = \"point_mass\"\n[ppo]\nminibatches = 8\n").unwrap();
}

#[derive(Default)]
struct Messages(Vec<String>);

impl TrainObserver for Messages {
    fn on_message(&mut self, msg: &str) {
        self.0.push(msg.to_string());
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-bad-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn toy() -> TrainConfig {
    parse(
        "seed = 3\nthreads = 1\n[env]\nenv = \"point_mass\"\n[policy]\nhidden = [8]\n[ppo]\nnum_envs = 4\n\
         rollout_steps = 16\n[train]\ntotal_steps = 64\ncheckpoint_every = 32\n[eval]\nevery = 0\nepisodes = 4\n",
    )
    .unwrap()
}

fn run(cfg: &TrainConfig, out: &Path, resume: bool) -> (flyonic::Result<u64>, Vec<String>) {
    let mut msgs = Messages::default();
    let opts = TrainOptions {
        out_dir: out.to_path_buf(),
        resume,
        ..Default::default()
    };
    let r = train(cfg, &opts, &mut msgs).map(|s| s.steps);
    (r, msgs.0)
}

#[test]
fn a_warm_start_uses_the_new_configs_adam_settings_and_says_so() {
    let d = tmp("warm");
    let mut first = toy();
    first.ppo.adam_beta1 = 0.8;
    first.ppo.adam_eps = 1e-6;
    run(&first, &d.join("a"), false).0.unwrap();
    let ck = d.join("a/checkpoint.safetensors");
    assert_eq!(Checkpoint::read(&ck).unwrap().meta.adam.beta1, 0.8);

    let mut second = toy();
    second.train.init_from = Some(ck);
    let (r, msgs) = run(&second, &d.join("b"), false);
    r.unwrap();
    let note = msgs
        .iter()
        .find(|m| m.contains("ppo.adam_beta1"))
        .expect("a note on the change");
    assert_mentions(note, &["ppo.adam_beta1 0.8 → 0.9", "ppo.adam_eps 1e-6 → 1e-8"]);
    assert!(!note.contains("adam_beta2"), "β₂ did not change: {note}");
    let a = Checkpoint::read(&d.join("b/checkpoint.safetensors"))
        .unwrap()
        .meta
        .adam;
    assert_eq!((a.beta1, a.beta2, a.eps), (0.9, 0.999, 1e-8));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn init_log_std_sets_the_warm_started_noise_and_is_checked() {
    let d = tmp("logstd");
    let mut first = toy();
    first.policy.log_std = flyonic::policy::LogStdMode::StateIndependent;
    first.policy.log_std_init = 0.0;
    run(&first, &d.join("a"), false).0.unwrap();
    let ck = d.join("a/checkpoint.safetensors");
    let mut second = first.clone();
    second.train.init_from = Some(ck.clone());
    second.train.init_log_std = Some(-3.0);
    // The loaded logσ is replaced before the first update: with lr 1e-12 (steps of ~1e-12, below
    // f32 resolution at 3) it stays −3 to the end, and the other weights stay the loaded ones.
    second.ppo.lr = 1e-12;
    let (r, msgs) = run(&second, &d.join("b"), false);
    r.unwrap();
    assert!(msgs.iter().any(|m| m.contains("train.init_log_std")), "{msgs:?}");
    let net = |p: &Path| flyonic::checkpoint::load_policy(p).unwrap().policy.net;
    let (a, b) = (net(&ck), net(&d.join("b/checkpoint.safetensors")));
    let off = b.log_std_offset().unwrap();
    assert!(b.params[off..off + 1].iter().all(|&v| v == -3.0));
    assert_ne!(a.params[off], -3.0);
    assert!(a.params[..off]
        .iter()
        .zip(&b.params[..off])
        .all(|(x, y)| (x - y).abs() < 1e-9));
    // Without a warm start, or with a state-dependent logσ, the key is refused, naming it.
    let mut cold = first.clone();
    cold.train.init_log_std = Some(-3.0);
    assert_mentions(
        &err_of(cold.validate()),
        &["train.init_log_std", "train.init_from"],
    );
    let mut dep = second.clone();
    dep.policy.log_std = flyonic::policy::LogStdMode::StateDependent;
    assert_mentions(
        &err_of(dep.validate()),
        &["train.init_log_std", "state_independent"],
    );
    let mut far = second;
    far.train.init_log_std = Some(f64::NAN);
    assert_mentions(&err_of(far.validate()), &["train.init_log_std", "[-20, 2]"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_linear_schedule_refuses_a_resume_with_another_total() {
    let d = tmp("linear");
    let mut linear = toy();
    linear.ppo.lr_schedule = LrSchedule::Linear;
    run(&linear, &d, false).0.unwrap();
    linear.train.total_steps = 128;
    let (r, _) = run(&linear, &d, true);
    assert_mentions(
        &err_of(r),
        &[
            "train.total_steps",
            "ppo.lr_schedule = \"linear\"",
            "train.init_from",
        ],
    );
    // With the constant schedule the total may change on resume (as before).
    let d2 = tmp("constant");
    let mut constant = toy();
    run(&constant, &d2, false).0.unwrap();
    constant.train.total_steps = 128;
    assert_eq!(run(&constant, &d2, true).0.unwrap(), 128);
    for dir in [d, d2] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn a_non_finite_reward_keeps_the_return_of_the_steps_before() {
    let course: Vec<Vec3> = (0..5).map(|i| Vec3::new(0.0, 0.0, i as f64)).collect();
    // A body-rate weight k_ω = 1e308 (finite, so accepted): the penalty k_ω·‖ω‖ is 0 while the
    // drone does not turn and overflows to infinity once it does (‖ω‖ > 1.8 rad/s).
    let mut cfg = EnvConfig {
        crash_penalty: 2.0,
        time_penalty: 0.5,
        ..EnvConfig::quadrotor3d()
    };
    cfg.slow.k_omega = 1e308;
    let mut env = Quadrotor3d::new(&cfg).unwrap();
    env.reset_with_waypoints(&course).unwrap();
    let mut kept = 0.0;
    for _ in 0..3 {
        // Equal motors: the torques cancel exactly, ω stays 0.
        let s = env.step_lenient(&[1.7; 4]);
        assert!(s.end.is_none() && s.reward.is_finite(), "{s:?}");
        kept += s.reward;
    }
    assert!(kept.is_finite() && kept != 0.0);
    // One motor at full thrust: the drone turns, the reward is not finite.
    let s = env.step_lenient(&[2.9, 0.0, 0.0, 0.0]);
    assert_eq!(s.end, Some(EndReason::NonFinite));
    assert_eq!(s.reward, -2.5, "0 − time_penalty − crash_penalty");
    assert_eq!(env.current_info().episode_return, kept - 2.5);
}

/// A warm start from 2 targets ahead to 3 (`env.lookahead_targets`) zeroes the first-layer weights
/// of observation entries 0 and 1 and says so; 3 → 2 is refused, and so is an evaluation env that
/// shows another number of targets than the training env.
#[test]
fn a_warm_start_to_three_targets_ahead_is_prepared_and_the_rest_refused() {
    let d = tmp("lookahead");
    let mut first = parse(
        "seed = 3\nthreads = 1\n[env]\nenv = \"office\"\n[policy]\nhidden = [8]\nobs_norm = true\n[ppo]\n\
         num_envs = 2\nrollout_steps = 16\n[train]\ntotal_steps = 32\ncheckpoint_every = 32\n[eval]\nevery = 0\n\
         episodes = 2\n",
    )
    .unwrap();
    run(&first, &d.join("a"), false).0.unwrap();
    let mut second = first.clone();
    second.train.init_from = Some(d.join("a/checkpoint.safetensors"));
    second.ppo.lr = 1e-12;
    second
        .env
        .insert("lookahead_targets".into(), toml::Value::Integer(3));
    let (r, msgs) = run(&second, &d.join("b"), false);
    r.unwrap();
    assert!(
        msgs.iter().any(|m| m.contains("2 targets ahead to 3")),
        "{msgs:?}"
    );
    let net = flyonic::checkpoint::load_policy(&d.join("b/checkpoint.safetensors"))
        .unwrap()
        .policy
        .net;
    for m in [net.actor(), net.critic()] {
        let l = &m.layers()[0];
        for row in 0..l.out_dim {
            let w = &net.params[l.weight + row * l.in_dim..][..3];
            assert!(w[0].abs() < 1e-9 && w[1].abs() < 1e-9 && w[2] != 0.0, "{w:?}");
        }
    }
    // Evaluating it: another kind keeps its observation layout; an env showing 2 targets is refused.
    let b = d.join("b/checkpoint.safetensors");
    let loaded = flyonic::checkpoint::load_policy(&b).unwrap();
    let kept = flyonic::eval::protocol::env_table_for_kind(&loaded.config.env, "quadrotor3d");
    assert_eq!(kept.get("lookahead_targets"), Some(&toml::Value::Integer(3)));
    let two = EnvChoice::parse(&parse("[env]\nenv = \"office\"\n").unwrap().env).unwrap();
    assert_mentions(
        &err_of(flyonic::eval::protocol::check_policy_fits(
            &loaded, &b, &two, 21, 4,
        )),
        &["env.lookahead_targets", "was trained with 3"],
    );
    first.train.init_from = Some(b);
    assert_mentions(
        &err_of(run(&first, &d.join("c"), false).0),
        &["env.lookahead_targets", "from 2 to 3"],
    );
    let mut mixed = second;
    mixed.train.init_from = None;
    mixed.eval.env = Some(parse("[env]\nenv = \"office\"\n").unwrap().env);
    assert_mentions(
        &err_of(run(&mixed, &d.join("e"), false).0),
        &["eval.env.lookahead_targets", "training env's 3"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// `env.velocity_frame` cannot change on a warm start (either way), an evaluation env of the
/// other frame is refused, evaluating on another kind keeps the frame, and every env of a run
/// needs the training env's frame.
#[test]
fn a_change_of_velocity_frame_is_refused_on_a_warm_start_and_an_evaluation() {
    let d = tmp("velocity_frame");
    let body = parse(
        "seed = 3\nthreads = 1\n[env]\nenv = \"office\"\n[policy]\nhidden = [8]\nobs_norm = true\n[ppo]\n\
         num_envs = 2\nrollout_steps = 16\n[train]\ntotal_steps = 32\ncheckpoint_every = 32\n[eval]\nevery = 0\n\
         episodes = 2\n",
    )
    .unwrap();
    let mut world = body.clone();
    world
        .env
        .insert("velocity_frame".into(), toml::Value::String("world".into()));
    run(&body, &d.join("body"), false).0.unwrap();
    run(&world, &d.join("world"), false).0.unwrap();
    for (cfg, from) in [(&world, "body"), (&body, "world")] {
        let mut warm = cfg.clone();
        warm.train.init_from = Some(d.join(from).join("checkpoint.safetensors"));
        assert_mentions(
            &err_of(run(&warm, &d.join(format!("warm_{from}")), false).0),
            &[
                "env.velocity_frame",
                &format!("trained with velocity_frame = \"{from}\""),
            ],
        );
    }
    let w = d.join("world/checkpoint.safetensors");
    let loaded = flyonic::checkpoint::load_policy(&w).unwrap();
    let kept = flyonic::eval::protocol::env_table_for_kind(&loaded.config.env, "quadrotor3d");
    assert_eq!(
        kept.get("velocity_frame"),
        Some(&toml::Value::String("world".into()))
    );
    let office = EnvChoice::parse(&parse("[env]\nenv = \"office\"\n").unwrap().env).unwrap();
    assert_mentions(
        &err_of(flyonic::eval::protocol::check_policy_fits(
            &loaded, &w, &office, 21, 4,
        )),
        &[
            "env.velocity_frame",
            "was trained with velocity_frame = \"world\"",
        ],
    );
    let mut mixed = world;
    mixed.eval.env = Some(parse("[env]\nenv = \"office\"\n").unwrap().env);
    assert_mentions(
        &err_of(run(&mixed, &d.join("mixed"), false).0),
        &["eval.env.velocity_frame", "training env's \"world\""],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// `policy.critic_course`: out of range, and on an env without a course, refused naming the key.
#[test]
fn a_privileged_critic_out_of_range_or_without_a_course_is_refused() {
    assert_mentions(
        &err_of(parse("[env]\nenv = \"office\"\n[policy]\ncritic_course = 65\n")),
        &["policy.critic_course", "65", "0..=64"],
    );
    assert_mentions(
        &err_of(parse(
            "[env]\nenv = \"point_mass\"\n[policy]\ncritic_course = 1\n",
        )),
        &["policy.critic_course", "point-mass env has none"],
    );
    // Off by default, and not written into a config that leaves it off.
    let plain = parse("[env]\nenv = \"office\"\n").unwrap();
    assert_eq!(plain.policy.critic_course, 0);
    assert!(!plain.to_toml_string().unwrap().contains("critic_course"));
}

/// `r_tol = 1e300` reached every target at once (100 % success in 0.075 s), `gravity = 1e300` and
/// `dt = 1e3` were accepted: each is bounded to a physically sensible range (docs/environments.md).
#[test]
fn acceptance_radius_gravity_and_time_step_beyond_their_physical_ranges_are_refused() {
    for (env, text, needles) in [
        ("vtol2d", "r_tol = 1e300", &["r_tol", "1e300", "(0, 10]"][..]),
        ("vtol2d", "r_tol = 10.5", &["r_tol", "10.5", "(0, 10]"][..]),
        (
            "vtol2d",
            "gravity = [0.0, 0.0, 1e300]",
            &["gravity", "1e300", "≤ 100"][..],
        ),
        (
            "quadrotor3d",
            "gravity = [60.0, 0.0, -90.0]",
            &["gravity", "108.16653826391968", "≤ 100"][..],
        ),
        ("vtol2d", "dt = 1e3", &["dt", "1000", "(0, 0.1]"][..]),
        ("office", "dt = 0.2", &["dt", "0.2", "(0, 0.1]"][..]),
    ] {
        let e = err_of(EnvConfig::from_toml_str(
            &format!("env = \"{env}\"\n{text}\n"),
            "t",
        ));
        assert_mentions(&e, needles);
    }
    // The edges of the ranges are accepted, and so is every faithful default.
    for text in [
        "env = \"vtol2d\"\nr_tol = 10.0\n",
        "env = \"quadrotor3d\"\ngravity = [0.0, 60.0, -80.0]\n",
        "env = \"office\"\ndt = 0.1\n",
    ] {
        EnvConfig::from_toml_str(text, "t").unwrap();
    }
    for cfg in [EnvConfig::quadrotor3d(), EnvConfig::vtol2d(), EnvConfig::office()] {
        cfg.validate().unwrap();
    }
}
