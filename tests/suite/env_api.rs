//! The single-environment API: reset state and observation layout, spaces, the Gymnasium split of
//! `done` into terminated/truncated, `info`, and bad input. Expected values are derived by hand in
//! the comments (docs/environments.md); none is a recorded output of this code.

use flyonic::env::config::{EnvConfig, NextNextAfterLast, Phase, WaypointConfig};
use flyonic::env::kind::EnvKind;
use flyonic::env::{env_rng, make_env, EndReason, Environment, HoverController, Quadrotor3d, Vtol2d};
use flyonic::Vec3;

/// The message of an expected error.
fn err<T>(r: flyonic::Result<T>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn straight_up(n_targets: usize, spacing: f64) -> Vec<Vec3> {
    (0..=n_targets)
        .map(|i| Vec3::new(0.0, 0.0, spacing * i as f64))
        .collect()
}

#[test]
fn quadrotor_reset_observation_layout() {
    let mut env = Quadrotor3d::new(&EnvConfig::quadrotor3d()).unwrap();
    let mut rng = env_rng(7, 0);
    let obs = env.reset(&mut rng).unwrap().to_vec();
    let w = env.course().points().to_vec();
    // N = 4 targets + dummy; the spatial generator starts at the origin and climbs 0.5..3 m per point.
    assert_eq!(w.len(), 5);
    assert_eq!(w[0], Vec3::zeros());
    for k in 1..5 {
        let d = w[k] - w[k - 1];
        assert!((-3.0..3.0).contains(&d.x) && (-3.0..3.0).contains(&d.y) && (0.5..3.0).contains(&d.z));
    }
    // x = 0, R[:,1] = e_x, R[:,3] = e_z, v = ω = 0, w2 − x, w3 − w2 (docs/environments.md).
    let mut want = vec![
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    want.extend([w[1].x, w[1].y, w[1].z]);
    want.extend([w[2].x - w[1].x, w[2].y - w[1].y, w[2].z - w[1].z]);
    assert_eq!(obs, want);
    let info = env.info();
    assert_eq!((info.t, info.steps, info.reached, info.n_targets), (0.0, 0, 1, 4));
    assert_eq!(info.progress, 0.0);
    let l = (w[1] - w[0]).norm() + (w[2] - w[1]).norm() + (w[3] - w[2]).norm();
    assert!(
        (info.path_length - l).abs() < 1e-12,
        "norm_way excludes the dummy segment"
    );
}

#[test]
fn office_starts_at_its_first_point() {
    let mut env = make_env(&EnvConfig::office()).unwrap();
    let obs = env.reset(&mut env_rng(0, 0)).unwrap().to_vec();
    assert_eq!(env.body().x_w, Vec3::new(11.0, 3.0, 0.4));
    // target (7, 1.5, 0.4) − start, then (5, 3, 0.4) − (7, 1.5, 0.4).
    assert_eq!(&obs[0..3], &[11.0, 3.0, 0.4]);
    assert_eq!(&obs[15..21], &[-4.0, -1.5, 0.0, -2.0, 1.5, 0.0]);
    assert_eq!(env.course().n_targets(), 9);
    // norm_way = 25.25045 m (docs/paths.md, The office track).
    assert!((env.info().path_length - 25.25045).abs() < 1e-5);
}

#[test]
fn vtol2d_reset_observation_and_attitude() {
    let mut env = Vtol2d::new(&EnvConfig::vtol2d()).unwrap();
    let obs = env.reset(&mut env_rng(3, 0)).unwrap().to_vec();
    let w = env.course().points().to_vec();
    assert!(w.iter().all(|p| p.y == 0.0), "generate_trajectory_2D sets y = 0");
    // R0 = [0 −1 0; 0 0 −1; 1 0 0]: R11 = 0, R31 = 1 (nose up).
    let want = vec![
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        w[1].x,
        w[1].z,
        w[2].x - w[1].x,
        w[2].z - w[1].z,
    ];
    assert_eq!(obs, want);
    let spec = env.spec();
    assert_eq!((spec.obs_dim(), spec.action_dim()), (11, 2));
    assert_eq!(spec.action_space.high, vec![2.0, 2.0]);
    assert_eq!(spec.effective_action_space.low, vec![0.1, 0.1]);
}

#[test]
fn spaces_of_the_quadrotor() {
    let env = make_env(&EnvConfig::quadrotor3d()).unwrap();
    let s = env.spec();
    assert_eq!((s.obs_dim(), s.action_dim()), (21, 4));
    assert!(s.observation_space.low.iter().all(|v| *v == f64::NEG_INFINITY));
    assert_eq!(s.action_space.low, vec![0.0; 4]);
    assert_eq!(s.action_space.high, vec![1.0; 4]);
    // PWM = 22000 a clamped to 65535 ⇒ a has an effect up to 65535/22000 = 2.97886…
    assert!((s.effective_action_space.high[0] - 2.978863636363636).abs() < 1e-12);
    assert_eq!(s.observation_names[3], "R_W[:,1].x");
}

/// Gravity off, PWM 0: the Crazyflie rises on its thrust floor 4c (0.0784 m/s²) straight up a
/// path with targets 100 m apart, never reaching one: the only end is the time limit,
/// t > N·3 s = 12 s, first true after 480 steps (t = 12.000000000000103), reported as truncation.
#[test]
fn time_limit_is_a_truncation_after_480_steps() {
    let cfg = EnvConfig {
        gravity: [0.0; 3],
        ..EnvConfig::quadrotor3d()
    };
    let mut env = Quadrotor3d::new(&cfg).unwrap();
    env.reset_with_waypoints(&straight_up(4, 100.0)).unwrap();
    let mut last = None;
    for k in 1..=480 {
        let s = env.step(&[0.0; 4]).unwrap();
        if k < 480 {
            assert!(!s.done(), "step {k}");
        }
        last = Some((s.terminated, s.truncated, s.info));
    }
    let (terminated, truncated, info) = last.unwrap();
    assert!(!terminated && truncated);
    assert_eq!(info.end, Some(EndReason::TimeLimit));
    assert_eq!(info.t, 12.000000000000103);
    assert_eq!((info.steps, info.reached, info.completion_time), (480, 1, None));
    // z_480 = u·Δt·480·481/2 with u = 4c·Δt/m: progress along the vertical path = z.
    let u = 4.0 * 5.484560e-4 * 0.025 / 0.028;
    assert!((info.progress - u * 0.025 * 480.0 * 481.0 / 2.0).abs() < 1e-9);
    assert!((info.speed - 480.0 * u).abs() < 1e-12);
    // Stepping an ended episode is an error until reset.
    let e = err(env.step(&[0.0; 4]));
    assert!(e.contains("ended (time_limit)") && e.contains("reset"), "{e}");
}

/// The office time limit N·3 = 27 s fires at step 1081 (t = 27.024999999999533, docs/environments.md), here
/// on a nine-target vertical course that is never reached.
#[test]
fn nine_targets_end_at_step_1081() {
    let cfg = EnvConfig {
        gravity: [0.0; 3],
        num_waypoints: 9,
        ..EnvConfig::quadrotor3d()
    };
    let mut env = Quadrotor3d::new(&cfg).unwrap();
    env.reset_with_waypoints(&straight_up(9, 100.0)).unwrap();
    let mut steps = 0;
    loop {
        steps += 1;
        let s = env.step(&[0.0; 4]).unwrap();
        if s.done() {
            assert!(s.truncated);
            assert_eq!(s.info.t, 27.024999999999533);
            break;
        }
    }
    assert_eq!(steps, 1081);
}

/// Constant action 2.0 (PWM 44000) climbs at (4T − m g)/m ≈ 2.65 m/s²; with N = 2 the single
/// target 2 m up is reached when |2 − z| < 0.5, which completes the course: success, terminated,
/// the waypoint bonus 50·exp(−d/0.5) in that step's reward, and the observation's last three
/// entries kept (or zeroed) after the last target.
#[test]
fn success_with_bonus_and_after_last_entries() {
    let w = straight_up(2, 2.0);
    for mode in [NextNextAfterLast::Keep, NextNextAfterLast::Zero] {
        let cfg = EnvConfig {
            next_next_after_last: mode,
            ..EnvConfig::quadrotor3d()
        };
        let mut env = Quadrotor3d::new(&cfg).unwrap();
        env.reset_with_waypoints(&w).unwrap();
        let mut prev_reward = 0.0;
        let (reward, info, obs) = loop {
            let s = env.step(&[2.0; 4]).unwrap();
            if s.done() {
                break (s.reward, s.info, s.obs.to_vec());
            }
            prev_reward = s.reward;
        };
        assert_eq!(info.end, Some(EndReason::Success));
        assert_eq!(info.reached, 2);
        assert_eq!(info.completion_time, Some(info.t));
        let z = env.body().x_w.z;
        let d = 2.0 - z;
        assert!((0.0..0.5).contains(&d));
        // The step reward contains 50·exp(−d/r_tol); without it the reward is below 1 (5·s·Δz + k_s·z ≈ 0.47).
        let bonus = 50.0 * (-d / 0.5).exp();
        assert!(
            reward > bonus && reward - bonus < 1.0 && prev_reward < 1.0,
            "{reward} {bonus}"
        );
        // 16–18: the dummy point − x; 19–21: kept (dummy − target = (0, 0, 2)) or zeroed.
        assert_eq!(&obs[15..18], &[0.0, 0.0, 4.0 - z]);
        let want = if mode == NextNextAfterLast::Keep {
            [0.0, 0.0, 2.0]
        } else {
            [0.0; 3]
        };
        assert_eq!(&obs[18..21], &want);
    }
}

#[test]
fn bad_actions_are_errors_on_the_single_env_path() {
    let mut env = make_env(&EnvConfig::quadrotor3d()).unwrap();
    let e = err(env.step(&[0.0; 4]));
    assert!(e.contains("not been reset"), "{e}");
    env.reset(&mut env_rng(1, 0)).unwrap();
    let e = err(env.step(&[0.0; 3]));
    assert!(
        e.contains("action") && e.contains("3 values") && e.contains("must have 4"),
        "{e}"
    );
    let e = err(env.step(&[0.0, f64::NAN, 0.0, 0.0]));
    assert!(e.contains("action[1]") && e.contains("finite"), "{e}");
    let e = err(env.step(&[0.0, 0.0, f64::INFINITY, 0.0]));
    assert!(e.contains("action[2]"), "{e}");
    // The episode is untouched by the rejected calls.
    assert_eq!(env.info().steps, 0);
    env.step(&[1.0; 4]).unwrap();
    assert_eq!(env.info().steps, 1);
}

#[test]
fn degenerate_waypoints_are_rejected_at_reset() {
    let mut env = make_env(&EnvConfig::quadrotor3d()).unwrap();
    let p = Vec3::new(1.0, 1.0, 1.0);
    let cases: [(Vec<Vec3>, &str); 4] = [
        (vec![Vec3::zeros(), p, p, Vec3::new(2.0, 2.0, 2.0)], "zero-length"),
        (vec![Vec3::zeros(), p], "N + 1 points"),
        (vec![Vec3::zeros(), Vec3::new(f64::NAN, 0.0, 0.0), p], "finite"),
        (vec![], "N + 1 points"),
    ];
    for (w, needle) in cases {
        let e = err(env.reset_with_waypoints(&w));
        assert!(e.contains(needle), "{e}");
    }
    // A 2D course must lie in the x–z plane.
    let mut env = make_env(&EnvConfig::vtol2d()).unwrap();
    let e =
        err(env.reset_with_waypoints(&[Vec3::zeros(), Vec3::new(1.0, 0.5, 1.0), Vec3::new(2.0, 0.0, 2.0)]));
    assert!(e.contains("x–z plane"), "{e}");
    // Fixed waypoints with a zero-length segment are rejected when the config is built.
    let cfg = EnvConfig {
        waypoints: WaypointConfig::fixed(&[
            Vec3::zeros(),
            p,
            p,
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(4.0, 0.0, 0.0),
        ]),
        ..EnvConfig::quadrotor3d()
    };
    assert!(err(make_env(&cfg)).contains("zero-length"));
}

/// Hover holds still in 2D exactly (2·(m g/2) = m g in f64): the fast-phase reward at rest on the
/// path is then k_s·progress with s = 10^(0 − 4) (docs/environments.md: s = 1e-4 at rest in the fast phase).
#[test]
fn hover_is_exact_in_2d_and_fast_reward_at_rest() {
    let cfg = EnvConfig {
        phase: Phase::Fast,
        ..EnvConfig::vtol2d()
    };
    let mut env = Vtol2d::new(&cfg).unwrap();
    // Start point 1 m below the origin: the tailsitter rests at progress 1 on a 30 m path.
    let w: Vec<Vec3> = (0..5)
        .map(|i| Vec3::new(0.0, 0.0, -1.0 + 10.0 * i as f64))
        .collect();
    env.reset_with_waypoints(&w).unwrap();
    let mut hover = HoverController::for_config(&cfg).unwrap();
    assert_eq!(hover.action(), &[0.73575, 0.73575]);
    let mut a = [0.0; 2];
    use flyonic::env::Controller;
    hover.act(env.observation(), &mut a);
    let r1 = env.step(&a).unwrap().reward;
    let r2 = env.step(&a).unwrap().reward;
    assert_eq!(env.body().x_w, Vec3::zeros());
    assert_eq!(env.body().v_b.norm(), 0.0);
    // k_s = s·(2·50·0.025)/L/L = 1e-4·2.5/900; step 1 adds k_p·(1 − 0) = 5e-4/30.
    assert!((r2 - 1e-4 * 2.5 / 900.0).abs() < 1e-18);
    assert!((r1 - r2 - 5e-4 / 30.0).abs() < 1e-17);
}

#[test]
fn every_kind_runs_a_random_episode_to_its_end() {
    use flyonic::env::{Controller, RandomController};
    for kind in [EnvKind::Quadrotor3d, EnvKind::Vtol2d, EnvKind::Office] {
        let cfg = EnvConfig::default_for(kind);
        let mut env = make_env(&cfg).unwrap();
        let mut ctrl = RandomController::new(env.spec().action_space.clone(), 11);
        env.reset(&mut env_rng(11, 0)).unwrap();
        let mut a = vec![0.0; env.spec().action_dim()];
        let mut ret = 0.0;
        for _ in 0..5000 {
            ctrl.act(env.observation(), &mut a);
            let s = env.step(&a).unwrap();
            ret += s.reward;
            assert!(s.obs.iter().all(|v| v.is_finite()));
            if s.done() {
                break;
            }
        }
        let info = env.info();
        assert!(info.end.is_some(), "{kind:?} ended");
        assert!((info.episode_return - ret).abs() < 1e-9);
    }
}

/// The TOML example of docs/environments.md parses and means what the text says.
#[test]
fn the_documented_config_example_parses() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/environments.md")).unwrap();
    let start = doc.find("```toml\n").expect("a toml block") + "```toml\n".len();
    let text = &doc[start..start + doc[start..].find("```").unwrap()];
    let cfg = EnvConfig::from_toml_str(text, "docs/environments.md").unwrap();
    assert_eq!(cfg.phase, Phase::Fast);
    assert_eq!(cfg.gravity, [0.0; 3]);
    assert_eq!(
        (cfg.off_path_limit, cfg.fast.v_max, cfg.fast.v_min),
        (1.0, 30.0, 4.0)
    );
    // The module docs carry the full example too.
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/env/config/mod.rs")).unwrap();
    let block: String = src
        .lines()
        .skip_while(|l| !l.starts_with("//! ```toml"))
        .skip(1)
        .take_while(|l| !l.starts_with("//! ```"))
        .map(|l| format!("{}\n", l.trim_start_matches("//!").trim_start()))
        .collect();
    EnvConfig::from_toml_str(&block, "src/env/config/mod.rs").unwrap();
}

/// Rewards and end reasons of one Quadrotor3d episode on `course` with zero thrust commands, until
/// it ends or after `steps` steps.
fn zero_thrust_rewards(cfg: &EnvConfig, course: &[Vec3], steps: usize) -> Vec<(f64, Option<EndReason>)> {
    let mut env = Quadrotor3d::new(cfg).unwrap();
    env.reset_with_waypoints(course).unwrap();
    let mut out = Vec::new();
    for _ in 0..steps {
        let s = env.step(&[0.0; 4]).unwrap();
        out.push((s.reward, s.info.end));
        if s.done() {
            break;
        }
    }
    out
}

/// `crash_penalty` (shaping, off by default) is paid once, in the failing step only: a free fall
/// from rest with zero thrust ends `crashed` below z = −1; the same fall with the penalty 7 has the
/// same rewards except the last, which is 7 lower. A time-limit end pays nothing.
#[test]
fn crash_penalty_is_paid_once_and_only_for_failures() {
    let plain = EnvConfig::quadrotor3d();
    let penalised = EnvConfig {
        crash_penalty: 7.0,
        ..EnvConfig::quadrotor3d()
    };
    let course = straight_up(4, 1.0);
    let (a, b) = (
        zero_thrust_rewards(&plain, &course, 1000),
        zero_thrust_rewards(&penalised, &course, 1000),
    );
    assert_eq!(a.len(), b.len());
    assert_eq!(a.last().unwrap().1, Some(EndReason::Crashed));
    for (k, ((ra, _), (rb, _))) in a.iter().zip(&b).enumerate() {
        let want = if k + 1 == a.len() { ra - 7.0 } else { *ra };
        assert_eq!(*rb, want, "step {}", k + 1);
    }
    // Gravity off, zero thrust: the drone drifts up by the idle thrust and times out at step 480.
    let weightless = |p: f64| EnvConfig {
        gravity: [0.0; 3],
        crash_penalty: p,
        ..EnvConfig::quadrotor3d()
    };
    let far = straight_up(4, 100.0);
    let (a, b) = (
        zero_thrust_rewards(&weightless(0.0), &far, 1000),
        zero_thrust_rewards(&weightless(7.0), &far, 1000),
    );
    assert_eq!(a.last().unwrap().1, Some(EndReason::TimeLimit));
    assert_eq!(a, b);
    let bad = EnvConfig {
        crash_penalty: -1.0,
        ..EnvConfig::quadrotor3d()
    };
    let e = err(Quadrotor3d::new(&bad));
    assert!(e.contains("crash_penalty") && e.contains(">= 0"), "{e}");
}

/// `waypoint_bonus = "flat"` (shaping) changes the reward of the step that reaches a waypoint and
/// no other: a zero-thrust fall from rest towards a target 0.9 m below reaches it about 0.5 m
/// before its centre; there the flat bonus exceeds the original's by `50·(1 − exp(−d/r_tol))`,
/// with `d` the distance of the position after that step. The key parses from TOML, and a wrong
/// value names the field.
#[test]
fn flat_waypoint_bonus_changes_only_the_reaching_step() {
    let course = [0.0, -0.9, -1.8, -2.7, -3.6].map(|z| Vec3::new(0.0, 0.0, z));
    let flat = EnvConfig::from_toml_str("env = \"quadrotor3d\"\nwaypoint_bonus = \"flat\"", "test").unwrap();
    assert_eq!(flat.waypoint_bonus, flyonic::env::reward::WaypointBonus::Flat);
    let mut env = Quadrotor3d::new(&flat).unwrap();
    env.reset_with_waypoints(&course).unwrap();
    let mut reach = None;
    for k in 0..1000 {
        let (reached, done) = {
            let s = env.step(&[0.0; 4]).unwrap();
            (s.info.reached_in_step, s.done())
        };
        if reached {
            reach = Some((k, (env.state().x_w - course[1]).norm()));
        }
        if done {
            break;
        }
    }
    let (k_reach, d) = reach.expect("the fall reaches the first target");
    assert!(d < 0.5 && d > 0.4, "reached at {d} m");
    let (a, b) = (
        zero_thrust_rewards(&EnvConfig::quadrotor3d(), &course, 1000),
        zero_thrust_rewards(&flat, &course, 1000),
    );
    assert_eq!(a.len(), b.len());
    for (k, ((ra, ea), (rb, eb))) in a.iter().zip(&b).enumerate() {
        assert_eq!(ea, eb, "step {}", k + 1);
        if k == k_reach {
            let want = 50.0 * (1.0 - (-d / 0.5f64).exp());
            assert!(
                (rb - ra - want).abs() < 1e-9,
                "step {}: {} vs {want}",
                k + 1,
                rb - ra
            );
        } else {
            assert_eq!(ra, rb, "step {}", k + 1);
        }
    }
    let f = EnvConfig::from_toml_str("env = \"office\"\nfinal_lookahead = \"ahead\"", "test")
        .unwrap_err()
        .to_string();
    assert!(f.contains("final_lookahead") && f.contains("straight"), "{f}");
    let e = EnvConfig::from_toml_str("env = \"office\"\nwaypoint_bonus = \"centre\"", "test")
        .unwrap_err()
        .to_string();
    assert!(e.contains("waypoint_bonus") && e.contains("flat"), "{e}");
}

/// `time_penalty` (shaping, off by default) is paid in every step: the free fall of the test above
/// with the penalty 0.25 has every reward 0.25 lower, the same length and the same end. On the
/// vectorised path a NaN action ends the episode with the reward `−time_penalty − crash_penalty`.
/// Negative and NaN values are refused.
#[test]
fn time_penalty_is_paid_in_every_step() {
    let course = straight_up(4, 1.0);
    let penalised = EnvConfig {
        time_penalty: 0.25,
        ..EnvConfig::quadrotor3d()
    };
    let (a, b) = (
        zero_thrust_rewards(&EnvConfig::quadrotor3d(), &course, 1000),
        zero_thrust_rewards(&penalised, &course, 1000),
    );
    assert_eq!(a.len(), b.len());
    assert_eq!(a.last().unwrap().1, Some(EndReason::Crashed));
    for (k, ((ra, ea), (rb, eb))) in a.iter().zip(&b).enumerate() {
        assert_eq!((*rb, eb), (ra - 0.25, ea), "step {}", k + 1);
    }
    let mut env = Quadrotor3d::new(&EnvConfig {
        crash_penalty: 7.0,
        ..penalised
    })
    .unwrap();
    env.reset_with_waypoints(&course).unwrap();
    let s = env.step_lenient(&[f64::NAN; 4]);
    assert_eq!((s.reward, s.end), (-7.25, Some(EndReason::InvalidAction)));
    for bad in [-0.5, f64::NAN] {
        let cfg = EnvConfig {
            time_penalty: bad,
            ..EnvConfig::quadrotor3d()
        };
        let e = err(Quadrotor3d::new(&cfg));
        assert!(e.contains("time_penalty") && e.contains(">= 0"), "{e}");
    }
}

#[test]
fn final_lookahead_straight_reaches_the_env_observation() {
    // N = 2: the first target is the last one, so the reset observation already shows it.
    let course = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 2.0, 2.0),
        Vec3::new(1.0, 9.0, 2.0),
    ];
    let obs = |extra: &str| {
        let cfg =
            EnvConfig::from_toml_str(&format!("env = \"quadrotor3d\"\nnum_waypoints = 2\n{extra}"), "t")
                .unwrap();
        let mut env = Quadrotor3d::new(&cfg).unwrap();
        env.reset_with_waypoints(&course).unwrap().to_vec()
    };
    let (dummy, straight) = (obs(""), obs("final_lookahead = \"straight\""));
    assert_eq!(&dummy[18..21], &[0.0, 7.0, 0.0]);
    assert_eq!(&straight[18..21], &[1.0, 2.0, 2.0]);
    assert_eq!(&dummy[..18], &straight[..18]);
}

/// `velocity_frame = "world"` (improvement): after steps that tilt and turn the drone, entries
/// 9–11 hold `R_W·v_B` of the state, rebuilt here from the observed body axes (entries 3–8) and
/// the body-frame env's `v_B`; every other entry is the body-frame env's, bit for bit; the names
/// say so; vtol2d refuses it, naming the key.
#[test]
fn velocity_frame_world_reaches_the_env_observation() {
    let env = |extra: &str| {
        let cfg = EnvConfig::from_toml_str(&format!("env = \"office\"\n{extra}"), "t").unwrap();
        Quadrotor3d::new(&cfg).unwrap()
    };
    let (mut body, mut world) = (env(""), env("velocity_frame = \"world\""));
    let (b0, w0) = (
        body.reset(&mut env_rng(1, 0)).unwrap().to_vec(),
        world.reset(&mut env_rng(1, 0)).unwrap().to_vec(),
    );
    assert_eq!(b0, w0, "at rest both frames show v = 0");
    // Uneven rotor commands roll, pitch and yaw the drone while it climbs.
    let mut tilted = false;
    for k in 0..12 {
        let a = [2.2 + 0.02 * k as f64, 2.0, 1.9, 2.1];
        let (b, w) = (
            body.step(&a).unwrap().obs.to_vec(),
            world.step(&a).unwrap().obs.to_vec(),
        );
        let col = |o: &[f64], i: usize| Vec3::new(o[i], o[i + 1], o[i + 2]);
        let (bx, bz) = (col(&b, 3), col(&b, 6));
        let r = flyonic::Mat3::from_columns(&[bx, bz.cross(&bx), bz]);
        let v_w = r * col(&b, 9);
        for i in 0..3 {
            assert!(
                (w[9 + i] - v_w[i]).abs() < 1e-12,
                "step {k}: {} vs {}",
                w[9 + i],
                v_w[i]
            );
        }
        assert_eq!((&b[..9], &b[12..]), (&w[..9], &w[12..]), "step {k}");
        tilted |= (v_w - col(&b, 9)).norm() > 1e-3;
    }
    assert!(
        tilted,
        "the steps must turn the drone for the test to see the frame"
    );
    assert_eq!(body.spec().observation_names[9..12], ["v_B.x", "v_B.y", "v_B.z"]);
    assert_eq!(world.spec().observation_names[9..12], ["v_W.x", "v_W.y", "v_W.z"]);
    let both = env("velocity_frame = \"world\"\nlookahead_targets = 3");
    assert_eq!(
        both.spec().observation_names[..2],
        ["after_next.x - next.x", "after_next.y - next.y"]
    );
    assert_eq!(both.spec().observation_names[9], "v_W.x");
    for (text, needle) in [
        ("env = \"vtol2d\"\nvelocity_frame = \"world\"", "3D envs"),
        (
            "env = \"office\"\nvelocity_frame = \"inertial\"",
            "expected `body` or `world`",
        ),
    ] {
        let e = EnvConfig::from_toml_str(text, "t").unwrap_err().to_string();
        assert!(e.contains("velocity_frame") && e.contains(needle), "{e}");
    }
}

/// `lookahead_targets = 3` (improvement): the reset observation's entries 0 and 1 hold the x and y
/// of `w3 − w2`, every other entry is the default's; the names say so; 4, or 3 on vtol2d, is an
/// error naming the key.
#[test]
fn lookahead_targets_three_reaches_the_env_observation() {
    let course = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 2.0, 2.0),
        Vec3::new(1.0, 9.0, 2.0),
        Vec3::new(-3.0, 10.0, 4.0),
        Vec3::new(0.0, 0.0, 9.0),
    ];
    let env = |extra: &str| {
        let cfg = EnvConfig::from_toml_str(
            &format!("env = \"quadrotor3d\"\nnum_waypoints = 4\ninitial.position = [5.0, 6.0, 0.0]\n{extra}"),
            "t",
        )
        .unwrap();
        Quadrotor3d::new(&cfg).unwrap()
    };
    let (mut two, mut three) = (env(""), env("lookahead_targets = 3"));
    let (a, b) = (
        two.reset_with_waypoints(&course).unwrap().to_vec(),
        three.reset_with_waypoints(&course).unwrap().to_vec(),
    );
    assert_eq!(&a[..2], &[5.0, 6.0]);
    assert_eq!(&b[..2], &[-4.0, 1.0]);
    assert_eq!(&a[2..], &b[2..]);
    assert_eq!(two.spec().observation_names[0], "x_W.x");
    assert_eq!(
        three.spec().observation_names[..2],
        ["after_next.x - next.x", "after_next.y - next.y"]
    );
    for (text, needle) in [
        (
            "env = \"office\"\nlookahead_targets = 4",
            "must be 2 (the original) or 3",
        ),
        ("env = \"vtol2d\"\nlookahead_targets = 3", "3D envs"),
    ] {
        let e = EnvConfig::from_toml_str(text, "t").unwrap_err().to_string();
        assert!(e.contains("lookahead_targets") && e.contains(needle), "{e}");
    }
}
