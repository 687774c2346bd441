//! The Crazyflie cascade (`flyonic::control`): each loop, the Euler extraction, the mixing and
//! the yaw wrap against hand derivations, and the PID flying the office track. Every expected
//! number is derived in the comment beside it; none comes from running the code under test.

use flyonic::control::crazyflie_cascade::wrap_yaw_error;
use flyonic::control::euler::euler_zyx;
use flyonic::control::mixing::power_distribution_legacy;
use flyonic::control::tune::{fly_lap, Candidate};
use flyonic::control::{CascadeParams, CrazyflieCascade, Pid, PidGains, PidPreset, RateFeedback};
use flyonic::env::config::EnvConfig;
use flyonic::sim::integrate::RigidBodyState;
use flyonic::{Mat3, Vec3};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

fn assert_close(a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!(close(*x, *y, tol), "{a:?} != {b:?}");
    }
}

#[test]
fn one_pid_two_steps_with_every_term() {
    // kp 2, ki 3, i_limit 10, kd 0.5, kff 0.25; Δt = 0.1.
    let mut pid = Pid::new(PidGains::new(2.0, 3.0, 10.0, 0.5, 0.25));
    // Step 1: e = 1.5 − 0.5 = 1; P = 2; I = 3·(1·0.1) = 0.3; D = 0.5·(1 − 0)/0.1 = 5 (the kick
    // from e_prev = 0); FF = 0.25·1.5 = 0.375; u = 7.675.
    assert!(close(pid.update(1.5, 0.5, 0.1), 7.675, 1e-14));
    assert!(close(pid.integral(), 0.1, 1e-15) && pid.prev_error() == 1.0);
    // Step 2: e = 0.5; P = 1; I = 3·0.15 = 0.45; D = 0.5·(0.5 − 1)/0.1 = −2.5; FF 0.375; u = −0.675.
    assert!(close(pid.update(1.5, 1.0, 0.1), -0.675, 1e-13));
    pid.reset();
    assert_eq!((pid.integral(), pid.prev_error()), (0.0, 0.0));
}

#[test]
fn integral_is_clamped_to_its_limit() {
    // i_limit 0.12: I = 0.1, then min(0.2, 0.12) = 0.12, then 0.12 − 0.3 = −0.18 → −0.12.
    let mut pid = Pid::new(PidGains::new(0.0, 1.0, 0.12, 0.0, 0.0));
    pid.update(1.0, 0.0, 0.1);
    assert!(close(pid.update(1.0, 0.0, 0.1), 0.12, 1e-15));
    assert!(close(pid.update(-3.0, 0.0, 0.1), -0.12, 1e-15));
}

#[test]
fn each_upstream_loop_one_step_from_zero() {
    // e = 0.5, Δt = 0.01, so e·Δt = 0.005 and e/Δt = 50. u = kp·e + ki·e·Δt + kd·e/Δt.
    let p = CascadeParams::upstream();
    let cases = [
        (p.position, 5.0),                        // 10·0.5
        (p.velocity_xy, 12.5 + 0.005),            // 25·0.5 + 1·0.005
        (p.velocity_z, 12.5 + 0.075),             // 25·0.5 + 15·0.005
        (p.attitude_roll_pitch, 3.0 + 0.015),     // 6·0.5 + 3·0.005
        (p.attitude_yaw, 3.0 + 0.005 + 17.5),     // 6·0.5 + 1·0.005 + 0.35·50
        (p.rate_roll_pitch, 125.0 + 2.5 + 125.0), // 250·0.5 + 500·0.005 + 2.5·50
        (p.rate_yaw, 60.0 + 0.0835),              // 120·0.5 + 16.7·0.005
    ];
    for (g, u) in cases {
        assert!(close(Pid::new(g).update(0.5, 0.0, 0.01), u, 1e-14), "{g:?}");
    }
}

fn rot_x(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn rot_y(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rot_z(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

#[test]
fn euler_zyx_round_trips_rz_ry_rx() {
    // RotZYX(θz, θy, θx) = Rz·Ry·Rx; away from |θy| = π/2 the angles come back.
    for &z in &[0.0, 0.3, -2.0, 3.1, -3.1] {
        for &y in &[0.0, 0.7, -1.2, 1.5] {
            for &x in &[0.0, -0.4, 2.5, -3.0] {
                let r = rot_z(z) * rot_y(y) * rot_x(x);
                let [a, b, c] = euler_zyx(&r);
                assert_close(&[a, b, c], &[z, y, x], 1e-12);
            }
        }
    }
    // Exact special cases: identity → 0; Rz(90°) has R21 = 1, R11 = 0 → θz = atan2(1, 0) = π/2.
    assert_eq!(euler_zyx(&Mat3::identity()), [0.0, 0.0, 0.0]);
    let rz90 = Mat3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    assert_eq!(euler_zyx(&rz90)[0], std::f64::consts::FRAC_PI_2);
}

#[test]
fn legacy_mixing_of_pure_axes() {
    // Pure thrust: all four equal T.
    assert_eq!(power_distribution_legacy(0.0, 0.0, 0.0, 40000.0), [40000.0; 4]);
    // Pure roll 1000: r = 500 → (T − r, T − r, T + r, T + r).
    assert_eq!(
        power_distribution_legacy(1000.0, 0.0, 0.0, 0.0),
        [-500.0, -500.0, 500.0, 500.0]
    );
    // Pure pitch 1000: p = −500 → (T + p, T − p, T − p, T + p) = (−500, 500, 500, −500).
    assert_eq!(
        power_distribution_legacy(0.0, 1000.0, 0.0, 0.0),
        [-500.0, 500.0, 500.0, -500.0]
    );
    // Pure yaw 300: (T + y, T − y, T + y, T − y).
    assert_eq!(
        power_distribution_legacy(0.0, 0.0, 300.0, 0.0),
        [300.0, -300.0, 300.0, -300.0]
    );
}

#[test]
fn mixing_signs_match_the_crazyflie_model_torques() {
    // The model's τ = (arm(T3 + T4 − T1 − T2), arm(T2 + T3 − T1 − T4), Q1 + Q3 − Q2 − Q4): positive
    // roll, pitch and yaw outputs must give positive torques about x, y and z.
    let k = flyonic::sim::params::CrazyflieParams::crazyflie().thrust;
    for (axis, cmd) in [
        (0, [2000.0, 0.0, 0.0]),
        (1, [0.0, 2000.0, 0.0]),
        (2, [0.0, 0.0, 2000.0]),
    ] {
        let m = power_distribution_legacy(cmd[0], cmd[1], cmd[2], 37000.0);
        let w = flyonic::sim::model::crazyflie_model(&m, &k);
        for i in 0..3 {
            if i == axis {
                assert!(w.torque_b[i] > 0.0, "axis {axis}: {:?}", w.torque_b);
            } else {
                assert!(w.torque_b[i].abs() < 1e-12, "axis {axis}: {:?}", w.torque_b);
            }
        }
    }
}

#[test]
fn yaw_error_wraps_once_at_180() {
    assert_eq!(wrap_yaw_error(190.0), -170.0);
    assert_eq!(wrap_yaw_error(-190.0), 170.0);
    // ±180 itself is not wrapped (strict comparisons), and the wrap is applied only once.
    assert_eq!(wrap_yaw_error(180.0), 180.0);
    assert_eq!(wrap_yaw_error(-180.0), -180.0);
    assert_eq!(wrap_yaw_error(600.0), 240.0);
}

fn at(x: Vec3, r: Mat3) -> RigidBodyState {
    RigidBodyState::at_rest(x, r)
}

/// The first step of a fresh cascade with `params`.
fn first_step(params: CascadeParams, s: &RigidBodyState, goal: Vec3, dt: f64) -> [f64; 4] {
    CrazyflieCascade::new(params).unwrap().step(s, &goal, dt)
}

#[test]
fn cascade_pitch_chain_two_steps() {
    // Hand derivation, Δt = 0.01, R = I, at rest, set-point 0.01 m ahead in x:
    // v*_x = 10·0.01 = 0.1; θ* = 25·0.1 + 1·(0.1·0.01) = 2.501°;
    // q* = 6·2.501 + 3·(2.501·0.01) = 15.08103 °/s;
    // u_p = 250·e + 500·(e·0.01) + 2.5·e/0.01 = 505·e = 7615.92015 (e = 15.08103);
    // p = −u_p/2 = −3807.960075: motors (T + p, T − p, T − p, T + p) with T = 50000.
    let mut c = CrazyflieCascade::new(CascadeParams::upstream()).unwrap();
    let s = at(Vec3::zeros(), Mat3::identity());
    let goal = Vec3::new(0.01, 0.0, 0.0);
    let m1 = c.step(&s, &goal, 0.01);
    assert_close(
        &m1,
        &[46192.039925, 53807.960075, 53807.960075, 46192.039925],
        1e-12,
    );
    // Step 2, same state: θ* = 2.5 + 0.002 = 2.502; q* = 15.012 + 3·0.05003 = 15.16209;
    // u_p = 250·15.16209 + 500·0.3024312 + 2.5·(15.16209 − 15.08103)/0.01
    //     = 3790.5225 + 151.2156 + 20.265 = 3962.0031; p = −1981.00155.
    let m2 = c.step(&s, &goal, 0.01);
    assert_close(&m2, &[48018.99845, 51981.00155, 51981.00155, 48018.99845], 1e-12);
}

#[test]
fn cascade_thrust_and_rate_loops() {
    // Set-point 0.01 m above: v*_z = 0.1, thrust PID 25·0.1 + 15·0.001 = 2.515 → T = 52515, all four.
    let m = first_step(
        CascadeParams::upstream(),
        &at(Vec3::zeros(), Mat3::identity()),
        Vec3::new(0.0, 0.0, 0.01),
        0.01,
    );
    assert_close(&m, &[52515.0; 4], 1e-12);
    // Rolling at ω_x = 0.1 rad/s, on the set-point: roll-rate e = −0.1 (rad/s against °/s: the
    // upstream unit mix), u_r = 250(−0.1) + 500(−0.001) + 2.5(−10) = −50.5, r = −25.25:
    // (T − r, T − r, T + r, T + r).
    let mut s = at(Vec3::zeros(), Mat3::identity());
    s.omega_b = Vec3::new(0.1, 0.0, 0.0);
    let m = first_step(CascadeParams::upstream(), &s, Vec3::zeros(), 0.01);
    assert_close(&m, &[50025.25, 50025.25, 49974.75, 49974.75], 1e-12);
    // With RateFeedback::Degrees the measured rate is 0.1·180/π = 5.729577951308232 °/s:
    // u_r = −505·5.729577951308232 = −2893.436865410657, r = −1446.7184327053285.
    let mut p = CascadeParams::upstream();
    p.rate_feedback = RateFeedback::Degrees;
    let m = first_step(p, &s, Vec3::zeros(), 0.01);
    let r = 1446.7184327053285;
    assert_close(&m, &[50000.0 + r, 50000.0 + r, 50000.0 - r, 50000.0 - r], 1e-12);
}

#[test]
fn cascade_yaw_wrap_with_a_yaw_set_point() {
    // Δt = 1, ψ* = 179°, ψ = −179° (R = Rz(−179°)): e = 358 → −2; yaw PID 6(−2) + 1(−2) + 0.35(−2)
    // = −14.7 (inside ±20); yaw rate u_y = 120(−14.7) + 16.7(−14.7) = −2009.49:
    // (T + y, T − y, T + y, T − y). Without the wrap, e = 358 would command +20 °/s: the other way.
    let mut p = CascadeParams::upstream();
    p.yaw_setpoint_deg = 179.0;
    let m = first_step(
        p,
        &at(Vec3::zeros(), rot_z((-179.0f64).to_radians())),
        Vec3::zeros(),
        1.0,
    );
    assert_close(&m, &[47990.51, 52009.49, 47990.51, 52009.49], 1e-9);
}

#[test]
fn velocity_limit_clamps_the_body_velocity_set_point() {
    // Notebook preset: position P 1, limit 2 m/s, base 5000. 10 m above: v*_z = 1·10 → 2;
    // thrust PID 25·2 + 15·(2·0.01) = 50.3 → T = 50.3·1000 + 5000 = 55300 on all four.
    let m = first_step(
        CascadeParams::notebook(),
        &at(Vec3::zeros(), Mat3::identity()),
        Vec3::new(0.0, 0.0, 10.0),
        0.01,
    );
    assert_close(&m, &[55300.0; 4], 1e-12);
}

#[test]
fn bad_params_are_errors() {
    let mut p = CascadeParams::upstream();
    p.position.i_limit = -1.0;
    let e = CrazyflieCascade::new(p).unwrap_err().to_string();
    assert!(e.contains("position.i_limit"), "{e}");
    assert!(PidPreset::parse("--controller", "pid-fast").is_err());
    assert!(PidPreset::Upstream.controller(0.0).is_err());
}

#[test]
fn tuned_pid_flies_the_office_track() {
    let office = EnvConfig::office();
    let p = PidPreset::Tuned;
    let lap = fly_lap(
        &office,
        &Candidate {
            params: p.params(),
            lookahead: p.lookahead(),
        },
    )
    .unwrap();
    let t = lap
        .info
        .completion_time
        .expect("the tuned PID completes the office lap");
    // The minimum-time limit of this model on the office track is 2.675 s; the policies take ~3.2 s.
    assert!(t > 2.675 && t < 27.0, "{t}");
}

/// The PID reads the world position from observation entries 0–2, which `lookahead_targets = 3`
/// fills with a segment: such an env is refused, naming the key.
#[test]
fn the_pid_refuses_an_env_that_shows_three_targets() {
    let cfg = flyonic::env::config::EnvConfig::from_toml_str("env = \"office\"\nlookahead_targets = 3", "t")
        .unwrap();
    let e = PidPreset::Tuned.controller_for(&cfg).unwrap_err().to_string();
    assert!(e.contains("lookahead_targets") && e.contains("needs 2"), "{e}");
    assert!(PidPreset::Tuned
        .controller_for(&flyonic::env::config::EnvConfig::office())
        .is_ok());
}

/// The PID reads `v_B` from observation entries 9–11, which `velocity_frame = "world"` fills with
/// `R_W·v_B`: such an env is refused, naming the key.
#[test]
fn the_pid_refuses_an_env_that_shows_the_world_velocity() {
    let cfg =
        flyonic::env::config::EnvConfig::from_toml_str("env = \"office\"\nvelocity_frame = \"world\"", "t")
            .unwrap();
    let e = PidPreset::Tuned.controller_for(&cfg).unwrap_err().to_string();
    assert!(
        e.contains("velocity_frame") && e.contains("needs \"body\""),
        "{e}"
    );
}
