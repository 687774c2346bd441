//! The vehicle's transition as a pure, batched function `x_{k+1} = F(x_k, a_k, Δt)`: the step of
//! an environment without its course, reward and termination (docs/environments.md, "The
//! transition alone"), for model-based work: trajectory optimisation, MPC, identification.
//!
//! A state is a row of [`STATE_DIM`] = 18 numbers: `x_W` (3), `v_B` (3), `R_W` row by row (9; its
//! columns are the body axes in W), `ω_B` (3). `F` is the env's own step: the action clamped to
//! the model's limits, the vehicle model (the env's `wing` terms included), `rigid_body_simple`
//! with the env's gravity and rotation options, and for vtol2d its planar restriction, all at a
//! step length `Δt` of the caller's choice per row (the env itself steps at its `dt`). With `Δt =
//! dt` a row gives bit for bit the state the env reaches from it. The env's perturbations
//! (`randomize`, `noise`, `motor`, `delay`) are not part of it and are refused.

use crate::env::config::EnvConfig;
use crate::env::kind::EnvKind;
use crate::env::vehicle::Vehicle;
use crate::env::{PlanarTailsitter, Quadrotor, Tailsitter};
use crate::error::{Error, Result};
use crate::sim::integrate::{RigidBodyState, SimpleOptions};
use crate::{Mat3, Vec3};

/// Numbers per state row: `x_W`, `v_B`, `R_W` (row by row), `ω_B`.
pub const STATE_DIM: usize = 18;

/// The longest step \[s\] a row may ask for: 1 s, forty env steps (beyond it the explicit
/// integrator is no model of the vehicle).
pub const MAX_STEP: f64 = 1.0;

/// The vehicle of an env kind.
#[derive(Debug, Clone)]
enum AnyVehicle {
    Quadrotor(Quadrotor),
    Planar(PlanarTailsitter),
    Tailsitter(Tailsitter),
}

/// `F` of one env config (module docs).
#[derive(Debug, Clone)]
pub struct Transition {
    vehicle: AnyVehicle,
    opt: SimpleOptions,
    action_dim: usize,
}

/// The state of a row (module docs for the layout).
pub fn state_from_row(row: &[f64]) -> RigidBodyState {
    RigidBodyState {
        x_w: Vec3::new(row[0], row[1], row[2]),
        v_b: Vec3::new(row[3], row[4], row[5]),
        r_w: Mat3::from_row_slice(&row[6..15]),
        omega_b: Vec3::new(row[15], row[16], row[17]),
        t: 0.0,
    }
}

/// The row of a state (module docs for the layout).
pub fn state_to_row(s: &RigidBodyState, row: &mut [f64]) {
    row[..3].copy_from_slice(s.x_w.as_slice());
    row[3..6].copy_from_slice(s.v_b.as_slice());
    for i in 0..3 {
        for j in 0..3 {
            row[6 + 3 * i + j] = s.r_w[(i, j)];
        }
    }
    row[15..].copy_from_slice(s.omega_b.as_slice());
}

fn step_rows<V: Vehicle>(
    v: &V,
    opt: &SimpleOptions,
    states: &[f64],
    actions: &[f64],
    dt: &[f64],
    out: &mut [f64],
) {
    let n = states.len() / STATE_DIM;
    let mut to = RigidBodyState::at_rest(Vec3::zeros(), Mat3::identity());
    for k in 0..n {
        let mut from = state_from_row(&states[k * STATE_DIM..(k + 1) * STATE_DIM]);
        let a = &actions[k * V::ACTION_DIM..(k + 1) * V::ACTION_DIM];
        let h = if dt.len() == 1 { dt[0] } else { dt[k] };
        v.advance(a, &mut from, &mut to, h, opt);
        state_to_row(&to, &mut out[k * STATE_DIM..(k + 1) * STATE_DIM]);
    }
}

impl Transition {
    /// `F` of `cfg`'s vehicle; a config with perturbations is refused, naming the key.
    pub fn new(cfg: &EnvConfig) -> Result<Self> {
        let perturbations = [
            ("randomize", cfg.randomize.is_some()),
            ("noise", cfg.noise.is_some()),
            ("motor", cfg.motor.is_some()),
            ("delay", cfg.delay.is_some()),
        ];
        if let Some((key, _)) = perturbations.iter().find(|p| p.1) {
            return Err(Error::invalid(
                *key,
                "set",
                "the transition is the nominal vehicle's: leave the env's perturbations out",
            ));
        }
        let (vehicle, action_dim) = match cfg.env {
            EnvKind::Quadrotor3d | EnvKind::Office => (
                AnyVehicle::Quadrotor(Quadrotor::from_config(cfg)?),
                Quadrotor::ACTION_DIM,
            ),
            EnvKind::Vtol2d => (
                AnyVehicle::Planar(PlanarTailsitter::from_config(cfg)?),
                PlanarTailsitter::ACTION_DIM,
            ),
            EnvKind::Vtol3d => (
                AnyVehicle::Tailsitter(Tailsitter::from_config(cfg)?),
                Tailsitter::ACTION_DIM,
            ),
        };
        Ok(Transition {
            vehicle,
            opt: cfg.simple_options(),
            action_dim,
        })
    }

    /// Numbers per action row.
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// `out = F(states, actions, dt)` row by row: `n` rows of [`STATE_DIM`] states and
    /// `action_dim` actions, `dt` one step length for all rows or one per row, each finite and in
    /// (0, [`MAX_STEP`]]; states and actions finite. Checked before anything is stepped; the
    /// error names the argument, the row and the value.
    pub fn step(&self, states: &[f64], actions: &[f64], dt: &[f64], out: &mut [f64]) -> Result<()> {
        let n = states.len() / STATE_DIM;
        let sizes = [
            (
                "states",
                states.len(),
                n * STATE_DIM,
                format!("n × {STATE_DIM} numbers"),
            ),
            (
                "actions",
                actions.len(),
                n * self.action_dim,
                format!("{n} × {} numbers (one row per state)", self.action_dim),
            ),
            (
                "out",
                out.len(),
                n * STATE_DIM,
                format!("{n} × {STATE_DIM} numbers"),
            ),
        ];
        for (name, len, want, allowed) in sizes {
            if len != want {
                return Err(Error::invalid(
                    name,
                    format!("{len} numbers"),
                    format!("must be {allowed}"),
                ));
            }
        }
        if !(dt.len() == 1 || dt.len() == n) {
            return Err(Error::invalid(
                "dt",
                format!("{} numbers", dt.len()),
                format!("must be one step length or one per row ({n})"),
            ));
        }
        if let Some((k, h)) = dt
            .iter()
            .enumerate()
            .find(|(_, h)| !(h.is_finite() && **h > 0.0 && **h <= MAX_STEP))
        {
            return Err(Error::invalid(
                format!("dt[{k}]"),
                h,
                format!("must be finite and in (0, {MAX_STEP}] s"),
            ));
        }
        for (name, v, width) in [
            ("states", states, STATE_DIM),
            ("actions", actions, self.action_dim),
        ] {
            if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(Error::invalid(
                    format!("{name}[{}][{}]", i / width, i % width),
                    x,
                    "must be finite",
                ));
            }
        }
        match &self.vehicle {
            AnyVehicle::Quadrotor(v) => step_rows(v, &self.opt, states, actions, dt, out),
            AnyVehicle::Planar(v) => step_rows(v, &self.opt, states, actions, dt, out),
            AnyVehicle::Tailsitter(v) => step_rows(v, &self.opt, states, actions, dt, out),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::make_env;

    /// For every kind, a row stepped at the env's dt is the state the env itself reaches, bit for
    /// bit, step after step of an episode with varied actions (the vtol3d one with wing terms).
    #[test]
    fn a_row_steps_to_the_state_the_env_reaches() {
        let mut wing = EnvConfig::vtol3d();
        wing.wing = Some(crate::sim::model::WingTerms {
            side_force: 0.025,
            stall: Some(Default::default()),
        });
        for cfg in [
            EnvConfig::quadrotor3d(),
            EnvConfig::office(),
            EnvConfig::vtol2d(),
            EnvConfig::vtol3d(),
            wing,
        ] {
            let f = Transition::new(&cfg).unwrap();
            let mut env = make_env(&cfg).unwrap();
            let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
            env.reset(&mut rng).unwrap();
            let space = env.spec().action_space.clone();
            let na = f.action_dim();
            assert_eq!(na, space.low.len());
            let (mut row, mut next) = ([0.0; STATE_DIM], [0.0; STATE_DIM]);
            state_to_row(env.body(), &mut row);
            for k in 0..40 {
                let a: Vec<f64> = (0..na)
                    .map(|i| {
                        let u = 0.5 + 0.45 * ((k * 7 + i * 3) as f64).sin();
                        space.low[i] + u * (space.high[i] - space.low[i])
                    })
                    .collect();
                f.step(&row, &a, &[cfg.dt], &mut next).unwrap();
                let s = env.step(&a).unwrap();
                let done = s.terminated || s.truncated;
                let mut want = [0.0; STATE_DIM];
                state_to_row(env.body(), &mut want);
                assert_eq!(next, want, "{:?} step {k}", cfg.env);
                row = next;
                if done {
                    break;
                }
            }
        }
    }

    /// Halving the step twice lands close to one full step (first order in Δt), and different
    /// step lengths per row are taken per row.
    #[test]
    fn steps_of_their_own_length_per_row() {
        let cfg = EnvConfig::vtol3d();
        let f = Transition::new(&cfg).unwrap();
        let mut env = make_env(&cfg).unwrap();
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
        env.reset(&mut rng).unwrap();
        let mut row = [0.0; STATE_DIM];
        state_to_row(env.body(), &mut row);
        let a = [0.9, 0.6, 0.2, -0.1];
        let (mut full, mut half, mut two) = ([0.0; STATE_DIM], [0.0; STATE_DIM], [0.0; STATE_DIM]);
        f.step(&row, &a, &[0.02], &mut full).unwrap();
        f.step(&row, &a, &[0.01], &mut half).unwrap();
        f.step(&half, &a, &[0.01], &mut two).unwrap();
        let gap = full
            .iter()
            .zip(&two)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(gap > 0.0 && gap < 1e-2, "{gap}");
        let rows = [row, row].concat();
        let mut out = [0.0; 2 * STATE_DIM];
        f.step(&rows, &[a, a].concat(), &[0.02, 0.01], &mut out).unwrap();
        assert_eq!(out[..STATE_DIM], full);
        assert_eq!(out[STATE_DIM..], half);
    }

    /// Sizes, step lengths, non-finite numbers and perturbed configs are refused by name.
    #[test]
    fn bad_arguments_are_refused_by_name() {
        let f = Transition::new(&EnvConfig::vtol3d()).unwrap();
        let row = [0.0; STATE_DIM];
        let mut out = [0.0; STATE_DIM];
        let e = |r: Result<()>| r.unwrap_err().to_string();
        assert!(e(f.step(&row[..17], &[0.5; 4], &[0.025], &mut out)).contains("states"));
        assert!(e(f.step(&row, &[0.5; 3], &[0.025], &mut out)).contains("actions"));
        assert!(e(f.step(&row, &[0.5; 4], &[0.025, 0.025], &mut out)).contains("dt"));
        for bad in [0.0, -0.01, 2.0, f64::NAN] {
            let m = e(f.step(&row, &[0.5; 4], &[bad], &mut out));
            assert!(m.contains("dt[0]") && m.contains("(0, 1]"), "{m}");
        }
        let m = e(f.step(&row, &[0.5, f64::INFINITY, 0.0, 0.0], &[0.025], &mut out));
        assert!(m.contains("actions[0][1]"), "{m}");
        let mut cfg = EnvConfig::quadrotor3d();
        cfg.noise = Some(Default::default());
        let m = Transition::new(&cfg).unwrap_err().to_string();
        assert!(m.contains("noise") && m.contains("nominal"), "{m}");
    }
}
