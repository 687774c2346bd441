//! Optional dynamics beyond the original, every one off by default (docs/environments.md, Domain
//! randomisation, Observation and action noise, Motor dynamics, Action delay): their config
//! tables and the per-episode draws.
//!
//! ```toml
//! [randomize]                       # scales of the nominal values, drawn at every reset
//! mass = { uniform = [0.8, 1.2] }
//! thrust = { normal = [1.0, 0.05] } # clipped to mean ± 3 std
//! gravity = 1.0                     # a number: fixed, nothing drawn
//!
//! [noise]                           # additive Gaussian, standard deviations
//! position = 0.01                   # m
//! action = 0.02                     # raw action units
//!
//! [motor]                           # first-order motor lag
//! time_constant = 0.06              # s, one number or one per rotor
//! acts_on = "thrust"                # thrust | pwm
//!
//! [delay]                           # the action applied is the one of `steps` steps before
//! steps = 1
//! ```

use crate::env::kind::EnvKind;
use crate::error::{Error, Result};
use rand::{Rng, RngCore};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};

/// A per-episode value: a number (fixed, draws nothing), `{uniform = [lo, hi]}` (`lo + (hi − lo)·u`,
/// one draw) or `{normal = [mean, std]}` (Box–Muller from two draws, clipped to mean ± 3 std).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Distribution {
    /// Always this value.
    Fixed(f64),
    /// `U(lo, hi)`.
    Uniform {
        /// `[lo, hi]`, lo ≤ hi.
        uniform: [f64; 2],
    },
    /// `N(mean, std²)` clipped to `[mean − 3 std, mean + 3 std]`.
    Normal {
        /// `[mean, std]`, std ≥ 0.
        normal: [f64; 2],
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UniformSpec {
    uniform: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NormalSpec {
    normal: [f64; 2],
}

#[derive(Deserialize)]
#[serde(untagged)]
enum DistributionSpec {
    Fixed(f64),
    Uniform(UniformSpec),
    Normal(NormalSpec),
}

impl<'de> Deserialize<'de> for Distribution {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        match DistributionSpec::deserialize(d) {
            Ok(DistributionSpec::Fixed(v)) => Ok(Distribution::Fixed(v)),
            Ok(DistributionSpec::Uniform(u)) => Ok(Distribution::Uniform { uniform: u.uniform }),
            Ok(DistributionSpec::Normal(n)) => Ok(Distribution::Normal { normal: n.normal }),
            Err(_) => Err(D::Error::custom(
                "expected a number (fixed), { uniform = [lo, hi] } or { normal = [mean, std] }",
            )),
        }
    }
}

/// A standard normal value from two uniform draws (Box–Muller, cosine branch):
/// `sqrt(−2 ln(1 − u1))·cos(2π u2)`, `u1, u2 ~ U[0, 1)`. `libm` keeps it the same on every platform.
#[inline]
pub fn standard_normal(rng: &mut dyn RngCore) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(std::f64::consts::TAU * u2)
}

impl Distribution {
    /// The value for one episode (see the variants for the draws).
    pub fn draw(&self, rng: &mut dyn RngCore) -> f64 {
        match *self {
            Distribution::Fixed(v) => v,
            Distribution::Uniform { uniform: [lo, hi] } => lo + (hi - lo) * rng.random::<f64>(),
            Distribution::Normal { normal: [mean, std] } => {
                (mean + std * standard_normal(rng)).clamp(mean - 3.0 * std, mean + 3.0 * std)
            }
        }
    }

    /// The smallest and largest value a draw can take.
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Distribution::Fixed(v) => (v, v),
            Distribution::Uniform { uniform: [lo, hi] } => (lo, hi),
            Distribution::Normal { normal: [mean, std] } => (mean - 3.0 * std, mean + 3.0 * std),
        }
    }

    /// Check the shape (finite, lo ≤ hi, std ≥ 0) and that every value it can take lies in
    /// `[min, MAX_SCALE]` (above `min` too when `!min_allowed`).
    fn validate(&self, field: &str, min: f64, min_allowed: bool) -> Result<()> {
        let (sub, pair) = match *self {
            Distribution::Fixed(v) => ("", [v, v]),
            Distribution::Uniform { uniform } => (".uniform", uniform),
            Distribution::Normal { normal } => (".normal", normal),
        };
        for (i, v) in pair.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::invalid(
                    format!("{field}{sub}[{i}]"),
                    v,
                    "must be a finite number",
                ));
            }
        }
        match *self {
            Distribution::Uniform { uniform: [lo, hi] } if lo > hi => {
                return Err(Error::invalid(
                    format!("{field}.uniform"),
                    format!("[{lo}, {hi}]"),
                    "needs lo <= hi",
                ))
            }
            Distribution::Normal { normal: [_, std] } if std < 0.0 => {
                return Err(Error::invalid(
                    format!("{field}.normal[1]"),
                    std,
                    "the standard deviation must be >= 0",
                ))
            }
            _ => {}
        }
        let (lo, hi) = self.support();
        let low_ok = if min_allowed { lo >= min } else { lo > min };
        if !low_ok || hi > MAX_SCALE {
            let bound = if min_allowed { ">=" } else { ">" };
            return Err(Error::invalid(
                format!("{field}{sub}"),
                format!("values in [{lo}, {hi}]"),
                format!(
                    "a scale of the nominal value must be {bound} {min} and <= {MAX_SCALE} \
                     (a normal range is clipped to mean ± 3 std, which must lie inside too)"
                ),
            ));
        }
        Ok(())
    }
}

/// The largest scale of a nominal value that randomisation accepts.
pub const MAX_SCALE: f64 = 10.0;

/// The `[randomize]` table: per-episode scales of nominal model values (1 = nominal), each drawn
/// at reset from the env's RNG stream after the course, in the order of the fields; a field left
/// out (or a fixed number) draws nothing. Default: none.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Randomize {
    /// Mass `m` (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<Distribution>,
    /// The whole inertia tensor `J` (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<Distribution>,
    /// Rotor thrust for a given command (> 0): the Crazyflie's `T = a p² + b p + c`, the
    /// tailsitter's rotor forces.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thrust: Option<Distribution>,
    /// Moment arm (> 0): the Crazyflie's roll/pitch arm, the tailsitter's propeller offset `l`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm: Option<Distribution>,
    /// Rotor reaction torque `Q = κ T + d`, both coefficients (≥ 0). Crazyflie only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotor_torque: Option<Distribution>,
    /// Quadratic body-rate damping `D` (≥ 0). Crazyflie only (the tailsitter has D = 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_damping: Option<Distribution>,
    /// Gravity magnitude `‖g‖`, direction kept (≥ 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Distribution>,
}

/// The names of the randomised parameters, in draw order (the `[randomize]` keys).
pub const PARAMETERS: [&str; 7] = [
    "mass",
    "inertia",
    "thrust",
    "arm",
    "rotor_torque",
    "rotation_damping",
    "gravity",
];

/// One episode's scales of the nominal values (all 1 without randomisation). Field names as in
/// [`Randomize`]; recorded per episode in `flyonic eval --json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scales {
    /// Mass scale.
    pub mass: f64,
    /// Inertia scale.
    pub inertia: f64,
    /// Thrust scale.
    pub thrust: f64,
    /// Arm scale.
    pub arm: f64,
    /// Rotor-torque scale.
    pub rotor_torque: f64,
    /// Rotation-damping scale.
    pub rotation_damping: f64,
    /// Gravity-magnitude scale.
    pub gravity: f64,
}

impl Scales {
    /// Every scale 1.
    pub const NOMINAL: Scales = Scales {
        mass: 1.0,
        inertia: 1.0,
        thrust: 1.0,
        arm: 1.0,
        rotor_torque: 1.0,
        rotation_damping: 1.0,
        gravity: 1.0,
    };

    /// `(name, scale)` in [`PARAMETERS`] order.
    pub fn named(&self) -> [(&'static str, f64); 7] {
        [
            (PARAMETERS[0], self.mass),
            (PARAMETERS[1], self.inertia),
            (PARAMETERS[2], self.thrust),
            (PARAMETERS[3], self.arm),
            (PARAMETERS[4], self.rotor_torque),
            (PARAMETERS[5], self.rotation_damping),
            (PARAMETERS[6], self.gravity),
        ]
    }

    fn slots(&mut self) -> [&mut f64; 7] {
        [
            &mut self.mass,
            &mut self.inertia,
            &mut self.thrust,
            &mut self.arm,
            &mut self.rotor_torque,
            &mut self.rotation_damping,
            &mut self.gravity,
        ]
    }
}

impl Default for Scales {
    fn default() -> Self {
        Scales::NOMINAL
    }
}

impl Randomize {
    fn entries(&self) -> [Option<Distribution>; 7] {
        [
            self.mass,
            self.inertia,
            self.thrust,
            self.arm,
            self.rotor_torque,
            self.rotation_damping,
            self.gravity,
        ]
    }

    /// Whether any parameter is listed.
    pub fn is_active(&self) -> bool {
        self.entries().iter().any(Option::is_some)
    }

    /// Draw one episode's scales, in [`PARAMETERS`] order (unlisted ones stay 1 and draw nothing).
    pub fn draw(&self, rng: &mut dyn RngCore) -> Scales {
        let mut s = Scales::NOMINAL;
        for (slot, d) in s.slots().into_iter().zip(self.entries()) {
            if let Some(d) = d {
                *slot = d.draw(rng);
            }
        }
        s
    }

    /// Check every listed range for `kind` (errors name `randomize.<parameter>`).
    pub fn validate(&self, kind: EnvKind) -> Result<()> {
        for (name, d) in PARAMETERS.iter().zip(self.entries()) {
            let Some(d) = d else { continue };
            let field = format!("randomize.{name}");
            if kind.is_tailsitter() {
                let why = match *name {
                    "rotor_torque" if kind == EnvKind::Vtol2d => Some(
                        "the tailsitter's propeller reaction torque acts about x_B, which the 2D \
                         restriction removes: it has no effect in vtol2d",
                    ),
                    "rotor_torque" => Some("the tailsitter's propeller torque is not randomised (yet)"),
                    "rotation_damping" => Some("the ETH tailsitter has no rotation damping (D = 0)"),
                    _ => None,
                };
                if let Some(why) = why {
                    return Err(Error::invalid(
                        field,
                        "given",
                        format!("not for {}: {why}", kind.name()),
                    ));
                }
            }
            let zero_allowed = matches!(*name, "rotor_torque" | "rotation_damping" | "gravity");
            d.validate(&field, 0.0, zero_allowed)?;
        }
        Ok(())
    }
}

/// The `[noise]` table: additive zero-mean Gaussian noise, one standard deviation per group;
/// default 0 (off). Observation noise is drawn anew in every observation and never reaches the
/// reward or the termination, which see the true state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Noise {
    /// Position `x_W` \[m\]; the same draw also shifts the relative target `w − x_W`.
    pub position: f64,
    /// Body velocity `v_B` \[m/s\].
    pub velocity: f64,
    /// Attitude: each observed rotation-matrix entry (dimensionless).
    pub attitude: f64,
    /// Body rate `ω_B` \[rad/s\].
    pub rate: f64,
    /// Each entry of the raw action, before the PWM scaling and the clamps (3D: action units,
    /// PWM = 22000·a; 2D: N).
    pub action: f64,
}

impl Noise {
    /// Whether any standard deviation is non-zero.
    pub fn is_active(&self) -> bool {
        self.fields().iter().any(|(_, v)| *v != 0.0)
    }

    fn fields(&self) -> [(&'static str, f64); 5] {
        [
            ("position", self.position),
            ("velocity", self.velocity),
            ("attitude", self.attitude),
            ("rate", self.rate),
            ("action", self.action),
        ]
    }

    fn validate(&self) -> Result<()> {
        for (name, v) in self.fields() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    format!("noise.{name}"),
                    v,
                    "a standard deviation must be finite and >= 0",
                ));
            }
        }
        Ok(())
    }
}

/// What the first-order motor model filters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotorInput {
    /// The rotor thrust \[N\] (default): the thrust the command would give lags behind.
    #[default]
    Thrust,
    /// The clamped PWM command (Crazyflie only); the thrust polynomial reads the lagged PWM.
    Pwm,
}

/// Motor time constant: one for every rotor, or one per rotor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TimeConstant {
    /// The same τ \[s\] for every rotor.
    Same(f64),
    /// τ_i \[s\] per rotor (4 for the Crazyflie, 2 for the tailsitter).
    PerRotor(Vec<f64>),
}

/// The Crazyflie 2.0 motor time constant the `[motor]` table defaults to \[s\]: Bitcraze measured
/// a motor going from 0 to 25 000 rpm "in about 180 ms" (docs/environments.md, Motor dynamics);
/// a first-order lag settles to 95 % in 3τ, so τ = 0.18 s / 3 = 0.06 s.
pub const CRAZYFLIE_MOTOR_TIME_CONSTANT: f64 = 0.06;

/// The `[motor]` table: a first-order lag `dm/dt = (u − m)/τ` per rotor between the command `u`
/// and the actuator state `m`, integrated exactly over each step. Present = on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motor {
    /// τ \[s\], > 0. Default (Crazyflie): [`CRAZYFLIE_MOTOR_TIME_CONSTANT`]; vtol2d must give it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_constant: Option<TimeConstant>,
    /// What is filtered (default: thrust).
    #[serde(default)]
    pub acts_on: MotorInput,
}

impl Motor {
    /// The time constant of each of `rotors` rotors (of a validated table: a list has `rotors` entries).
    pub fn time_constants(&self, rotors: usize) -> Vec<f64> {
        match &self.time_constant {
            None => vec![CRAZYFLIE_MOTOR_TIME_CONSTANT; rotors],
            Some(TimeConstant::Same(t)) => vec![*t; rotors],
            Some(TimeConstant::PerRotor(t)) => t.clone(),
        }
    }

    fn validate(&self, kind: EnvKind) -> Result<()> {
        let rotors = kind.rotors();
        if kind == EnvKind::Vtol3d {
            return Err(Error::invalid(
                "motor",
                "given",
                "not for vtol3d (yet): its actions include the flap angles, whose servos have no model here",
            ));
        }
        if kind.is_tailsitter() {
            if self.acts_on == MotorInput::Pwm {
                return Err(Error::invalid(
                    "motor.acts_on",
                    "\"pwm\"",
                    format!(
                        "{}'s actions are rotor thrusts (no PWM): use \"thrust\"",
                        kind.name()
                    ),
                ));
            }
            if self.time_constant.is_none() {
                return Err(Error::invalid(
                    "motor.time_constant",
                    "missing",
                    format!(
                        "{} needs it: the default is the Crazyflie's, not the ETH tailsitter's motors",
                        kind.name()
                    ),
                ));
            }
        }
        let taus = match &self.time_constant {
            Some(TimeConstant::PerRotor(t)) if t.len() != rotors => {
                return Err(Error::invalid(
                    "motor.time_constant",
                    format!("{} values", t.len()),
                    format!("one number, or one per rotor ({rotors} for {})", kind.name()),
                ))
            }
            _ => self.time_constants(rotors),
        };
        for (i, t) in taus.iter().enumerate() {
            if !(t.is_finite() && *t > 0.0) {
                return Err(Error::invalid(
                    format!("motor.time_constant[{i}]"),
                    t,
                    "must be a finite number > 0 [s] (remove [motor] to switch the model off)",
                ));
            }
        }
        Ok(())
    }
}

/// The largest action delay accepted, in steps.
pub const MAX_DELAY_STEPS: usize = 1000;

/// The `[delay]` table: the action applied in step n is the one given in step n − `steps`; the
/// first `steps` steps of an episode apply the nominal hover action. Present = on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Delay {
    /// k, whole steps of dt, 1 to [`MAX_DELAY_STEPS`]. Default 1 (25 ms).
    #[serde(default = "one_step", deserialize_with = "whole_steps")]
    pub steps: usize,
}

fn one_step() -> usize {
    1
}

fn whole_steps<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<usize, D::Error> {
    let v =
        f64::deserialize(d).map_err(|_| D::Error::custom("delay.steps must be a whole number of steps"))?;
    if v.fract() != 0.0 || !(1.0..=MAX_DELAY_STEPS as f64).contains(&v) {
        return Err(D::Error::custom(format!(
            "delay.steps = {v}: must be a whole number of steps, 1 to {MAX_DELAY_STEPS} (remove [delay] \
             to switch the delay off)"
        )));
    }
    Ok(v as usize)
}

/// Check the optional tables of an env config of `kind`.
pub(crate) fn validate(
    kind: EnvKind,
    randomize: Option<&Randomize>,
    noise: Option<&Noise>,
    motor: Option<&Motor>,
) -> Result<()> {
    if let Some(r) = randomize {
        r.validate(kind)?;
    }
    if let Some(n) = noise {
        n.validate()?;
    }
    if let Some(m) = motor {
        m.validate(kind)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn draws_are_in_range_and_unlisted_parameters_draw_nothing() {
        let r = Randomize {
            mass: Some(Distribution::Uniform { uniform: [0.8, 1.2] }),
            gravity: Some(Distribution::Normal { normal: [1.0, 0.1] }),
            arm: Some(Distribution::Fixed(1.1)),
            ..Randomize::default()
        };
        let mut a = ChaCha8Rng::seed_from_u64(3);
        let mut b = a.clone();
        let s = r.draw(&mut a);
        // Uniform: one draw; normal: two; fixed: none.
        let u: f64 = b.random();
        assert_eq!(s.mass, 0.8 + (1.2 - 0.8) * u);
        let (u1, u2): (f64, f64) = (b.random(), b.random());
        let z = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        assert!((s.gravity - (1.0 + 0.1 * z).clamp(0.7, 1.3)).abs() < 1e-15);
        assert_eq!((s.arm, s.inertia, s.thrust), (1.1, 1.0, 1.0));
        assert_eq!(a, b, "exactly three draws");
        let mut c = ChaCha8Rng::seed_from_u64(3);
        assert_eq!(Randomize::default().draw(&mut c), Scales::NOMINAL);
        assert_eq!(c, ChaCha8Rng::seed_from_u64(3), "no draw at all");
    }

    #[test]
    fn normal_draws_are_clipped_to_three_std() {
        let d = Distribution::Normal { normal: [1.0, 0.2] };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let v: Vec<f64> = (0..20_000).map(|_| d.draw(&mut rng)).collect();
        // The clip bounds, computed as the draw computes them (1 − 3·0.2 is 0.3999… in f64).
        assert!(v.iter().all(|x| (1.0 - 3.0 * 0.2..=1.0 + 3.0 * 0.2).contains(x)));
        assert!(v.iter().any(|x| *x < 0.5) && v.iter().any(|x| *x > 1.5));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        // Mean 1 and std 0.2 within a few standard errors (0.2/√20000 = 0.0014).
        assert!((mean - 1.0).abs() < 0.006, "{mean}");
        assert!((var.sqrt() - 0.2).abs() < 0.006, "{}", var.sqrt());
    }
}
