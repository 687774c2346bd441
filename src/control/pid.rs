//! One PID loop of the Crazyflie cascade, with the firmware port's state and quirks.

use crate::sim::model::clamp;

/// Gains and the integral limit of one PID loop (`init_PID(KP, KI, iLimit, KD, KFF)` upstream).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PidGains {
    /// Proportional gain `K_P`.
    pub kp: f64,
    /// Integral gain `K_I`.
    pub ki: f64,
    /// Limit of the integral state: `|∫e dt| ≤ i_limit` (0 keeps the integral at ±0).
    pub i_limit: f64,
    /// Derivative gain `K_D` (on the raw error difference, unfiltered).
    pub kd: f64,
    /// Feed-forward gain `K_FF` on the set-point.
    pub kff: f64,
}

impl PidGains {
    /// Gains `(kp, ki, i_limit, kd, kff)` in the order of the upstream `init_PID`.
    pub const fn new(kp: f64, ki: f64, i_limit: f64, kd: f64, kff: f64) -> Self {
        PidGains {
            kp,
            ki,
            i_limit,
            kd,
            kff,
        }
    }

    /// A pure proportional loop `u = kp·e`.
    pub const fn p(kp: f64) -> Self {
        PidGains::new(kp, 0.0, 0.0, 0.0, 0.0)
    }
}

/// A PID loop and its state: the clamped error integral and the previous error, both 0 at start.
///
/// One update with error `e = desired − actual`:
///
/// ```text
/// I ← clamp(I + e·Δt, −i_limit, i_limit)
/// u = K_P·e + K_I·I + K_D·(e − e_prev)/Δt + K_FF·desired,   then e_prev ← e
/// ```
///
/// summed left to right as upstream. Quirks kept: the derivative is the raw error difference (no
/// low-pass filter, and the first step sees `e_prev = 0`, a full "derivative kick"), and the
/// output has no limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// The gains.
    pub gains: PidGains,
    integral: f64,
    prev_error: f64,
}

impl Pid {
    /// A loop with zero state.
    pub const fn new(gains: PidGains) -> Self {
        Pid {
            gains,
            integral: 0.0,
            prev_error: 0.0,
        }
    }

    /// The update above; returns `u`.
    #[inline]
    pub fn update(&mut self, desired: f64, actual: f64, dt: f64) -> f64 {
        let g = &self.gains;
        let error = desired - actual;
        let out_p = g.kp * error;
        self.integral = clamp(self.integral + error * dt, -g.i_limit, g.i_limit);
        let out_i = g.ki * self.integral;
        let out_d = g.kd * ((error - self.prev_error) / dt);
        self.prev_error = error;
        let out_ff = g.kff * desired;
        out_p + out_i + out_d + out_ff
    }

    /// The integral state `I`.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The previous error `e_prev`.
    pub fn prev_error(&self) -> f64 {
        self.prev_error
    }

    /// Back to zero state.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.prev_error = 0.0;
    }
}
