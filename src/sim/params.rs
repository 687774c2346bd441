//! Typed parameter sets of every Flyonic model (docs/parameters.md), loadable and overridable from TOML.
//!
//! Values are written the way the original `VtolsConfig.jl` computes them (e.g. `2.130295 * 1e-11`,
//! `J0 .* 1e-6`), so that the f64 bits match. The inverse inertia is always derived, never typed.

use crate::error::{Error, Result};
use crate::{Mat3, Vec3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Rigid-body parameters read by the integrators: mass `m` \[kg\], inertia `J` [kg·m²] (body frame),
/// its inverse `J⁻¹` (derived at construction) and the quadratic rotation damping `D`
/// (`τ_damp = sign(ω) ∘ ω² ∘ D`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BodySpec", into = "BodySpec")]
pub struct Body {
    mass: f64,
    inertia: Mat3,
    inertia_inv: Mat3,
    rotation_damping: Vec3,
}

/// The TOML/JSON shape of a [`Body`]: what a user writes (no `inertia_inv`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Mass \[kg\], > 0.
    pub mass: f64,
    /// Inertia tensor as rows [kg·m²], symmetric positive definite.
    pub inertia: [[f64; 3]; 3],
    /// Rotation damping coefficients D [N·m·s²], ≥ 0.
    pub rotation_damping: [f64; 3],
}

impl Body {
    /// Validate and build; `J⁻¹` is computed by LU decomposition (Julia's `inv` uses LAPACK's LU
    /// for full matrices and a triangular inverse for diagonal ones: identical `1/J_ii` for diagonal
    /// tensors, possibly different last bits for the full Crazyflie tensor).
    ///
    /// Errors name the field: mass must be finite and > 0, the inertia finite, symmetric
    /// (to 1e-12 relative) and positive definite, the damping finite and ≥ 0.
    pub fn new(mass: f64, inertia: Mat3, rotation_damping: Vec3) -> Result<Self> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(Error::invalid(
                "body.mass",
                mass,
                "must be a finite number > 0 [kg]",
            ));
        }
        for (k, v) in inertia.iter().enumerate() {
            if !v.is_finite() {
                let (i, j) = (k % 3, k / 3);
                return Err(Error::invalid(
                    format!("body.inertia[{i}][{j}]"),
                    v,
                    "must be finite",
                ));
            }
        }
        let scale = inertia.amax();
        for i in 0..3 {
            for j in (i + 1)..3 {
                if (inertia[(i, j)] - inertia[(j, i)]).abs() > 1e-12 * scale {
                    return Err(Error::invalid(
                        format!("body.inertia[{i}][{j}]"),
                        inertia[(i, j)],
                        format!(
                            "must equal body.inertia[{j}][{i}] = {} (symmetric)",
                            inertia[(j, i)]
                        ),
                    ));
                }
            }
        }
        if inertia.cholesky().is_none() {
            return Err(Error::invalid(
                "body.inertia",
                format!("{:?}", rows(&inertia)),
                "must be positive definite",
            ));
        }
        let inertia_inv = inertia
            .lu()
            .try_inverse()
            .ok_or_else(|| Error::invalid("body.inertia", "singular", "must be invertible"))?;
        for (i, d) in rotation_damping.iter().enumerate() {
            if !(d.is_finite() && *d >= 0.0) {
                return Err(Error::invalid(
                    format!("body.rotation_damping[{i}]"),
                    d,
                    "must be finite and >= 0",
                ));
            }
        }
        Ok(Body {
            mass,
            inertia,
            inertia_inv,
            rotation_damping,
        })
    }

    /// Mass m \[kg\].
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Inertia J [kg·m²].
    pub fn inertia(&self) -> &Mat3 {
        &self.inertia
    }
    /// Inverse inertia J⁻¹, derived from J.
    pub fn inertia_inv(&self) -> &Mat3 {
        &self.inertia_inv
    }
    /// Rotation damping D.
    pub fn rotation_damping(&self) -> &Vec3 {
        &self.rotation_damping
    }

    /// The body with `m·s_m`, `J·s_J` (so `J⁻¹·(1/s_J)`) and `D·s_D`, for domain randomisation
    /// (docs/environments.md, Domain randomisation). The scales must be finite, `s_m, s_J > 0` and
    /// `s_D ≥ 0` (the env config validates them), which keeps the body valid.
    pub fn scaled(&self, mass: f64, inertia: f64, damping: f64) -> Body {
        Body {
            mass: self.mass * mass,
            inertia: self.inertia * inertia,
            inertia_inv: self.inertia_inv * (1.0 / inertia),
            rotation_damping: self.rotation_damping * damping,
        }
    }
}

fn rows(m: &Mat3) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

fn from_rows(r: &[[f64; 3]; 3]) -> Mat3 {
    Mat3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    )
}

impl TryFrom<BodySpec> for Body {
    type Error = Error;
    fn try_from(s: BodySpec) -> Result<Self> {
        Body::new(s.mass, from_rows(&s.inertia), Vec3::from(s.rotation_damping))
    }
}

impl From<Body> for BodySpec {
    fn from(b: Body) -> Self {
        BodySpec {
            mass: b.mass,
            inertia: rows(&b.inertia),
            rotation_damping: b.rotation_damping.into(),
        }
    }
}

fn diag_body(mass: f64, j: [f64; 3], damping: [f64; 3]) -> Body {
    Body::new(mass, Mat3::from_diagonal(&Vec3::from(j)), Vec3::from(damping)).expect("built-in body is valid")
}

/// The Crazyflie inertia J0 of `VtolsConfig.jl` before scaling (units of 1e-6 kg·m² in the corrected set).
pub const CRAZYFLIE_J0: [[f64; 3]; 3] = [
    [16.571710, 0.830806, 0.718277],
    [0.830806, 16.655602, 1.800197],
    [0.718277, 1.800197, 29.261652],
];

fn crazyflie_body(scale: f64, damping: f64) -> Body {
    let j = from_rows(&CRAZYFLIE_J0).map(|v| v * scale);
    Body::new(0.028, j, Vec3::repeat(damping)).expect("built-in body is valid")
}

/// Parameters of the ETH flying-wing tailsitter model `vtol_model` (docs/parameters.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VtolParams {
    /// Air density ρ [kg/m³].
    pub air_density: f64,
    /// Propeller disk area A_d \[m²\].
    pub prop_disk: f64,
    /// Aerodynamic pitching-moment coefficient kp1: `m_pitch = kp1·sin α·ν²`.
    pub kp1: f64,
    /// Wing airflow → pitch b_pitch [N·m/(m/s)²].
    pub b_pitch: f64,
    /// Wing airflow → yaw b_yaw [N·m/(m/s)²].
    pub b_yaw: f64,
    /// Wing airflow → roll b_roll [N·m/(m/s)²].
    pub b_roll: f64,
    /// Flap airflow → pitch c_pitch [N·m/(m/s)²/rad].
    pub c_pitch: f64,
    /// Flap airflow → roll c_roll [N·m/(m/s)²/rad].
    pub c_roll: f64,
    /// Propeller reaction torque per thrust κ [N·m/N].
    pub torque_to_thrust: f64,
    /// Propeller offset along y_B, l \[m\].
    pub prop_distance: f64,
    /// Lift coefficients kl1, kl2, kl3:
    /// `f_lift = (kl1·sin α·cos²α + kl2·sin³α)·ν² + kl3·f_avg`, `f_avg = (f_l + f_r)/2`.
    pub kl1: f64,
    /// See `kl1`.
    pub kl2: f64,
    /// See `kl1`.
    pub kl3: f64,
    /// Drag coefficients kd1, kd2, kd3: `f_drag = (kd1·sin²α·cos α + kd2·cos α)·ν² + kd3·f_avg`.
    pub kd1: f64,
    /// See `kd1`.
    pub kd2: f64,
    /// See `kd1`.
    pub kd3: f64,
    /// Rotor thrust limits \[N\], f_min ≤ f_max: `f = max(f_min, min(f, f_max))` per rotor.
    pub f_min: f64,
    /// See `f_min`.
    pub f_max: f64,
    /// Flap angle limits \[rad\], δ_min ≤ δ_max: `δ = max(δ_min, min(δ, δ_max))` per flap.
    pub delta_min: f64,
    /// See `delta_min`.
    pub delta_max: f64,
    /// Flat-plate drag coefficient C_w. Read by no model; the quaternion integrator takes C_w from
    /// `QuaternionOptions::cw`, whose default equals this value.
    pub cw: f64,
    /// Rigid-body parameters.
    pub body: Body,
}

impl VtolParams {
    /// The parameters with the mass, inertia and propeller offset scaled by `mass`, `inertia` and
    /// `arm` (`m·s_m`, `J·s_J`, `l·s_arm`; the per-episode randomisation of docs/environments.md).
    pub fn scaled(&self, mass: f64, inertia: f64, arm: f64) -> Self {
        let mut p = self.clone();
        p.body = p.body.scaled(mass, inertia, 1.0);
        p.prop_distance *= arm;
        p
    }

    /// Rotor thrust that holds the weight with the nose up: `m·g/2` per rotor, clamped to
    /// [f_min, f_max] (0.73575 N for the ETH tailsitter at g = 9.81).
    pub fn hover_thrust(&self, gravity: f64) -> f64 {
        (self.body.mass() * gravity / 2.0).clamp(self.f_min, self.f_max)
    }

    /// `eth_vtol_param` (identical in both stored `VtolsConfig.jl` versions).
    pub fn eth_vtol() -> Self {
        VtolParams {
            air_density: 1.2,
            prop_disk: 0.0133,
            kp1: 1e-4,
            b_pitch: 7.46e-6,
            b_yaw: 4.12e-6,
            b_roll: 3.19e-6,
            c_pitch: 2.18e-4,
            c_roll: 3.18e-4,
            torque_to_thrust: 8.72e-3,
            prop_distance: 0.14,
            kl1: 1e-1,
            kl2: 1e-1,
            kl3: 0.0,
            kd1: 1e-4,
            kd2: 1e-4,
            kd3: 0.0,
            f_min: 0.1,
            f_max: 1.2,
            delta_min: -0.87,
            delta_max: 0.79,
            cw: 1.15,
            body: diag_body(0.150, [4.62e-4, 2.32e-3, 1.87e-3], [0.0; 3]),
        }
    }

    /// `brett_vtol3_param` (upstream Flyonic 5a2108f; its PWM scale/shift/delay keys are read by no
    /// model and are omitted).
    pub fn brett_vtol3() -> Self {
        VtolParams {
            prop_disk: 0.086,
            prop_distance: 0.50,
            f_max: 80.0,
            delta_min: -1.0,
            delta_max: 1.0,
            body: diag_body(2.285, [0.09841, 0.04561, 0.07320], [0.00957, 0.01616, 0.03822]),
            ..Self::eth_vtol()
        }
    }

    /// Check every value: finite, ρ > 0, A_d > 0, 0 ≤ f_min ≤ f_max, δ_min ≤ δ_max.
    pub fn validate(&self) -> Result<()> {
        let named = [
            ("air_density", self.air_density),
            ("prop_disk", self.prop_disk),
            ("kp1", self.kp1),
            ("b_pitch", self.b_pitch),
            ("b_yaw", self.b_yaw),
            ("b_roll", self.b_roll),
            ("c_pitch", self.c_pitch),
            ("c_roll", self.c_roll),
            ("torque_to_thrust", self.torque_to_thrust),
            ("prop_distance", self.prop_distance),
            ("kl1", self.kl1),
            ("kl2", self.kl2),
            ("kl3", self.kl3),
            ("kd1", self.kd1),
            ("kd2", self.kd2),
            ("kd3", self.kd3),
            ("f_min", self.f_min),
            ("f_max", self.f_max),
            ("delta_min", self.delta_min),
            ("delta_max", self.delta_max),
            ("cw", self.cw),
        ];
        all_finite(&named)?;
        positive("air_density", self.air_density)?;
        positive("prop_disk", self.prop_disk)?;
        if self.f_min < 0.0 {
            // A negative thrust makes the slip-stream airspeed sqrt(2 f/(ρ A_d) + …) NaN.
            return Err(Error::invalid("f_min", self.f_min, "must be >= 0 [N]"));
        }
        ordered("f_min", self.f_min, "f_max", self.f_max)?;
        ordered("delta_min", self.delta_min, "delta_max", self.delta_max)
    }
}

/// Thrust and reaction-torque polynomial of one Crazyflie motor (Förster 2015), docs/models.md:
/// `T = a·p² + b·p + c`, `Q = torque_per_thrust·T + d`, `p` clamped to `[0, pwm_max]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrustCoefficients {
    /// Quadratic thrust coefficient a [N/PWM²].
    pub a: f64,
    /// Linear thrust coefficient b [N/PWM].
    pub b: f64,
    /// Constant thrust c \[N\] (the thrust floor at PWM 0).
    pub c: f64,
    /// Constant reaction torque d [N·m].
    pub d: f64,
    /// Reaction torque per thrust [N·m/N].
    pub torque_per_thrust: f64,
    /// Moment arm of the roll/pitch torques \[m\].
    pub arm: f64,
    /// Largest PWM command.
    pub pwm_max: f64,
}

/// Which Crazyflie coefficient set (docs/models.md; docs/quirks.md, Q2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Coefficients {
    /// Upstream 90b8b56 "corrected quadcopter model": 1e-x factors, J0·1e-6, damping 1e-8 (latest files).
    #[default]
    Corrected,
    /// Upstream 8f2e4b1: 10e-x factors (10× larger), J0·1e-5, damping 1e-7.
    Uncorrected,
}

/// Parameters of the Crazyflie 2.0 model `crazyflie_model` and its rigid body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrazyflieParams {
    /// Motor polynomial.
    pub thrust: ThrustCoefficients,
    /// Rigid-body parameters.
    pub body: Body,
}

impl CrazyflieParams {
    /// `crazyflie_param` of VtolsConfig 1a03226 with the corrected coefficients of VtolModel 3221d22.
    pub fn crazyflie() -> Self {
        CrazyflieParams {
            thrust: ThrustCoefficients {
                a: 2.130295 * 1e-11,
                b: 1.032633 * 1e-6,
                c: 5.484560 * 1e-4,
                d: 1.563383 * 1e-5,
                torque_per_thrust: 0.005964552,
                arm: 0.05,
                pwm_max: 65535.0,
            },
            body: crazyflie_body(1e-6, 1.0 * 1e-8),
        }
    }

    /// The earlier set: VtolsConfig 5b64813 (J0 .* 10e-6, damping 1.0*10e-8) with the 10e-x thrust factors.
    pub fn crazyflie_uncorrected() -> Self {
        CrazyflieParams {
            thrust: ThrustCoefficients {
                a: 2.130295 * 10e-11,
                b: 1.032633 * 10e-6,
                c: 5.484560 * 10e-4,
                d: 1.563383 * 10e-5,
                ..Self::crazyflie().thrust
            },
            body: crazyflie_body(10e-6, 1.0 * 10e-8),
        }
    }

    /// The named set.
    pub fn with_coefficients(c: Coefficients) -> Self {
        match c {
            Coefficients::Corrected => Self::crazyflie(),
            Coefficients::Uncorrected => Self::crazyflie_uncorrected(),
        }
    }

    /// Check the polynomial: finite, pwm_max > 0, arm > 0.
    pub fn validate(&self) -> Result<()> {
        let t = &self.thrust;
        all_finite(&[
            ("thrust.a", t.a),
            ("thrust.b", t.b),
            ("thrust.c", t.c),
            ("thrust.d", t.d),
            ("thrust.torque_per_thrust", t.torque_per_thrust),
            ("thrust.arm", t.arm),
            ("thrust.pwm_max", t.pwm_max),
        ])?;
        positive("thrust.pwm_max", t.pwm_max)?;
        positive("thrust.arm", t.arm)
    }
}

/// Parameters of the simplified "brett" VTOL3 model `MC_model` (`brett_simple_MC`, upstream 5a2108f).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct McParams {
    /// Flap → pitch gain: `τ_pitch = c_pitch·(a4·a2 + a3·a1)`.
    pub c_pitch: f64,
    /// Flap → roll gain: `τ_roll = c_roll·(a3·a1 − a4·a2)`.
    pub c_roll: f64,
    /// Propeller offset l \[m\]: `τ_yaw = (l − prop_shift)·a2 − (l + prop_shift)·a1`.
    pub prop_distance: f64,
    /// Asymmetry of the propeller offsets \[m\] (see `prop_distance`).
    pub prop_shift: f64,
    /// Pitching-moment coefficient: `m_pitch = kp1·sin α·ν²`.
    pub kp1: f64,
    /// PWM → motor force scale: `a1 = (p1 − f_shift)·f_scale`, `a2 = (p2 − f_shift)·f_scale`.
    pub f_scale: f64,
    /// PWM → flap scale: `a3 = (p3 − δr_shift)·δ_scale`, `a4 = −(p4 − δl_shift)·δ_scale`.
    pub delta_scale: f64,
    /// PWM offset of both motors (see `f_scale`).
    pub f_shift: f64,
    /// PWM offset of the left flap (see `delta_scale`).
    pub delta_l_shift: f64,
    /// PWM offset of the right flap (see `delta_scale`).
    pub delta_r_shift: f64,
    /// Flat-plate drag coefficient (read by no model).
    pub cw: f64,
    /// Air density [kg/m³] (read by no model).
    pub air_density: f64,
    /// Rigid-body parameters.
    pub body: Body,
}

impl McParams {
    /// `brett_simple_MC` ("manuell optimierte Parameter").
    pub fn brett_simple_mc() -> Self {
        McParams {
            c_pitch: 1.218,
            c_roll: 0.024,
            prop_distance: 0.51,
            prop_shift: 0.012,
            kp1: 0.022,
            f_scale: 0.018,
            delta_scale: 0.00036,
            f_shift: 1100.0,
            delta_l_shift: 1527.0,
            delta_r_shift: 1320.0,
            cw: 1.15,
            air_density: 1.2,
            body: diag_body(2.285, [0.09841, 0.04561, 0.07320], [0.00957, 0.01616, 0.03822]),
        }
    }

    /// Check every value is finite.
    pub fn validate(&self) -> Result<()> {
        all_finite(&[
            ("c_pitch", self.c_pitch),
            ("c_roll", self.c_roll),
            ("prop_distance", self.prop_distance),
            ("prop_shift", self.prop_shift),
            ("kp1", self.kp1),
            ("f_scale", self.f_scale),
            ("delta_scale", self.delta_scale),
            ("f_shift", self.f_shift),
            ("delta_l_shift", self.delta_l_shift),
            ("delta_r_shift", self.delta_r_shift),
            ("cw", self.cw),
            ("air_density", self.air_density),
        ])
    }
}

/// A parameter set that can be loaded from TOML and validated.
pub trait ParamSet: Sized + Serialize + serde::de::DeserializeOwned {
    /// Validate every field (the body is validated when it is built).
    fn check(&self) -> Result<()>;

    /// Parse TOML text; `origin` names the source in errors.
    fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let p: Self = toml::from_str(text).map_err(|e| Error::Parse {
            path: origin.into(),
            message: e.to_string(),
        })?;
        p.check()?;
        Ok(p)
    }

    /// Start from `self` (e.g. a built-in set) and override only the keys present in `text`;
    /// nested tables (`[body]`, `[thrust]`) merge key by key. Unknown keys are errors.
    ///
    /// ```
    /// use flyonic::sim::params::{ParamSet, VtolParams};
    ///
    /// let base = VtolParams::eth_vtol();
    /// let p = base.overridden_by_toml("f_max = 1.5\n[body]\nmass = 0.2\n", "inline").unwrap();
    /// assert_eq!((p.f_max, p.body.mass()), (1.5, 0.2));
    /// assert_eq!(p.body.inertia(), base.body.inertia()); // keys not named keep their value
    /// assert!(base.overridden_by_toml("gravity = 9.81", "inline").is_err()); // not a field
    /// assert!(base.overridden_by_toml("f_min = 2.0", "inline").is_err()); // f_min > f_max
    /// ```
    fn overridden_by_toml(&self, text: &str, origin: &str) -> Result<Self> {
        let parse_err = |message: String| Error::Parse {
            path: origin.into(),
            message,
        };
        let mut base = toml::Value::try_from(self).map_err(|e| parse_err(e.to_string()))?;
        let patch: toml::Value = toml::from_str(text).map_err(|e| parse_err(e.to_string()))?;
        merge_toml(&mut base, patch);
        let p: Self = base
            .try_into()
            .map_err(|e: toml::de::Error| parse_err(e.to_string()))?;
        p.check()?;
        Ok(p)
    }

    /// Read and validate a TOML file (a regular file of at most [`crate::io::MAX_CONFIG_BYTES`]).
    fn from_toml_file(path: &Path) -> Result<Self> {
        let text = crate::io::read_config_text(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }
}

impl ParamSet for VtolParams {
    fn check(&self) -> Result<()> {
        self.validate()
    }
}
impl ParamSet for CrazyflieParams {
    fn check(&self) -> Result<()> {
        self.validate()
    }
}
impl ParamSet for McParams {
    fn check(&self) -> Result<()> {
        self.validate()
    }
}

fn merge_toml(base: &mut toml::Value, patch: toml::Value) {
    match (base, patch) {
        (toml::Value::Table(b), toml::Value::Table(p)) => {
            for (k, v) in p {
                match b.get_mut(&k) {
                    Some(slot) => merge_toml(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

fn all_finite(named: &[(&str, f64)]) -> Result<()> {
    for (name, v) in named {
        crate::error::ensure_finite(name, *v)?;
    }
    Ok(())
}

fn positive(name: &str, v: f64) -> Result<()> {
    if v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(name, v, "must be > 0"))
    }
}

fn ordered(lo_name: &str, lo: f64, hi_name: &str, hi: f64) -> Result<()> {
    if lo <= hi {
        Ok(())
    } else {
        Err(Error::invalid(
            lo_name,
            lo,
            format!("must be <= {hi_name} = {hi}"),
        ))
    }
}
