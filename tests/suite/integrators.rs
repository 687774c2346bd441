//! Integrator invariants: rotations stay rotations, quaternion conventions match the rotation
//! matrix of docs/frames.md, and the options do what they say.

use approx::assert_relative_eq;
use flyonic::sim::integrate::{
    rigid_body_quaternion, rigid_body_simple, rotation_damping_torque, QuaternionOptions, QuaternionState,
    RigidBodyState, SimpleOptions,
};
use flyonic::sim::model::Wrench;
use flyonic::sim::params::CrazyflieParams;
use flyonic::sim::rotation::{orthonormality_error, rot_x, rot_y, rot_z, Quaternion};
use flyonic::{Mat3, Vec3};

#[test]
fn quaternion_rotation_matches_rotation_matrix() {
    let q = Quaternion::from_array([0.3, -0.5, 0.7, 0.2]).normalized();
    let v = Vec3::new(1.0, -2.0, 0.5);
    let r = q.to_rotation_matrix();
    assert_relative_eq!(q.rotate(&v), r * v, epsilon = 1e-14);
    assert_relative_eq!(q.inverse_rotate(&v), r.transpose() * v, epsilon = 1e-14);
    assert_relative_eq!(q.inverse_rotate(&q.rotate(&v)), v, epsilon = 1e-14);
}

#[test]
fn elementary_rotations_compose_to_the_2d_start_attitude() {
    // docs/environments.md, The 2D restriction: RotZ(−π/2)·RotY(−π/2)·RotX(π) ≈ [0 −1 0; 0 0 −1; 1 0 0].
    let r = rot_z(-std::f64::consts::FRAC_PI_2)
        * rot_y(-std::f64::consts::FRAC_PI_2)
        * rot_x(std::f64::consts::PI);
    let want = Mat3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0);
    assert_relative_eq!(r, want, epsilon = 1e-15);
}

#[test]
fn rotation_stays_orthonormal_and_option_removes_drift() {
    let p = CrazyflieParams::crazyflie();
    let w = Wrench {
        torque_b: Vec3::new(2e-6, -1e-6, 3e-7),
        force_b: Vec3::new(0.0, 0.0, 0.3),
    };
    let start = RigidBodyState::at_rest(Vec3::zeros(), Mat3::identity());
    let (mut plain, mut fixed) = (start, start);
    let ortho = SimpleOptions {
        orthonormalize: true,
        ..SimpleOptions::default()
    };
    for _ in 0..400 {
        plain = rigid_body_simple(&w, &plain, 0.025, &p.body, &SimpleOptions::default());
        fixed = rigid_body_simple(&w, &fixed, 0.025, &p.body, &ortho);
    }
    // Rodrigues' formula is exact up to round-off, so the drift is tiny but non-zero.
    assert!(
        orthonormality_error(&plain.r_w) < 1e-10,
        "{}",
        orthonormality_error(&plain.r_w)
    );
    assert!(
        orthonormality_error(&fixed.r_w) < 1e-14,
        "{}",
        orthonormality_error(&fixed.r_w)
    );
}

#[test]
fn quaternion_step_at_rest_is_free_fall_in_body_frame() {
    // Q = rotation about z by 90°: gravity (0, 0, −9.81) stays along −z_B, so with no force
    // v_B1 = (0, 0, −9.81·Δt) and x1 = v_W1·Δt.
    let p = CrazyflieParams::crazyflie();
    let h = std::f64::consts::FRAC_PI_4;
    let s = QuaternionState {
        x_w: Vec3::zeros(),
        v_b: Vec3::zeros(),
        q_w: Quaternion::from_array([h.cos(), 0.0, 0.0, h.sin()]),
        omega_b: Vec3::zeros(),
        t: 0.0,
    };
    let s1 = rigid_body_quaternion(
        &Wrench::default(),
        &s,
        0.01,
        &p.body,
        &QuaternionOptions::default(),
    );
    assert_relative_eq!(s1.v_b, Vec3::new(0.0, 0.0, -9.81 * 0.01), epsilon = 1e-15);
    assert_relative_eq!(s1.x_w, Vec3::new(0.0, 0.0, -9.81 * 0.01 * 0.01), epsilon = 1e-15);
    assert_eq!(s1.q_w, s.q_w, "ω0 = 0 leaves Q unchanged");
    assert_eq!(s1.t, 0.01);
}

#[test]
fn quaternion_renormalize_option_keeps_unit_length() {
    let p = CrazyflieParams::crazyflie();
    let mut a = QuaternionState {
        x_w: Vec3::zeros(),
        v_b: Vec3::zeros(),
        q_w: Quaternion::from_array([1.0, 0.0, 0.0, 0.0]),
        omega_b: Vec3::new(3.0, -2.0, 1.0),
        t: 0.0,
    };
    let mut b = a;
    let renorm = QuaternionOptions {
        renormalize: true,
        ..QuaternionOptions::default()
    };
    for _ in 0..100 {
        a = rigid_body_quaternion(
            &Wrench::default(),
            &a,
            0.025,
            &p.body,
            &QuaternionOptions::default(),
        );
        b = rigid_body_quaternion(&Wrench::default(), &b, 0.025, &p.body, &renorm);
    }
    // Explicit Euler on the quaternion grows |Q| (quirk kept by default).
    assert!(a.q_w.norm() > 1.01, "{}", a.q_w.norm());
    assert_relative_eq!(b.q_w.norm(), 1.0, epsilon = 1e-14);
}

/// Julia's `sign` (−1, ±0, +1), unlike `f64::signum`.
fn julia_sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

#[test]
fn damping_equals_sign_times_square_bit_for_bit() {
    let d = Vec3::new(1e-8, 3.0, 0.7);
    for &w in &[0.0, -0.0, 1.5, -1.5, 1e-200, -3.3e7, 0.1, -0.30000000000000004] {
        let omega = Vec3::new(w, -w, w * 0.5);
        let got = rotation_damping_torque(&omega, &d);
        for i in 0..3 {
            let want = julia_sign(omega[i]) * (omega[i] * omega[i]) * d[i];
            assert_eq!(got[i].to_bits(), want.to_bits(), "ω = {}", omega[i]);
        }
    }
}
