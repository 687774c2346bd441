//! The optional dynamics of docs/environments.md (domain randomisation, observation and action
//! noise, motor lag, action delay): each changes the dynamics as documented (hand derivations in
//! the comments), everything off replays a recorded validation case, seeded draws repeat, and bad
//! tables are errors naming the field.

use flyonic::env::config::EnvConfig;
use flyonic::env::flight::replay_actions;
use flyonic::env::perturb::config::Scales;
use flyonic::env::{env_rng, make_env, Environment, Quadrotor, Quadrotor3d, Vtol2d};
use flyonic::sim::model::rotor_thrust;
use flyonic::sim::params::CrazyflieParams;
use flyonic::Vec3;
use rand::RngCore;
use rand_chacha::ChaCha8Rng;

fn cfg(toml: &str) -> EnvConfig {
    EnvConfig::from_toml_str(toml, "test").unwrap()
}

fn err(toml: &str) -> String {
    EnvConfig::from_toml_str(toml, "test").unwrap_err().to_string()
}

/// A straight climb course: start at the origin, targets 10 m and 20 m up (never reached here).
fn climb() -> Vec<Vec3> {
    (0..4).map(|i| Vec3::new(0.0, 0.0, 10.0 * i as f64)).collect()
}

/// One step from rest at the origin (R = I) under `action`: (v_W, ω_B) after it. (The
/// integrator's `v_W1 = R0·v_B0 + dt·(R0·F_B + m·g)/m` does not depend on the new attitude.)
fn one_step(c: &EnvConfig, action: &[f64]) -> (Vec3, Vec3) {
    let mut env = Quadrotor3d::new(c).unwrap();
    env.reset_on(&climb()).unwrap();
    env.step(action).unwrap();
    let b = env.body();
    (b.r_w * b.v_b, b.omega_b)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

const NO_GRAVITY: &str = "env = \"quadrotor3d\"\ngravity = false\n";

#[test]
fn mass_scale_scales_hover_thrust_and_divides_the_acceleration() {
    // Hover with mass × 1.2: the action of Quadrotor::hover_action for the drawn vehicle gives a
    // total thrust of 1.2 · 0.028 kg · 9.81 m/s² = 0.329616 N, and one step from rest leaves v ≈ 0.
    let c = cfg("env = \"quadrotor3d\"\n[randomize]\nmass = 1.2\n");
    let mut env = Quadrotor3d::new(&c).unwrap();
    env.reset_on(&climb()).unwrap();
    assert_eq!(env.drawn().unwrap().mass, 1.2);
    let q = env.vehicle().clone();
    assert!(close(q.params.body.mass(), 0.028 * 1.2, 1e-15));
    let a = q.hover_action(9.81);
    let total = 4.0 * rotor_thrust(a * 22000.0, &q.params.thrust);
    assert!(close(total, 1.2 * 0.028 * 9.81, 1e-12), "{total}");
    env.step(&[a; 4]).unwrap();
    assert!(env.body().v_b.norm() < 1e-12, "{}", env.body().v_b);
    // Without gravity a fixed action accelerates the heavier body 1/1.2 as much:
    // v_z = dt · 4T(p) / (1.2 m).
    let action = [1.5; 4];
    let (v1, _) = one_step(&cfg(NO_GRAVITY), &action);
    let (v12, _) = one_step(&cfg(&format!("{NO_GRAVITY}[randomize]\nmass = 1.2\n")), &action);
    let t = rotor_thrust(1.5 * 22000.0, &CrazyflieParams::crazyflie().thrust);
    assert!(close(v1.z, 0.025 * 4.0 * t / 0.028, 1e-12));
    assert!(close(v12.z, v1.z / 1.2, 1e-12), "{} vs {}", v12.z, v1.z / 1.2);
}

#[test]
fn gravity_scale_scales_free_fall() {
    // Motors at PWM 0 give the thrust floor c per rotor; one step from rest:
    // v_z = dt · (4c/m − s·9.81), so v_z(s = 1) − v_z(s = 0.5) = −dt · 0.5 · 9.81.
    let base = "env = \"quadrotor3d\"\n";
    let (v1, _) = one_step(&cfg(base), &[0.0; 4]);
    let (vh, _) = one_step(&cfg(&format!("{base}[randomize]\ngravity = 0.5\n")), &[0.0; 4]);
    let c = CrazyflieParams::crazyflie().thrust.c;
    assert!(close(v1.z, 0.025 * (4.0 * c / 0.028 - 9.81), 1e-12));
    assert!(close(vh.z, 0.025 * (4.0 * c / 0.028 - 0.5 * 9.81), 1e-12));
    // The drawn gravity is reported by the env.
    let mut env = Quadrotor3d::new(&cfg(&format!("{base}[randomize]\ngravity = 0.5\n"))).unwrap();
    env.reset_on(&climb()).unwrap();
    assert_eq!(env.gravity(), Vec3::new(0.0, 0.0, -9.81 * 0.5));
}

#[test]
fn inertia_arm_thrust_torque_and_damping_scales_act_as_documented() {
    // From rest ω0 = 0, so damping and gyroscopic terms vanish: ω1 = dt · J⁻¹ τ. A differential
    // action (motors 3, 4 up, 1, 2 down) gives a roll torque arm·(T3 + T4 − T1 − T2), motors 1, 3
    // vs 2, 4 a yaw torque Q1 + Q3 − Q2 − Q4 = κ(T1 + T3 − T2 − T4).
    let roll = [1.6, 1.6, 1.8, 1.8];
    let yaw = [1.8, 1.6, 1.8, 1.6];
    let with = |t: &str| cfg(&format!("{NO_GRAVITY}[randomize]\n{t}\n"));
    let (_, w) = one_step(&cfg(NO_GRAVITY), &roll);
    // Inertia × 2: half the angular acceleration.
    let (_, wi) = one_step(&with("inertia = 2.0"), &roll);
    assert!((wi - w * 0.5).norm() <= 1e-12 * w.norm(), "{wi} vs {w}");
    // Arm × 1.5: 1.5 × the roll torque, the same yaw.
    let (_, wa) = one_step(&with("arm = 1.5"), &roll);
    let (_, wy) = one_step(&cfg(NO_GRAVITY), &yaw);
    let (_, wq) = one_step(&with("rotor_torque = 0.5"), &yaw);
    // With J not diagonal, each torque component moves every rate: compare J·ω (= dt·τ).
    let j = *CrazyflieParams::crazyflie().body.inertia();
    let (tau, tau_a) = (j * w, j * wa);
    assert!(close(tau_a.x, 1.5 * tau.x, 1e-9), "{tau} {tau_a}");
    // Rotor torque × 0.5: half the yaw torque.
    let (ty, tq) = (j * wy, j * wq);
    assert!(close(tq.z, 0.5 * ty.z, 1e-9), "{ty} {tq}");
    // Thrust × 0.9: 0.9 × the climb and the torques.
    let (v, w) = one_step(&cfg(NO_GRAVITY), &roll);
    let (vt, wt) = one_step(&with("thrust = 0.9"), &roll);
    assert!(close(vt.z, 0.9 * v.z, 1e-12) && (wt - w * 0.9).norm() <= 1e-12 * w.norm());
    // Damping × 3, from ω0 = (5, 0, 0) rad/s with a balanced action: the damping torque
    // D ω0² = 1e-8 · 25 grows threefold, so ω1(3) − ω1(1) = −dt · J⁻¹ · (2 · 25e-8, 0, 0).
    let spin = "[initial]\nomega_b = [5.0, 0.0, 0.0]\n";
    let (_, d1) = one_step(&cfg(&format!("{NO_GRAVITY}{spin}")), &[1.7; 4]);
    let (_, d3) = one_step(
        &cfg(&format!(
            "{NO_GRAVITY}{spin}[randomize]\nrotation_damping = 3.0\n"
        )),
        &[1.7; 4],
    );
    let want = CrazyflieParams::crazyflie().body.inertia_inv() * Vec3::new(-0.025 * 2.0 * 25e-8, 0.0, 0.0);
    assert!(
        (d3 - d1 - want).norm() <= 1e-9 * want.norm(),
        "{} vs {want}",
        d3 - d1
    );
}

#[test]
fn vtol2d_takes_the_planar_parameters_and_refuses_the_others() {
    // Mass × 1.25 without gravity: a balanced thrust f per rotor accelerates along x_B (world
    // +z, nose up) by 2f / (1.25 m) (kl3 = kd3 = 0: no thrust-dependent aerodynamics at rest).
    let step = |t: &str| {
        let mut env = Vtol2d::new(&cfg(&format!("env = \"vtol2d\"\ngravity = false\n{t}"))).unwrap();
        env.reset_on(&[
            Vec3::zeros(),
            Vec3::new(0.0, 0.0, 10.0),
            Vec3::new(0.0, 0.0, 20.0),
        ])
        .unwrap();
        env.step(&[0.6, 0.6]).unwrap();
        env.body().v_b.x
    };
    assert!(close(step(""), 0.025 * 1.2 / 0.150, 1e-12));
    assert!(close(
        step("[randomize]\nmass = 1.25\n"),
        0.025 * 1.2 / (1.25 * 0.150),
        1e-12
    ));
    assert!(close(
        step("[randomize]\nthrust = 0.5\n"),
        0.025 * 0.6 / 0.150,
        1e-12
    ));
    for (key, why) in [
        ("[randomize]\nrotor_torque = 1.1\n", "randomize.rotor_torque"),
        (
            "[randomize]\nrotation_damping = 1.1\n",
            "randomize.rotation_damping",
        ),
        (
            "[motor]\ntime_constant = 0.05\nacts_on = \"pwm\"\n",
            "motor.acts_on",
        ),
        ("[motor]\n", "motor.time_constant"),
    ] {
        let e = err(&format!("env = \"vtol2d\"\n{key}"));
        assert!(e.contains(why), "{key}: {e}");
    }
}

#[test]
fn motor_lag_step_response_is_one_minus_exp() {
    // Gravity off: the motors start at the target of the hover action for g = 0, PWM 0, i.e. the
    // thrust floor c. Under a constant action a the thrust state is
    // m(t) = T_u + (c − T_u)·exp(−t/τ), T_u = T(22000 a): (m − c)/(T_u − c) = 1 − exp(−t/τ),
    // and the climb rate is the integral of the exact mean thrust,
    // v_z(t) = (4/m)·[T_u t − (T_u − c) τ (1 − exp(−t/τ))].
    let tau = 0.05;
    let c = cfg(&format!("{NO_GRAVITY}[motor]\ntime_constant = {tau}\n"));
    let mut env = Quadrotor3d::new(&c).unwrap();
    env.reset_on(&climb()).unwrap();
    let k = CrazyflieParams::crazyflie().thrust;
    let (floor, tu) = (k.c, rotor_thrust(1.9 * 22000.0, &k));
    assert_eq!(env.motor_state().unwrap(), [floor; 4]);
    for step in 1..=20 {
        env.step(&[1.9; 4]).unwrap();
        let t = step as f64 * 0.025;
        let m = env.motor_state().unwrap()[0];
        assert!(
            close((m - floor) / (tu - floor), 1.0 - (-t / tau).exp(), 1e-12),
            "step {step}"
        );
        let v = 4.0 / 0.028 * (tu * t - (tu - floor) * tau * (1.0 - (-t / tau).exp()));
        assert!(
            close(env.body().v_b.z, v, 1e-11),
            "step {step}: {} vs {v}",
            env.body().v_b.z
        );
    }
    // Without a value the Crazyflie literature default applies (docs/environments.md).
    let d = cfg("env = \"quadrotor3d\"\n[motor]\n");
    assert_eq!(d.motor.unwrap().time_constants(4), vec![0.06; 4]);
    // On PWM: the lagged PWM goes through the thrust polynomial; PWM follows 1 − exp too.
    let c = cfg(&format!(
        "{NO_GRAVITY}[motor]\ntime_constant = {tau}\nacts_on = \"pwm\"\n"
    ));
    let mut env = Quadrotor3d::new(&c).unwrap();
    env.reset_on(&climb()).unwrap();
    env.step(&[1.0; 4]).unwrap();
    let p = env.motor_state().unwrap()[0];
    assert!(close(p, 22000.0 * (1.0 - (-0.025 / tau).exp()), 1e-12));
}

#[test]
fn a_k_step_delay_shifts_the_applied_actions_by_k_steps() {
    // Delayed by 3, actions a_0, a_1, … act as an undelayed rollout of h, h, h, a_0, a_1, … with
    // h the nominal hover action; the states agree bit for bit.
    let base = "env = \"quadrotor3d\"\n";
    let h = Quadrotor {
        params: CrazyflieParams::crazyflie(),
    }
    .hover_action(9.81);
    let actions: Vec<[f64; 4]> = (0..200)
        .map(|i| {
            let d = (i % 7) as f64 * 0.002;
            [h + d, h - d, h + 0.001, h - 0.001]
        })
        .collect();
    let mut delayed = Quadrotor3d::new(&cfg(&format!("{base}[delay]\nsteps = 3\n"))).unwrap();
    let mut plain = Quadrotor3d::new(&cfg(base)).unwrap();
    delayed.reset_on(&climb()).unwrap();
    plain.reset_on(&climb()).unwrap();
    let mut steps = 0;
    for (i, a) in actions.iter().enumerate() {
        let done = delayed.step(a).unwrap().done();
        assert_eq!(
            plain
                .step(&if i < 3 { [h; 4] } else { actions[i - 3] })
                .unwrap()
                .done(),
            done
        );
        assert_eq!(delayed.body(), plain.body(), "step {i}");
        steps += 1;
        if done {
            break;
        }
    }
    assert!(steps > 50, "{steps}");
    // [delay] without steps is one step.
    assert_eq!(cfg(&format!("{base}[delay]\n")).delay.unwrap().steps, 1);
}

/// The recorded hand-derived validation case `id` of `validation/FILE`: (params, waypoints,
/// actions, expected observations, expected rewards).
type Case = (
    serde_json::Value,
    Vec<Vec3>,
    Vec<Vec<f64>>,
    Vec<Vec<f64>>,
    Vec<f64>,
);

fn validation_case(file: &str, id: &str) -> Case {
    let path = format!("{}/validation/{file}", env!("CARGO_MANIFEST_DIR"));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let c = v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap();
    let f = |x: &serde_json::Value| x.as_f64().unwrap();
    let rows = |x: &serde_json::Value| -> Vec<Vec<f64>> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_array().unwrap().iter().map(f).collect())
            .collect()
    };
    let points = rows(&c["input"]["waypoints"])
        .iter()
        .map(|p| Vec3::new(p[0], p[1], p[2]))
        .collect();
    (
        c["params"].clone(),
        points,
        rows(&c["input"]["actions"]),
        rows(&c["expected"]["observations"]),
        c["expected"]["rewards"]
            .as_array()
            .unwrap()
            .iter()
            .map(f)
            .collect(),
    )
}

#[test]
fn with_every_option_off_or_nominal_a_recorded_validation_case_replays() {
    let (params, points, actions, obs, rewards) =
        validation_case("rollout_climb_bonus.json", "quad3d-climb-success-keep");
    assert_eq!(params["env"], "quadrotor3d");
    // Explicitly off: empty [randomize], zero noise. Nominal: every scale fixed at 1 and a delay
    // line absent — this runs the optional-dynamics step path with nominal values.
    let off =
        "env = \"quadrotor3d\"\nnext_next_after_last = \"keep\"\n[randomize]\n[noise]\nposition = 0.0\n";
    let nominal = "env = \"quadrotor3d\"\nnext_next_after_last = \"keep\"\n[randomize]\nmass = 1.0\n\
                   inertia = 1.0\nthrust = { uniform = [1.0, 1.0] }\narm = 1.0\nrotor_torque = 1.0\n\
                   rotation_damping = 1.0\ngravity = 1.0\n";
    let mut rng = env_rng(0, 0);
    let default = replay_actions(
        make_env(&EnvConfig::quadrotor3d()).unwrap().as_mut(),
        Some(&points),
        &mut rng,
        &actions,
    )
    .unwrap();
    for text in [off, nominal] {
        let mut env = make_env(&cfg(text)).unwrap();
        let rec = replay_actions(env.as_mut(), Some(&points), &mut rng, &actions).unwrap();
        // The recorded values, at the case format's rollout tolerance (rtol 1e-9, atol 1e-12) …
        assert_eq!(rec.observations.len(), obs.len());
        for (got, want) in rec.observations.iter().flatten().zip(obs.iter().flatten()) {
            assert!(
                (got - want).abs() <= 1e-12 + 1e-9 * want.abs(),
                "{text}: {got} vs {want}"
            );
        }
        for (got, want) in rec.rewards.iter().zip(&rewards) {
            assert!(
                (got - want).abs() <= 1e-12 + 1e-9 * want.abs(),
                "{text}: {got} vs {want}"
            );
        }
        // … and bit for bit what the default config flies.
        assert_eq!(rec, default, "{text}");
    }
}

#[test]
fn seeded_draws_repeat_and_without_randomisation_nothing_extra_is_drawn() {
    let plain = EnvConfig::quadrotor3d();
    let rand = cfg(
        "env = \"quadrotor3d\"\n[randomize]\nmass = { uniform = [0.8, 1.2] }\n\
                    thrust = { normal = [1.0, 0.05] }\n",
    );
    let noisy = cfg("env = \"quadrotor3d\"\n[noise]\nposition = 0.01\n");
    let off = cfg("env = \"quadrotor3d\"\n[randomize]\n[noise]\n");
    let reset = |c: &EnvConfig, rng: &mut ChaCha8Rng| {
        let mut env = Quadrotor3d::new(c).unwrap();
        env.reset(rng).unwrap();
        (env.course().points().to_vec(), env.drawn())
    };
    let mut r0 = env_rng(11, 2);
    let (course0, none) = reset(&plain, &mut r0);
    assert_eq!(none, None);
    // Off: the same course and the stream exactly where the default leaves it.
    let mut r = env_rng(11, 2);
    assert_eq!(reset(&off, &mut r), (course0.clone(), None));
    assert_eq!(r, r0);
    // Randomised: the same first course (the draws come after it), then one draw for the uniform
    // mass and two for the normal thrust.
    let mut r = env_rng(11, 2);
    let (course, drawn) = reset(&rand, &mut r);
    assert_eq!(course, course0);
    let mut expect = r0.clone();
    for _ in 0..3 {
        expect.next_u64();
    }
    assert_eq!(r, expect);
    let s = drawn.unwrap();
    assert!((0.8..1.2).contains(&s.mass) && (0.85..=1.15).contains(&s.thrust));
    assert_eq!((s.inertia, s.arm, s.gravity), (1.0, 1.0, 1.0));
    // Noise: one draw to seed the noise stream.
    let mut r = env_rng(11, 2);
    reset(&noisy, &mut r);
    let mut expect = r0.clone();
    expect.next_u64();
    assert_eq!(r, expect);
    // Repeatable: the same seed draws the same scales, episode after episode; they vary.
    let draws = |seed: u64| -> Vec<Scales> {
        let mut env = Quadrotor3d::new(&rand).unwrap();
        let mut rng = env_rng(seed, 0);
        (0..5)
            .map(|_| {
                env.reset(&mut rng).unwrap();
                env.drawn().unwrap()
            })
            .collect()
    };
    assert_eq!(draws(5), draws(5));
    assert_ne!(draws(5), draws(6));
    assert!(draws(5).windows(2).all(|w| w[0] != w[1]));
}

#[test]
fn observation_noise_leaves_the_flight_alone_and_is_consistent() {
    // The same actions: identical states and rewards; the observation differs, and the position
    // noise cancels in x + (w − x).
    let noisy =
        cfg("env = \"quadrotor3d\"\n[noise]\nposition = 0.1\nvelocity = 0.1\nattitude = 0.01\nrate = 0.1\n");
    let mut a = Quadrotor3d::new(&EnvConfig::quadrotor3d()).unwrap();
    let mut b = Quadrotor3d::new(&noisy).unwrap();
    a.reset(&mut env_rng(3, 0)).unwrap();
    b.reset(&mut env_rng(3, 0)).unwrap();
    let mut diffs = Vec::new();
    for _ in 0..30 {
        let (ra, oa) = {
            let s = a.step(&[1.7; 4]).unwrap();
            (s.reward, s.obs.to_vec())
        };
        let s = b.step(&[1.7; 4]).unwrap();
        assert_eq!(ra, s.reward);
        for i in 0..3 {
            assert!((s.obs[i] + s.obs[15 + i] - (oa[i] + oa[15 + i])).abs() < 1e-12);
        }
        diffs.extend(s.obs[..15].iter().zip(&oa[..15]).map(|(x, y)| x - y));
        assert_eq!(a.body(), b.body());
    }
    // Position entries: 90 draws of N(0, 0.1²); their RMS is 0.1 to within ±30 %.
    let pos: Vec<f64> = diffs.chunks(15).flat_map(|c| c[..3].to_vec()).collect();
    let rms = (pos.iter().map(|x| x * x).sum::<f64>() / pos.len() as f64).sqrt();
    assert!((0.07..0.13).contains(&rms), "{rms}");
}

#[test]
fn action_noise_is_seeded_and_zero_noise_changes_nothing() {
    let roll = |c: &EnvConfig, seed: u64| {
        let mut env = Quadrotor3d::new(c).unwrap();
        env.reset(&mut env_rng(seed, 0)).unwrap();
        for _ in 0..20 {
            env.step(&[1.7; 4]).unwrap();
        }
        *env.body()
    };
    let noisy = cfg("env = \"quadrotor3d\"\n[noise]\naction = 0.05\n");
    let zero = cfg("env = \"quadrotor3d\"\n[noise]\naction = 0.0\n");
    assert_eq!(roll(&noisy, 1), roll(&noisy, 1));
    assert_ne!(roll(&noisy, 1), roll(&noisy, 2));
    assert_ne!(roll(&noisy, 1), roll(&EnvConfig::quadrotor3d(), 1));
    assert_eq!(roll(&zero, 1), roll(&EnvConfig::quadrotor3d(), 1));
}

#[test]
fn bad_tables_name_the_field() {
    let q = "env = \"quadrotor3d\"\n";
    for (text, needle) in [
        (
            "[randomize]\nmass = { uniform = [1.2, 0.8] }\n",
            "randomize.mass.uniform",
        ),
        (
            "[randomize]\nthrust = { normal = [1.0, -0.1] }\n",
            "randomize.thrust.normal[1]",
        ),
        ("[randomize]\nmass = 0.0\n", "randomize.mass"),
        ("[randomize]\nmass = -1.0\n", "must be > 0"),
        (
            "[randomize]\ninertia = { normal = [1.0, 0.5] }\n",
            "randomize.inertia.normal",
        ),
        ("[randomize]\ngravity = { uniform = [0.5, 20.0] }\n", "<= 10"),
        (
            "[randomize]\nmass = { beta = [1.0, 2.0] }\n",
            "uniform = [lo, hi]",
        ),
        ("[randomize]\nwingspan = 1.0\n", "wingspan"),
        ("[noise]\nposition = -0.1\n", "noise.position"),
        ("[noise]\nrate = nan\n", "noise.rate"),
        ("[motor]\ntime_constant = 0.0\n", "motor.time_constant[0]"),
        ("[motor]\ntime_constant = [0.05, 0.05]\n", "one per rotor (4"),
        ("[motor]\nacts_on = \"rpm\"\n", "rpm"),
        (
            "[delay]\nsteps = 1.5\n",
            "delay.steps = 1.5: must be a whole number",
        ),
        ("[delay]\nsteps = 0\n", "delay.steps = 0"),
        ("[delay]\nsteps = \"two\"\n", "delay.steps must be a whole number"),
    ] {
        let e = err(&format!("{q}{text}"));
        assert!(e.contains(needle), "{text}: {e}");
    }
    // The ranges that are fine.
    cfg(&format!(
        "{q}[randomize]\nrotation_damping = 0.0\ngravity = {{ uniform = [0.0, 2.0] }}\n"
    ));
    cfg(&format!(
        "{q}[motor]\ntime_constant = [0.05, 0.06, 0.07, 0.08]\n[delay]\nsteps = 2.0\n"
    ));
}

#[test]
fn a_randomised_episode_with_motor_and_delay_resumes_bit_for_bit() {
    use flyonic::env::{VecEnv, VecEnvironment};
    let c = cfg(
        "env = \"quadrotor3d\"\n[randomize]\nmass = { uniform = [0.8, 1.2] }\n\
                 [noise]\naction = 0.01\nposition = 0.01\n[motor]\n[delay]\nsteps = 2\n",
    );
    let run = |env: &mut VecEnv<Quadrotor>, steps: usize, obs: &mut Vec<f64>| {
        let (mut r, mut d, mut t) = (vec![0.0; 2], vec![false; 2], vec![false; 2]);
        for i in 0..steps {
            let a = 1.69 + 0.01 * (i % 3) as f64;
            env.step(&[a; 8], obs, &mut r, &mut d, &mut t);
        }
    };
    let mut a = VecEnv::<Quadrotor>::new(&c, 2, 4, 1).unwrap();
    let mut obs = vec![0.0; 42];
    a.reset_all(&mut obs);
    run(&mut a, 150, &mut obs);
    let saved = a.save_state().unwrap();
    let mut b = VecEnv::<Quadrotor>::new(&c, 2, 4, 1).unwrap();
    b.reset_all(&mut vec![0.0; 42]);
    b.load_state(&saved).unwrap();
    let mut obs_b = obs.clone();
    run(&mut a, 300, &mut obs);
    run(&mut b, 300, &mut obs_b);
    assert_eq!(obs, obs_b);
    // A state saved without the options does not load into an env with them.
    let mut plain = VecEnv::<Quadrotor>::new(&EnvConfig::quadrotor3d(), 2, 4, 1).unwrap();
    plain.reset_all(&mut vec![0.0; 42]);
    let e = b
        .load_state(&plain.save_state().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("actuation"), "{e}");
}

#[test]
fn the_tables_round_trip_through_toml_and_the_defaults_write_none_of_them() {
    let text = "env = \"quadrotor3d\"\n[randomize]\nmass = { uniform = [0.8, 1.2] }\n\
                inertia = { normal = [1.0, 0.05] }\ngravity = 1.0\n[noise]\nrate = 0.02\n\
                [motor]\ntime_constant = [0.05, 0.06, 0.07, 0.08]\nacts_on = \"pwm\"\n[delay]\nsteps = 3\n";
    let c = cfg(text);
    let back = cfg(&c.to_toml_string().unwrap());
    assert_eq!(back, c);
    // The faithful defaults serialise exactly as before the options existed: no new keys.
    for kind in ["quadrotor3d", "vtol2d", "office"] {
        let t = cfg(&format!("env = \"{kind}\"\n")).to_toml_string().unwrap();
        for key in ["randomize", "noise", "motor", "delay"] {
            assert!(!t.contains(key), "{kind}: {key} in\n{t}");
        }
    }
}
