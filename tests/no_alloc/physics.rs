//! The physics step must not touch the heap: a counting global allocator proves it.

use flyonic::sim::integrate::{rigid_body_simple, RigidBodyState, SimpleOptions};
use flyonic::sim::model::{crazyflie_model, vtol_model};
use flyonic::sim::params::{CrazyflieParams, VtolParams};
use flyonic::{Mat3, Vec3};

fn model_and_integrator_steps_do_not_allocate() {
    let cf = CrazyflieParams::crazyflie();
    let vt = VtolParams::eth_vtol();
    let opt = SimpleOptions::default();
    let mut s = RigidBodyState::at_rest(Vec3::zeros(), Mat3::identity());
    let before = crate::counting::allocs();
    for i in 0..10_000 {
        let p = 30_000.0 + (i % 13) as f64 * 100.0;
        let w = crazyflie_model(&[p, p + 10.0, p - 10.0, p], &cf.thrust);
        s = rigid_body_simple(&w, &s, 0.025, &cf.body, &opt);
        let w2 = vtol_model(&s.v_b, &[0.5, 0.6, 0.1, -0.1], &vt);
        std::hint::black_box(w2);
        if i % 100 == 99 {
            assert!(s.is_finite());
            s = RigidBodyState::at_rest(Vec3::zeros(), Mat3::identity());
        }
    }
    assert_eq!(crate::counting::allocs() - before, 0);
}

fn pid_controller_step_does_not_allocate() {
    let mut c = flyonic::control::CrazyflieCascade::new(Default::default()).unwrap();
    let s = RigidBodyState::at_rest(Vec3::zeros(), Mat3::identity());
    let before = crate::counting::allocs();
    for i in 0..10_000 {
        let goal = Vec3::new(0.01 * (i % 7) as f64, 0.0, 0.02);
        std::hint::black_box(c.step(&s, &goal, 0.025));
    }
    assert_eq!(crate::counting::allocs() - before, 0);
}

/// Every check of this file, in order (called by `main`).
pub fn run() {
    model_and_integrator_steps_do_not_allocate();
    println!("model_and_integrator_steps_do_not_allocate ... ok");
    pid_controller_step_does_not_allocate();
    println!("pid_controller_step_does_not_allocate ... ok");
}
