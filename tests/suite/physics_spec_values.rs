//! Physics checked against worked values of docs/models.md, docs/integrators.md and validation/README.md.
//! Sources are given per test; none of these numbers was produced by this crate.

use approx::assert_relative_eq;
use flyonic::sim::integrate::{rigid_body_simple, RigidBodyState, SimpleOptions};
use flyonic::sim::model::{crazyflie_model, vtol_model};
use flyonic::sim::params::{CrazyflieParams, VtolParams};
use flyonic::sim::path::{calculate_progress, path_progress};
use flyonic::{Mat3, Vec3};

/// docs/integrators.md, "A worked number" (an f64 hand transcription, not Julia output):
/// one Crazyflie step from rest, R = I, Δt = 0.025, actions (0.30, 0.25, 0.25, 0.25)·22000.
#[test]
fn crazyflie_step_from_rest_matches_spec_derivation() {
    let p = CrazyflieParams::crazyflie();
    let pwm = [0.30 * 22000.0, 0.25 * 22000.0, 0.25 * 22000.0, 0.25 * 22000.0];
    let w = crazyflie_model(&pwm, &p.thrust);
    assert_relative_eq!(w.torque_b.x, -7.0971928225e-05, max_relative = 1e-10);
    assert_relative_eq!(w.torque_b.y, -7.0971928225e-05, max_relative = 1e-10);
    assert_relative_eq!(w.torque_b.z, 8.466315128766e-06, max_relative = 1e-10);
    assert_relative_eq!(w.force_b.z, 0.0289088455145, max_relative = 1e-10);

    let s0 = RigidBodyState::at_rest(Vec3::zeros(), Mat3::identity());
    let s1 = rigid_body_simple(&w, &s0, 0.025, &p.body, &SimpleOptions::default());
    assert_relative_eq!(s1.omega_b.x, -0.1025942576566728, max_relative = 1e-12);
    assert_relative_eq!(s1.omega_b.y, -0.10315094268340558, max_relative = 1e-12);
    assert_relative_eq!(s1.omega_b.z, 0.01609755291300164, max_relative = 1e-12);
    assert_relative_eq!(s1.x_w.z, -0.00548596326976563, max_relative = 1e-12);
    assert_relative_eq!(s1.v_b.z, -0.21943816793370893, max_relative = 1e-12);
    assert_relative_eq!(s1.v_b.x, -2.8291e-4, max_relative = 1e-4);
    assert_relative_eq!(s1.v_b.y, 2.8144e-4, max_relative = 1e-4);

    let off = SimpleOptions {
        gravity_w: Vec3::zeros(),
        ..SimpleOptions::default()
    };
    let s1 = rigid_body_simple(&w, &s0, 0.025, &p.body, &off);
    assert_relative_eq!(s1.x_w.z, 0.00064528673023438, max_relative = 1e-12);
}

/// docs/models.md, Useful closed forms: with v_z = 0 and δ = 0, τ_3 = (f_r − f_l)(2 b_yaw/(ρ A_d) − l).
#[test]
fn tailsitter_yaw_closed_form() {
    let p = VtolParams::eth_vtol();
    for &(fr, fl, vx) in &[(0.9, 0.4, 0.0), (0.3, 1.1, 4.0), (1.2, 0.1, 12.5)] {
        let w = vtol_model(&Vec3::new(vx, 0.0, 0.0), &[fr, fl, 0.0, 0.0], &p);
        let want = (fr - fl) * (2.0 * 4.12e-6 / (1.2 * 0.0133) - 0.14);
        assert_relative_eq!(w.torque_b.z, want, max_relative = 1e-12);
    }
}

/// docs/paths.md and validation/README.md: recorded Julia output of trajectory_progress.ipynb cell 6.
#[test]
fn calculate_progress_recorded_julia_example() {
    let pts = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(5.918893392910466, 0.0, 2.276704909732835),
        Vec3::new(10.512488076821521, 0.0, 9.214210390293555),
        Vec3::new(15.81883218564874, 0.0, 13.374694404403403),
    ];
    let p = calculate_progress(&pts, &Vec3::new(12.0, 0.0, 8.0));
    assert_eq!(p.segment + 1, 3);
    assert_relative_eq!(p.projected.x, 10.844118830662813, max_relative = 1e-14);
    assert_eq!(p.projected.y, 0.0);
    assert_relative_eq!(p.projected.z, 9.474228289933471, max_relative = 1e-14);
    assert!(path_progress(&pts, &p) > 0.0);
}
