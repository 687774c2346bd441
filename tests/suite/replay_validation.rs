//! Replays every `validation/*.json` file through the library, and checks the recorded
//! Julia times and the multi-step closed forms that a single-call case file cannot hold.
//!
//! The expected values of validation/ were not produced by this crate (see validation/README.md);
//! the closed forms below are derived in the comments.

use flyonic::parity::cases::{self, CaseFile, FailureKind, Report};
use flyonic::sim::integrate::{rigid_body_simple, RigidBodyState, SimpleOptions};
use flyonic::sim::model::{crazyflie_model, Wrench};
use flyonic::sim::params::{CrazyflieParams, VtolParams};
use flyonic::{Mat3, Vec3};
use std::path::PathBuf;

fn validation_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("validation");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("validation/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_validation_file_replays() {
    let files = validation_files();
    assert!(files.len() >= 6, "validation/ holds {} files", files.len());
    let mut report = Report::new();
    for path in &files {
        let file = CaseFile::read(path).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            file.source.as_deref().is_some_and(|s| !s.is_empty()),
            "{}: every validation file must say where its values came from",
            path.display()
        );
        for case in &file.cases {
            assert!(
                case.expected.is_some(),
                "{}: case '{}' has no expected",
                path.display(),
                case.id
            );
        }
        cases::replay(&file, &path.display().to_string(), &mut report).unwrap_or_else(|e| panic!("{e}"));
    }
    assert!(report.passed(false), "\n{}", report.table(false));
    assert!(report.cases() >= 28, "{} cases", report.cases());
    // Every single-call function is covered by at least one independent value (rollout reference
    // files are added with the environments).
    for f in cases::Function::ALL {
        if f.is_supported() && f != cases::Function::EnvRollout {
            assert!(
                report.rows.iter().any(|r| r.fn_name == f.name()),
                "no validation case for {f}"
            );
        }
    }
}

/// A perturbed expected value must be caught and named.
#[test]
fn replay_flags_a_perturbed_validation_value() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("validation/hand_calculate_progress.json");
    let mut file = CaseFile::read(&path).unwrap();
    let expected = file.cases[0].expected.as_mut().unwrap();
    // progress 5 → 5·(1 + 1e-11): outside rtol 1e-12.
    expected.insert("progress".into(), serde_json::json!(5.0 * (1.0 + 1e-11)));
    let mut report = Report::new();
    cases::replay(&file, "perturbed", &mut report).unwrap();
    assert!(!report.passed(false));
    match &report.failures[0].kind {
        FailureKind::Mismatch { field, .. } => assert_eq!(field, "progress"),
        other => panic!("{other:?}"),
    }
    assert!(report.table(false).contains("case 'middle-segment'"));
}

/// validation/README.md item 1: the office best-completion times printed by Julia are f64 sums of k additions
/// of Δt = 0.025 (`t1 = t0 + Δt` once per step). Stepping `rigid_body_simple` k times from t = 0
/// must give the printed value bit for bit, e.g. 8.30000000000005 after 332 steps.
#[test]
fn office_lap_times_are_f64_sums_of_integrator_steps() {
    let printed = [
        8.30000000000005,
        7.050000000000033,
        6.225000000000021,
        5.775000000000015,
        5.400000000000009,
        5.075000000000005,
        4.850000000000001,
        4.674999999999999,
        4.524999999999997,
        4.349999999999994,
        4.249999999999993,
        4.199999999999992,
        4.1499999999999915,
        3.649999999999991,
        3.624999999999991,
        3.674999999999991,
        3.599999999999991,
        3.5749999999999913,
        3.5499999999999914,
    ];
    let p = CrazyflieParams::crazyflie();
    // Hover-ish thrust (action 1.7 ⇒ PWM 37400) so that the state stays finite over 332 steps.
    let w = crazyflie_model(&[37400.0; 4], &p.thrust);
    let opt = SimpleOptions::default();
    let mut s = RigidBodyState::at_rest(Vec3::new(0.0, 0.0, 1.0), Mat3::identity());
    let mut times = vec![0.0];
    for _ in 0..332 {
        s = rigid_body_simple(&w, &s, 0.025, &p.body, &opt);
        times.push(s.t);
    }
    for want in printed {
        let k = (want / 0.025f64).round() as usize;
        assert_eq!(times[k], want, "t after {k} steps");
    }
    assert_eq!(times[332], 8.30000000000005);
    assert_eq!(times[142], 3.5499999999999914);
    assert_eq!(times[166], 4.1499999999999915);
    // Not the rounded product: 332·0.025 = 8.3 exactly in f64 arithmetic is a different number.
    assert_ne!(times[332], 332.0 * 0.025);
}

/// Free fall with gravity on over k steps of the semi-implicit Euler of docs/integrators.md (F = 0, τ = 0,
/// R = I): `v_k = v_(k−1) − gΔt ⇒ v_k = −g k Δt`, `z_k = z_(k−1) + v_k Δt ⇒ z_k = −g Δt² k(k+1)/2`.
/// k = 332: v = −9.81·332·0.025 = −81.423 m/s, z = −9.81·0.000625·55278 = −9.81·34.54875 = −338.9232375 m.
#[test]
fn free_fall_over_k_steps_matches_the_closed_form() {
    let body = CrazyflieParams::crazyflie().body;
    let opt = SimpleOptions::default();
    let (g, dt) = (9.81, 0.025);
    let mut s = RigidBodyState::at_rest(Vec3::zeros(), Mat3::identity());
    for k in 1..=332usize {
        s = rigid_body_simple(&Wrench::default(), &s, dt, &body, &opt);
        let kf = k as f64;
        let v = -g * kf * dt;
        let z = -g * dt * dt * kf * (kf + 1.0) / 2.0;
        // Round-off grows at most linearly: ≤ k ulp-sized errors of the running sums.
        assert!(
            (s.v_b.z - v).abs() <= 1e-15 * kf * v.abs(),
            "k = {k}: v {} vs {v}",
            s.v_b.z
        );
        assert!(
            (s.x_w.z - z).abs() <= 1e-15 * kf * z.abs(),
            "k = {k}: z {} vs {z}",
            s.x_w.z
        );
        assert_eq!((s.x_w.x, s.x_w.y, s.v_b.x, s.v_b.y), (0.0, 0.0, 0.0, 0.0));
        assert_eq!(s.r_w, Mat3::identity(), "n == 0 keeps R exactly");
    }
    assert!((s.v_b.z + 81.423).abs() < 1e-11);
    assert!((s.x_w.z + 338.9232375).abs() < 1e-10);
    assert_eq!(s.t, 8.30000000000005);
}

/// Constant ω about a principal axis (ETH tailsitter: diagonal J, no damping; τ = 0, gravity 0):
/// `ω × Jω = 0` so ω stays exactly constant, the world increment `Ω_W = R_(k−1)·ωΔt` is the fixed
/// axis `a = R0 e_y` times θ = |ω|Δt, and `R_k = Rodrigues(a, kθ)·R0`, with
/// `Rodrigues(a, φ) = I + sin φ [a]× + (1 − cos φ) [a]×²`.
#[test]
fn constant_omega_over_k_steps_matches_rodrigues() {
    let body = VtolParams::eth_vtol().body;
    let opt = SimpleOptions {
        gravity_w: Vec3::zeros(),
        ..SimpleOptions::default()
    };
    let rodrigues = |axis: Vec3, phi: f64| {
        let a = axis / axis.norm();
        let k = Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0);
        Mat3::identity() + k * phi.sin() + k * k * (1.0 - phi.cos())
    };
    let r0 = rodrigues(Vec3::new(1.0, 2.0, 2.0), 0.7);
    let omega = Vec3::new(0.0, 2.0, 0.0);
    let (dt, theta) = (0.025, 2.0 * 0.025);
    let axis = r0 * Vec3::y();
    let mut s = RigidBodyState {
        omega_b: omega,
        ..RigidBodyState::at_rest(Vec3::zeros(), r0)
    };
    for k in 1..=400usize {
        s = rigid_body_simple(&Wrench::default(), &s, dt, &body, &opt);
        assert_eq!(s.omega_b, omega, "ω must stay exactly constant");
        let want = rodrigues(axis, k as f64 * theta) * r0;
        let err = (s.r_w - want).amax();
        // Each step adds a few ulp; 400 steps stay far below 1e-12.
        assert!(err < 1e-12, "k = {k}: |R_k − Rodrigues| = {err:e}");
    }
}
