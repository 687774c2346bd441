//! Throughput measurements behind `flyonic bench` (numbers are recorded in `docs/performance.md`).

use crate::sim::integrate::{rigid_body_simple, RigidBodyState, RotationCoefficients, SimpleOptions};
use crate::sim::model::crazyflie_model;
use crate::sim::params::CrazyflieParams;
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
/// The state is reset to hover every 1000 steps to keep it bounded. `rotation_coefficients`
/// picks the evaluation of the rotation update (the default is [`RotationCoefficients::Series`]).
pub fn crazyflie_physics(steps: u64, rotation_coefficients: RotationCoefficients) -> Throughput {
    let p = CrazyflieParams::crazyflie();
    let opt = SimpleOptions {
        rotation_coefficients,
        ..SimpleOptions::default()
    };
    let start = RigidBodyState::at_rest(Vec3::zeros(), Mat3::identity());
    let mut s = start;
    let base = 37_288.0;
    // Seven PWM patterns around hover, cycled step by step (no arithmetic in the timed loop).
    let patterns: [[f64; 4]; 7] = std::array::from_fn(|j| {
        let d = j as f64 * 50.0;
        [base + d, base - d, base + 0.5 * d, base - 0.5 * d]
    });
    let (mut j, mut since_reset) = (0usize, 0u32);
    let t0 = Instant::now();
    for _ in 0..steps {
        j = if j == 6 { 0 } else { j + 1 };
        let w = crazyflie_model(black_box(&patterns[j]), &p.thrust);
        s = rigid_body_simple(&w, &s, 0.025, &p.body, &opt);
        since_reset += 1;
        if since_reset == 1000 {
            black_box(&s);
            s = start;
            since_reset = 0;
        }
    }
    black_box(&s);
    Throughput {
        steps,
        seconds: t0.elapsed().as_secs_f64(),
    }
}
