//! The per-env state of the optional dynamics of [`crate::env::perturb::config`] (docs/environments.md): the
//! episode's drawn scales, the motor lag, the action delay line and the noise stream. An env
//! without any of them has none of this state and steps exactly as the original.

use crate::env::config::EnvConfig;
use crate::env::perturb::config::{MotorInput, Noise, Randomize, Scales};
use crate::env::vehicle::{Actuators, Vehicle};
use crate::sim::integrate::{RigidBodyState, SimpleOptions};
use crate::Vec3;
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// First-order lag `dm/dt = (u − m)/τ` per rotor, for a command `u` held over a step of `dt`:
///
/// `m_{k+1} = u + (m_k − u)·e`, `e = exp(−dt/τ)` (the exact solution at the end of the step), and
/// the step's mean `m̄ = u + (m_k − u)·c`, `c = (τ/dt)(1 − e)` (the exact average over the step),
/// which is what the rigid body sees during the step.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorLag {
    /// What is filtered.
    pub input: MotorInput,
    decay: [f64; 4],
    mean_gain: [f64; 4],
    /// The motor states `m_k`.
    pub state: [f64; 4],
}

impl MotorLag {
    /// Lags with time constants `taus` \[s\] (one per rotor, ≤ 4) for steps of `dt`, state 0.
    pub fn new(input: MotorInput, taus: &[f64], dt: f64) -> Self {
        let mut lag = MotorLag {
            input,
            decay: [0.0; 4],
            mean_gain: [0.0; 4],
            state: [0.0; 4],
        };
        for (i, &tau) in taus.iter().enumerate() {
            let e = libm::exp(-dt / tau);
            lag.decay[i] = e;
            lag.mean_gain[i] = tau / dt * (1.0 - e);
        }
        lag
    }

    /// One step under the commands `u`: advance the state and replace `u` by the step's mean.
    #[inline]
    pub fn step(&mut self, u: &mut [f64; 4]) {
        for (i, u) in u.iter_mut().enumerate() {
            let gap = self.state[i] - *u;
            self.state[i] = *u + gap * self.decay[i];
            *u += gap * self.mean_gain[i];
        }
    }
}

/// A ring buffer of the last `steps` actions (allocated once).
#[derive(Debug, Clone, PartialEq)]
pub struct DelayLine {
    buf: Vec<f64>,
    head: usize,
    dim: usize,
}

impl DelayLine {
    /// `steps` ≥ 1 actions of `dim` values, all 0.
    pub fn new(steps: usize, dim: usize) -> Self {
        DelayLine {
            buf: vec![0.0; steps * dim],
            head: 0,
            dim,
        }
    }

    /// Every slot holds `action`.
    pub fn fill(&mut self, action: &[f64]) {
        for slot in self.buf.chunks_exact_mut(self.dim) {
            slot.copy_from_slice(&action[..self.dim]);
        }
        self.head = 0;
    }

    /// Store `a` and replace it by the action stored `steps` calls ago.
    #[inline]
    pub fn exchange(&mut self, a: &mut [f64]) {
        let d = self.dim;
        let slot = &mut self.buf[self.head * d..(self.head + 1) * d];
        slot.swap_with_slice(&mut a[..d]);
        self.head += 1;
        if self.head * d == self.buf.len() {
            self.head = 0;
        }
    }
}

/// Standard normal values for the noise, two at a time by Marsaglia's polar method: draw
/// `x, y ~ U(−1, 1)` until `0 < s = x² + y² < 1`, then `x·f` and `y·f` with
/// `f = sqrt(−2 ln s / s)` (`libm`, the same on every platform); the second value is kept for
/// the next call.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NormalStream {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl NormalStream {
    /// A stream seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        NormalStream {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }

    /// The next value.
    #[inline]
    pub fn draw(&mut self) -> f64 {
        if let Some(v) = self.spare.take() {
            return v;
        }
        loop {
            let x = 2.0 * self.rng.random::<f64>() - 1.0;
            let y = 2.0 * self.rng.random::<f64>() - 1.0;
            let s = x * x + y * y;
            if s > 0.0 && s < 1.0 {
                let f = libm::sqrt(-2.0 * libm::log(s) / s);
                self.spare = Some(y * f);
                return x * f;
            }
        }
    }
}

/// The optional dynamics of one env.
#[derive(Debug, Clone)]
pub(crate) struct Actuation<V: Vehicle> {
    /// The vehicle as configured (the randomised one is built from it at each reset).
    nominal: V,
    nominal_gravity: Vec3,
    /// `Some` when a parameter is listed.
    randomize: Option<Randomize>,
    noise: Noise,
    noise_rng: NormalStream,
    /// The stream that resets on given waypoints draw from (seed 0 at construction).
    own_rng: ChaCha8Rng,
    motor: Option<MotorLag>,
    delay: Option<DelayLine>,
    /// The nominal hover action (delay line and motor start).
    hover: [f64; 4],
    /// This episode's scales.
    scales: Scales,
}

impl<V: Vehicle> Actuation<V> {
    /// The optional dynamics of `cfg` for `vehicle`, or `None` when every option is off.
    pub fn new(cfg: &EnvConfig, vehicle: &V) -> Option<Self> {
        let randomize = cfg.randomize.filter(Randomize::is_active);
        let noise = cfg.noise.unwrap_or_default();
        if randomize.is_none() && !noise.is_active() && cfg.motor.is_none() && cfg.delay.is_none() {
            return None;
        }
        let mut hover = [0.0; 4];
        vehicle.hover_action(cfg.gravity_w().norm(), &mut hover);
        Some(Actuation {
            nominal: vehicle.clone(),
            nominal_gravity: cfg.gravity_w(),
            randomize,
            noise,
            noise_rng: NormalStream::new(0),
            own_rng: ChaCha8Rng::seed_from_u64(0),
            motor: cfg
                .motor
                .as_ref()
                .map(|m| MotorLag::new(m.acts_on, &m.time_constants(V::ACTION_DIM), cfg.dt)),
            delay: cfg.delay.map(|d| DelayLine::new(d.steps, V::ACTION_DIM)),
            hover,
            scales: Scales::NOMINAL,
        })
    }

    /// Start an episode, after the course was drawn from `rng`: draw the scales (if randomised)
    /// and set `vehicle` and `opt.gravity_w` from them, seed the noise stream with one draw (if any
    /// noise is on), fill the delay line with the hover action and start the motors at its target.
    pub fn reset(&mut self, vehicle: &mut V, opt: &mut SimpleOptions, rng: &mut dyn RngCore) {
        if let Some(r) = &self.randomize {
            self.scales = r.draw(rng);
            *vehicle = self.nominal.scaled(&self.scales);
            opt.gravity_w = self.nominal_gravity * self.scales.gravity;
        }
        if self.noise.is_active() {
            self.noise_rng = NormalStream::new(rng.next_u64());
        }
        let hover = &self.hover[..V::ACTION_DIM];
        if let Some(d) = &mut self.delay {
            d.fill(hover);
        }
        if let Some(m) = &mut self.motor {
            vehicle.actuator_target(hover, m.input, &mut m.state);
        }
    }

    /// [`Actuation::reset`] drawing from the env's own stream (resets on given waypoints).
    pub fn reset_own(&mut self, vehicle: &mut V, opt: &mut SimpleOptions) {
        let mut rng = self.own_rng.clone();
        self.reset(vehicle, opt, &mut rng);
        self.own_rng = rng;
    }

    /// One step: delay, action noise, actuator target, motor lag, then the vehicle's
    /// [`Vehicle::advance_actuated`] with this episode's thrust scale.
    #[inline]
    pub fn advance(
        &mut self,
        vehicle: &V,
        action: &[f64],
        from: &mut RigidBodyState,
        to: &mut RigidBodyState,
        dt: f64,
        opt: &SimpleOptions,
    ) {
        let n = V::ACTION_DIM;
        let mut cmd = [0.0; 4];
        cmd[..n].copy_from_slice(&action[..n]);
        if let Some(d) = &mut self.delay {
            d.exchange(&mut cmd[..n]);
        }
        if self.noise.action != 0.0 {
            for c in &mut cmd[..n] {
                *c += self.noise.action * self.noise_rng.draw();
            }
        }
        let mut a = Actuators {
            values: [0.0; 4],
            input: self.motor.as_ref().map_or(MotorInput::Thrust, |m| m.input),
            thrust_scale: self.scales.thrust,
        };
        vehicle.actuator_target(&cmd[..n], a.input, &mut a.values);
        if let Some(m) = &mut self.motor {
            m.step(&mut a.values);
        }
        vehicle.advance_actuated(&a, from, to, dt, opt);
    }

    /// Add the observation noise to `obs` (a fresh draw per entry; the position draw is subtracted
    /// from the relative target too).
    #[inline]
    pub fn perturb_observation(&mut self, obs: &mut [f64]) {
        let l = &V::OBS_LAYOUT;
        let rng = &mut self.noise_rng;
        if self.noise.position != 0.0 {
            for (i, j) in l.position.clone().zip(l.target.clone()) {
                let e = self.noise.position * rng.draw();
                obs[i] += e;
                obs[j] -= e;
            }
        }
        for (range, std) in [
            (l.attitude.clone(), self.noise.attitude),
            (l.velocity.clone(), self.noise.velocity),
            (l.rate.clone(), self.noise.rate),
        ] {
            if std != 0.0 {
                for o in &mut obs[range] {
                    *o += std * rng.draw();
                }
            }
        }
    }

    /// This episode's scales, when parameters are randomised.
    pub fn drawn(&self) -> Option<Scales> {
        self.randomize.map(|_| self.scales)
    }

    /// The motor states, when the motor model is on.
    pub fn motor_state(&self) -> Option<[f64; 4]> {
        self.motor.as_ref().map(|m| m.state)
    }

    /// The state of the episode in progress, for an exact resume.
    pub fn save(&self) -> ActuationState {
        ActuationState {
            scales: self.scales,
            noise_rng: self.noise_rng.clone(),
            own_rng: self.own_rng.clone(),
            motor: self.motor.as_ref().map(|m| m.state),
            delay: self.delay.as_ref().map(|d| (d.buf.clone(), d.head)),
        }
    }

    /// Restore [`Actuation::save`] of an env of the same config; `vehicle` and `opt` are set from
    /// the saved scales. Errors (naming `field`) when the saved state does not fit this config.
    pub fn load(
        &mut self,
        s: &ActuationState,
        vehicle: &mut V,
        opt: &mut SimpleOptions,
        field: &str,
    ) -> crate::Result<()> {
        let fits = s.motor.is_some() == self.motor.is_some()
            && match (&s.delay, &self.delay) {
                (Some((buf, head)), Some(d)) => buf.len() == d.buf.len() && head * d.dim < buf.len(),
                (None, None) => true,
                _ => false,
            };
        if !fits {
            return Err(crate::Error::invalid(
                field,
                "a saved motor/delay state",
                "does not fit this env config's [motor] and [delay] tables",
            ));
        }
        self.scales = s.scales;
        if self.randomize.is_some() {
            *vehicle = self.nominal.scaled(&self.scales);
            opt.gravity_w = self.nominal_gravity * self.scales.gravity;
        }
        self.noise_rng = s.noise_rng.clone();
        self.own_rng = s.own_rng.clone();
        if let (Some(m), Some(state)) = (&mut self.motor, s.motor) {
            m.state = state;
        }
        if let (Some(d), Some((buf, head))) = (&mut self.delay, &s.delay) {
            d.buf.copy_from_slice(buf);
            d.head = *head;
        }
        Ok(())
    }
}

/// The saved form of an [`Actuation`] (in a checkpoint's env state).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ActuationState {
    scales: Scales,
    noise_rng: NormalStream,
    own_rng: ChaCha8Rng,
    motor: Option<[f64; 4]>,
    delay: Option<(Vec<f64>, usize)>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lag_follows_one_minus_exp_and_its_mean_is_the_step_average() {
        // From 0 under a unit command: m(t) = 1 − exp(−t/τ); the mean over step k is
        // (1/dt)∫ m dt = 1 − (τ/dt)(exp(−t_k/τ) − exp(−t_{k+1}/τ)).
        let (tau, dt) = (0.06, 0.025);
        let mut lag = MotorLag::new(MotorInput::Thrust, &[tau; 4], dt);
        for k in 0..40 {
            let mut u = [1.0; 4];
            lag.step(&mut u);
            let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
            let end = 1.0 - (-t1 / tau).exp();
            let mean = 1.0 - tau / dt * ((-t0 / tau).exp() - (-t1 / tau).exp());
            assert!((lag.state[0] - end).abs() < 1e-14, "step {k}");
            assert!((u[0] - mean).abs() < 1e-14, "step {k}");
        }
    }

    #[test]
    fn the_noise_stream_is_standard_normal_and_resumes_exactly() {
        let mut n = NormalStream::new(9);
        let v: Vec<f64> = (0..40_000).map(|_| n.draw()).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        // Standard errors: 1/√40000 = 0.005 for the mean, ≈ 0.007 for the variance.
        assert!(mean.abs() < 0.02 && (var - 1.0).abs() < 0.03, "{mean} {var}");
        let p = v.iter().filter(|x| x.abs() < 1.0).count() as f64 / v.len() as f64;
        assert!((p - 0.6827).abs() < 0.01, "{p}");
        // A copy mid-pair continues identically (the spare value is part of the state).
        n.draw();
        let mut m: NormalStream = serde_json::from_str(&serde_json::to_string(&n).unwrap()).unwrap();
        assert!((0..5).all(|_| n.draw() == m.draw()));
    }

    #[test]
    fn the_delay_line_returns_what_it_got_k_calls_ago() {
        let mut d = DelayLine::new(3, 2);
        d.fill(&[9.0, 9.0]);
        let mut out = Vec::new();
        for i in 0..7 {
            let mut a = [i as f64, -(i as f64)];
            d.exchange(&mut a);
            out.push(a);
        }
        assert_eq!(&out[..3], &[[9.0, 9.0]; 3]);
        assert_eq!(&out[3..], &[[0.0, -0.0], [1.0, -1.0], [2.0, -2.0], [3.0, -3.0]]);
    }
}
