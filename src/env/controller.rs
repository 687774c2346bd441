//! Controllers that fly an environment: the interface a trained policy implements too.

use crate::env::config::EnvConfig;
use crate::env::environment::BoxSpace;
use crate::env::quadrotor3d::Quadrotor;
use crate::env::vehicle::Vehicle;
use crate::env::vtol2d::PlanarTailsitter;
use crate::env::EnvKind;
use crate::error::Result;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Maps an observation to a raw action (written into `action`, whose length is the env's
/// action dimension).
pub trait Controller {
    /// Choose the action for `obs`.
    fn act(&mut self, obs: &[f64], action: &mut [f64]);
    /// A short name for file headers and plots.
    fn name(&self) -> String;
}

/// The same action every step.
#[derive(Debug, Clone, PartialEq)]
pub struct HoverController {
    action: Vec<f64>,
}

impl HoverController {
    /// The constant action that holds the vehicle's weight at its start attitude:
    /// Quadrotor3d/Office: every motor at `a = p/22000` with `A p² + B p + C = m‖g‖/4`
    /// ([`Quadrotor::hover_action`]); Vtol2d: both rotors at `m‖g‖/2` N, clamped to
    /// [f_min, f_max] ([`PlanarTailsitter::hover_thrust`]); Vtol3d: the same, flaps at 0. With gravity off this is the lowest
    /// command (the Crazyflie still makes its thrust floor C per motor).
    pub fn for_config(cfg: &EnvConfig) -> Result<Self> {
        let g = gravity_magnitude(cfg);
        let action = match cfg.env {
            EnvKind::Quadrotor3d | EnvKind::Office => vec![Quadrotor::from_config(cfg)?.hover_action(g); 4],
            EnvKind::Vtol2d => vec![PlanarTailsitter::from_config(cfg)?.hover_thrust(g); 2],
            EnvKind::Vtol3d => {
                let mut a = vec![0.0; 4];
                crate::env::Tailsitter::from_config(cfg)?.hover_action(g, &mut a);
                a
            }
        };
        Ok(HoverController { action })
    }

    /// A given constant action.
    pub fn constant(action: Vec<f64>) -> Self {
        HoverController { action }
    }

    /// The action it sends.
    pub fn action(&self) -> &[f64] {
        &self.action
    }
}

impl Controller for HoverController {
    fn act(&mut self, _obs: &[f64], action: &mut [f64]) {
        action.copy_from_slice(&self.action);
    }
    fn name(&self) -> String {
        format!("hover {:?}", self.action)
    }
}

/// `‖g‖`, written `|g_z|` for a vertical gravity vector (`sqrt(g_z²)` can be 1 ulp off).
pub fn gravity_magnitude(cfg: &EnvConfig) -> f64 {
    let g = cfg.gravity_w();
    if g.x == 0.0 && g.y == 0.0 {
        g.z.abs()
    } else {
        g.norm()
    }
}

/// Independent uniform actions in a box (the declared action space), from its own seeded RNG.
#[derive(Debug, Clone)]
pub struct RandomController {
    rng: ChaCha8Rng,
    space: BoxSpace,
}

impl RandomController {
    /// Uniform in `space`, `a_i = low_i + (high_i − low_i)·u` with u ∈ [0, 1).
    pub fn new(space: BoxSpace, seed: u64) -> Self {
        Self::with_rng(space, ChaCha8Rng::seed_from_u64(seed))
    }

    /// Uniform in `space`, drawing from `rng`.
    pub fn with_rng(space: BoxSpace, rng: ChaCha8Rng) -> Self {
        RandomController { rng, space }
    }
}

impl Controller for RandomController {
    fn act(&mut self, _obs: &[f64], action: &mut [f64]) {
        for (i, a) in action.iter_mut().enumerate() {
            let (lo, hi) = (self.space.low[i], self.space.high[i]);
            *a = lo + (hi - lo) * self.rng.random::<f64>();
        }
    }
    fn name(&self) -> String {
        format!("random uniform in [{:?}, {:?}]", self.space.low, self.space.high)
    }
}
