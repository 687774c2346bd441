//! Throughput measurements behind `flyonic bench` (numbers are recorded in `docs/performance.md`).

use crate::integrate::{rigid_body_simple, RigidBodyState, SimpleOptions};
use crate::model::crazyflie_model;
use crate::params::CrazyflieParams;
use crate::{Mat3, Vec3};
use std::hint::black_box;
use std::time::Instant;

/// Result of one throughput measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Throughput {
    /// Steps (or transitions) performed.
    pub steps: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
}

impl Throughput {
    /// Steps per second.
    pub fn per_second(&self) -> f64 {
        self.steps as f64 / self.seconds
    }
}

/// `steps` Crazyflie physics steps (`crazyflie_model` + `rigid_body_simple`, Δt = 0.025) on the
/// calling thread, with PWM commands that vary every step so nothing is hoisted out of the loop.
/// The state is reset to hover every 1000 steps to keep it bounded.
pub fn crazyflie_physics(steps: u64) -> Throughput {
    let p = CrazyflieParams::crazyflie();
    let opt = SimpleOptions::default();
    let start = RigidBodyState::at_rest(Vec3::zeros(), Mat3::identity());
    let mut s = start;
    let base = 37_288.0;
    let t0 = Instant::now();
    for i in 0..steps {
        let d = (i % 7) as f64 * 50.0;
        let pwm = [base + d, base - d, base + 0.5 * d, base - 0.5 * d];
        let w = crazyflie_model(black_box(&pwm), &p.thrust);
        s = rigid_body_simple(&w, &s, 0.025, &p.body, &opt);
        if i % 1000 == 999 {
            black_box(&s);
            s = start;
        }
    }
    black_box(&s);
    Throughput {
        steps,
        seconds: t0.elapsed().as_secs_f64(),
    }
}
