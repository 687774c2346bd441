//! Environment configuration: everything a researcher varies, as one typed struct loadable from
//! TOML (docs/environments.md). Every field has the faithful default of the chosen environment; a TOML file
//! names the environment and overrides only what it lists.
//!
//! ```toml
//! env = "quadrotor3d"          # quadrotor3d | vtol2d | office
//! phase = "fast"               # slow | fast (docs/environments.md, Reward)
//! gravity = true               # true = (0, 0, −9.81), false = off, or a vector [gx, gy, gz]
//! coefficients = "corrected"   # Crazyflie set: corrected | uncorrected (not for vtol2d)
//! r_tol = 0.5                  # waypoint acceptance radius [m]
//! num_waypoints = 4            # N, the start point included (≥ 2)
//! off_path_limit = 5.0         # termination distance from the path [m] (1.0 in the latest notebook)
//! time_limit_per_waypoint = 3.0
//! dt = 0.025
//! next_next_after_last = "keep"  # keep | zero (observation 19–21 / 10–11 after the last waypoint)
//! crash_penalty = 0.0          # shaping, off by default: paid once when an episode ends by a failure
//! time_penalty = 0.0           # shaping, off by default: paid in every step
//! waypoint_bonus = "distance"  # distance | flat (shaping): r_wp = exp(−d/r_tol) or 1
//! rotation_coefficients = "series"  # series | quotient: how sin n/n, (1 − cos n)/n² are evaluated
//! velocity_frame = "body"      # body | world (quadrotors): v_B or R_W·v_B in observation 10–12
//!
//! [fast]                       # the phase constants of the reward
//! v_max = 30.0
//!
//! [waypoints]                  # spatial | planar | planar_forward | horizontal | custom | fixed
//! generator = "spatial"
//! z = [0.5, 2.0]               # override one range of the preset: [lo, hi], or a number (constant)
//!
//! [initial]
//! position = [0.0, 0.0, 0.0]   # or "first_waypoint"
//!
//! # [wing]                     # env = "vtol3d" only, off by default: terms its model lacks
//! # side_force = 0.025         # k_Y [N·s²/m²]: F_y = −k_Y·v_y·|v_y|
//! # stall = { angle = 0.26 }   # the lift polynomial past α₀ blended to post_stall = 0.5 of itself
//! ```

mod course;

use crate::env::kind::EnvKind;
use crate::env::perturb::config::{Delay, Motor, Noise, Randomize};
use crate::env::reference_starts::ReferenceStarts;
use crate::env::reward::WaypointBonus;
pub use crate::env::reward::{Phase, PhaseParams};
use crate::error::{Error, Result};
use crate::io::number_text::num;
use crate::sim::integrate::{RotationCoefficients, GRAVITY_W};
use crate::sim::model::WingTerms;
use crate::sim::params::Coefficients;
use crate::sim::path::{office_track, OFFICE_TARGETS};
use crate::Vec3;
use course::IDENTITY;
pub use course::{
    GeneratorKind, InitialState, NamedStart, RangeSpec, StartPosition, WaypointConfig, WaypointSource,
    VTOL2D_ROTATION,
};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::Path;

/// What the observation entries 19–21 (3D) / 10–11 (2D), "next waypoint → the one after",
/// hold once the last waypoint has been reached (docs/environments.md, Observation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NextNextAfterLast {
    /// Keep their previous values (the .jl scripts update the vector in place).
    #[default]
    Keep,
    /// Set them to 0 (the latest 3D notebook rebuilds the vector every step).
    Zero,
}

/// What the observation entries 19–21 (3D) / 10–11 (2D), "next waypoint → the one after", hold
/// while the current target is the last one (docs/environments.md, Observation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FinalLookahead {
    /// `w_dummy − w_last`, the course's dummy point (the original): a turn that no flight takes,
    /// since reaching the last target ends the episode.
    #[default]
    Dummy,
    /// `w_last − w_prev`, the last segment continued straight (improvement): nothing follows the
    /// last target, so there is no turn to slow down for.
    Straight,
}

fn default_lookahead_targets() -> usize {
    2
}

/// The frame of the velocity in observation entries 9–11 (0-based; env key `velocity_frame`;
/// docs/environments.md, Observation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityFrame {
    /// `v_B`, the body frame (the original).
    #[default]
    Body,
    /// `v_W = R_W·v_B`, the world frame (improvement, quadrotor envs only): the frame of the
    /// target entries beside it, so that the network need not rotate `v_B` by the attitude
    /// entries before comparing it with the targets.
    World,
}

impl VelocityFrame {
    /// The name used in config files and messages.
    pub fn name(self) -> &'static str {
        match self {
            VelocityFrame::Body => "body",
            VelocityFrame::World => "world",
        }
    }
}

/// Gravity as written in a file: `true` (= (0, 0, −9.81)), `false` (= 0) or a vector.
#[derive(Deserialize)]
#[serde(untagged)]
enum GravitySpec {
    Switch(bool),
    Vector([f64; 3]),
}

fn gravity_from_spec<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<[f64; 3], D::Error> {
    Ok(match GravitySpec::deserialize(d)? {
        GravitySpec::Switch(true) => GRAVITY_W.into(),
        GravitySpec::Switch(false) => [0.0; 3],
        GravitySpec::Vector(v) => v,
    })
}

/// The full configuration of one environment. Build it with [`EnvConfig::quadrotor3d`],
/// [`EnvConfig::vtol2d`], [`EnvConfig::office`] or [`EnvConfig::from_toml_str`]; check it with
/// [`EnvConfig::validate`] (the environment constructors do).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    /// Which environment.
    pub env: EnvKind,
    /// Reward phase.
    pub phase: Phase,
    /// Constants of the slow phase.
    pub slow: PhaseParams,
    /// Constants of the fast phase.
    pub fast: PhaseParams,
    /// Gravity acceleration in W \[m/s²\]; `true`/`false` in a file mean (0, 0, −9.81)/(0, 0, 0).
    /// Default on (docs/quirks.md, Q1: the one readable copy of `RigidBodies.jl` has it off).
    /// `‖gravity‖ ≤ MAX_GRAVITY`.
    #[serde(deserialize_with = "gravity_from_spec")]
    pub gravity: [f64; 3],
    /// Crazyflie coefficient set (thrust polynomial, inertia and damping together); quadrotors only.
    pub coefficients: Coefficients,
    /// Waypoint acceptance radius r_tol \[m\] (reached when ‖x − w‖ < r_tol), in `(0, MAX_R_TOL]`.
    pub r_tol: f64,
    /// N, the number of waypoints including the start point (the course has N + 1 points).
    pub num_waypoints: usize,
    /// Waypoint source.
    pub waypoints: WaypointConfig,
    /// The episode ends when ‖x − φ‖ exceeds this \[m\].
    pub off_path_limit: f64,
    /// The episode ends when t > N · this \[s\].
    pub time_limit_per_waypoint: f64,
    /// Time step Δt \[s\], at most [`MAX_DT`]; the time limit may last at most
    /// [`MAX_EPISODE_STEPS`] steps.
    pub dt: f64,
    /// The start state.
    pub initial: InitialState,
    /// Observation entries after the last waypoint.
    pub next_next_after_last: NextNextAfterLast,
    /// Observation entries "the waypoint after the next" while the next is the last one:
    /// `dummy` (default, the original) or `straight` (improvement).
    #[serde(default)]
    pub final_lookahead: FinalLookahead,
    /// How many targets ahead the observation shows: 2 (default, the original: the next target
    /// and the one after) or 3 (improvement, quadrotor envs only): entries 0 and 1 then hold the
    /// horizontal part of the third target's segment instead of the world x and y
    /// (docs/environments.md, Observation).
    #[serde(default = "default_lookahead_targets")]
    pub lookahead_targets: usize,
    /// The frame of the observed velocity: `body` (default, the original's `v_B`) or `world`
    /// (improvement, quadrotor envs only: `R_W·v_B` in the same entries).
    #[serde(default)]
    pub velocity_frame: VelocityFrame,
    /// Improvement, off by default: project R back onto SO(3) after each step.
    pub orthonormalize: bool,
    /// How the rotation update evaluates `sin n / n` and `(1 − cos n)/n²`: `series` (default) or
    /// `quotient` (the original's expression; equal to a few ulp, see [`RotationCoefficients`]).
    #[serde(default)]
    pub rotation_coefficients: RotationCoefficients,
    /// Reward shaping, off by default (0; the original has no such term): subtracted once from the
    /// reward of the step that ends an episode by a failure ([`crate::env::EndReason::is_failure`]:
    /// `body_rate`, `speed`, `crashed`, `off_path`, `non_finite`, `invalid_action`), never for
    /// success or the time limit. `≥ 0`.
    pub crash_penalty: f64,
    /// Reward shaping, off by default (0; the original has no such term): subtracted from the
    /// reward of every step, so that each step an episode lasts costs this much. `≥ 0`.
    #[serde(default)]
    pub time_penalty: f64,
    /// Shape of the waypoint bonus: `distance` (default, the original's `exp(−d/r_tol)`) or `flat`
    /// (reward shaping: the full k_wp anywhere inside the ball).
    #[serde(default)]
    pub waypoint_bonus: WaypointBonus,
    /// Domain randomisation, off by default (`None`; an empty table draws nothing): per-episode
    /// scales of the model's nominal values (docs/environments.md, Domain randomisation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomize: Option<Randomize>,
    /// Observation and action noise, off by default (docs/environments.md, Observation and action noise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<Noise>,
    /// First-order motor model, off by default (docs/environments.md, Motor dynamics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor: Option<Motor>,
    /// Action delay, off by default (docs/environments.md, Action delay).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay: Option<Delay>,
    /// Reference-state initialisation, a training device, off by default (docs/environments.md,
    /// Reference starts): with this probability a reset starts from a state of a recorded lap of
    /// the fixed course. Needs fixed waypoints and none of `randomize`, `noise`, `motor`, `delay`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_starts: Option<ReferenceStarts>,
    /// The side force and the stall added to the tailsitter's model, `vtol3d` only, off by default
    /// (`None`, the model as it is; docs/models.md, "Side force and stall").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wing: Option<WingTerms>,
}

impl EnvConfig {
    /// `RL_PPO_quadcopter_3D`: Crazyflie (corrected coefficients), r_tol 0.5, N = 4, spatial
    /// generator, start at rest at the origin with R = I, slow phase, gravity on.
    pub fn quadrotor3d() -> Self {
        EnvConfig {
            env: EnvKind::Quadrotor3d,
            phase: Phase::Slow,
            slow: PhaseParams::SLOW,
            fast: PhaseParams::FAST,
            gravity: GRAVITY_W.into(),
            coefficients: Coefficients::Corrected,
            r_tol: 0.5,
            num_waypoints: 4,
            waypoints: WaypointConfig::preset(GeneratorKind::Spatial),
            off_path_limit: 5.0,
            time_limit_per_waypoint: 3.0,
            dt: 0.025,
            initial: InitialState {
                position: StartPosition::Point([0.0; 3]),
                rotation: IDENTITY,
                velocity_b: [0.0; 3],
                omega_b: [0.0; 3],
            },
            next_next_after_last: NextNextAfterLast::Keep,
            final_lookahead: FinalLookahead::Dummy,
            lookahead_targets: 2,
            velocity_frame: VelocityFrame::Body,
            orthonormalize: false,
            rotation_coefficients: RotationCoefficients::Series,
            crash_penalty: 0.0,
            time_penalty: 0.0,
            waypoint_bonus: WaypointBonus::Distance,
            randomize: None,
            noise: None,
            motor: None,
            delay: None,
            reference_starts: None,
            wing: None,
        }
    }

    /// `RL_2D_elektra_PPO`: ETH tailsitter in the x–z plane, r_tol 1.0, N = 4,
    /// `generate_trajectory_2D`, start at the origin with the nose up ([`VTOL2D_ROTATION`]).
    pub fn vtol2d() -> Self {
        EnvConfig {
            env: EnvKind::Vtol2d,
            r_tol: 1.0,
            waypoints: WaypointConfig::preset(GeneratorKind::Planar),
            initial: InitialState {
                rotation: VTOL2D_ROTATION,
                ..Self::quadrotor3d().initial
            },
            ..Self::quadrotor3d()
        }
    }

    /// Vtol3d (not in the original): the tailsitter of [`EnvConfig::vtol2d`] in full 3D, r_tol
    /// 1.0, N = 4, the `vtol_spatial` generator, start at the origin with the nose up.
    pub fn vtol3d() -> Self {
        EnvConfig {
            env: EnvKind::Vtol3d,
            waypoints: WaypointConfig::preset(GeneratorKind::VtolSpatial),
            ..Self::vtol2d()
        }
    }

    /// `RL_PPO_quadcopter_3D_office`: the fixed office track (N = 9, time limit 27 s), starting at
    /// its first point (11, 3, 0.4).
    pub fn office() -> Self {
        EnvConfig {
            env: EnvKind::Office,
            num_waypoints: OFFICE_TARGETS,
            waypoints: WaypointConfig::fixed(&office_track()),
            initial: InitialState {
                position: StartPosition::Named(NamedStart::FirstWaypoint),
                ..Self::quadrotor3d().initial
            },
            ..Self::quadrotor3d()
        }
    }

    /// The faithful default of `kind`.
    pub fn default_for(kind: EnvKind) -> Self {
        match kind {
            EnvKind::Quadrotor3d => Self::quadrotor3d(),
            EnvKind::Vtol2d => Self::vtol2d(),
            EnvKind::Office => Self::office(),
            EnvKind::Vtol3d => Self::vtol3d(),
        }
    }

    /// Constants of the active phase.
    pub fn phase_params(&self) -> &PhaseParams {
        match self.phase {
            Phase::Slow => &self.slow,
            Phase::Fast => &self.fast,
        }
    }

    /// The options of `rigid_body_simple` this config sets: gravity, `orthonormalize` and
    /// `rotation_coefficients` (the env's step and [`crate::env::transition::Transition`]).
    pub fn simple_options(&self) -> crate::sim::integrate::SimpleOptions {
        crate::sim::integrate::SimpleOptions {
            gravity_w: self.gravity_w(),
            orthonormalize: self.orthonormalize,
            rotation_coefficients: self.rotation_coefficients,
        }
    }

    /// Gravity as a vector.
    pub fn gravity_w(&self) -> Vec3 {
        Vec3::from(self.gravity)
    }

    /// Time limit `N · time_limit_per_waypoint` \[s\] (the episode ends when t exceeds it).
    pub fn time_limit(&self) -> f64 {
        self.num_waypoints as f64 * self.time_limit_per_waypoint
    }

    /// Parse a TOML config: `env` (required) picks the defaults, every other key overrides.
    /// Tables merge key by key, except that a `[waypoints]` table naming a `generator` replaces
    /// the default waypoint source. Unknown keys and invalid values are errors naming the field.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let patch: toml::Table = toml::from_str(text).map_err(|e| Error::Parse {
            path: origin.into(),
            message: e.to_string(),
        })?;
        Self::from_table(&patch, origin)
    }

    /// [`EnvConfig::from_toml_str`] of a table already parsed (an `[env]` table of a training
    /// config, a curriculum phase's overlay): merged as it is, with no round trip through text.
    pub fn from_table(patch: &toml::Table, origin: &str) -> Result<Self> {
        let parse_err = |message: String| Error::Parse {
            path: origin.into(),
            message,
        };
        let kind = match patch.get("env") {
            None => {
                return Err(Error::invalid(
                    "env",
                    "missing",
                    "must name the environment: \"quadrotor3d\", \"vtol2d\" or \"office\"",
                ))
            }
            Some(v) => EnvKind::deserialize(v.clone()).map_err(|_| {
                Error::invalid(
                    "env",
                    v.to_string(),
                    "must be \"quadrotor3d\", \"vtol2d\", \"office\" or \"vtol3d\"",
                )
            })?,
        };
        if kind.is_tailsitter() && patch.contains_key("coefficients") {
            return Err(Error::invalid(
                "coefficients",
                patch["coefficients"].to_string(),
                format!(
                    "selects the Crazyflie set; {} flies the ETH tailsitter (remove the key)",
                    kind.name()
                ),
            ));
        }
        let base = Self::default_for(kind);
        let mut value = toml::Value::try_from(&base).map_err(|e| parse_err(e.to_string()))?;
        merge(&mut value, toml::Value::Table(patch.clone()));
        let cfg: EnvConfig = value
            .try_into()
            .map_err(|e: toml::de::Error| parse_err(e.to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Read and validate a TOML file (see [`EnvConfig::from_toml_str`]; at most
    /// [`crate::io::MAX_CONFIG_BYTES`], a regular file).
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = crate::io::read_config_text(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The config as TOML (every field written out, except `coefficients` for the tailsitter, which
    /// refuses that Crazyflie key), which [`EnvConfig::from_toml_str`] reads back to this config.
    pub fn to_toml_string(&self) -> Result<String> {
        let err = |e: String| Error::Other(format!("cannot write the env config as TOML: {e}"));
        let mut table = toml::Table::try_from(self).map_err(|e| err(e.to_string()))?;
        if self.env.is_tailsitter() {
            table.remove("coefficients");
        }
        toml::to_string(&table).map_err(|e| err(e.to_string()))
    }

    /// Check every value; errors name the field, the value and the allowed range.
    pub fn validate(&self) -> Result<()> {
        self.slow.validate("slow")?;
        self.fast.validate("fast")?;
        for (i, g) in self.gravity.iter().enumerate() {
            crate::error::ensure_finite(&format!("gravity[{i}]"), *g)?;
        }
        let g = self.gravity_w().norm();
        if g > MAX_GRAVITY {
            return Err(Error::invalid(
                "gravity",
                format!("{:?} (‖g‖ = {} m/s²)", self.gravity, num(g)),
                format!("‖gravity‖ must be ≤ {MAX_GRAVITY} m/s² (about 10 g; the faithful value is 9.81)"),
            ));
        }
        in_range(
            "r_tol",
            self.r_tol,
            MAX_R_TOL,
            "m",
            "the faithful radii are 0.5 m and 1 m; a larger one \
             reaches the targets without flying to them",
        )?;
        positive_finite("off_path_limit", self.off_path_limit)?;
        positive_finite("time_limit_per_waypoint", self.time_limit_per_waypoint)?;
        in_range(
            "dt",
            self.dt,
            MAX_DT,
            "s",
            "the faithful step is 0.025 s; the explicit integration of the \
             attitude is not the model on longer steps",
        )?;
        let steps = self.time_limit() / self.dt;
        if steps > MAX_EPISODE_STEPS as f64 {
            return Err(Error::invalid(
                "dt",
                format!("{:?}", self.dt),
                format!(
                    "an episode may last num_waypoints · time_limit_per_waypoint = {:?} s, which is \
                     {steps:.3e} steps of dt; at most {MAX_EPISODE_STEPS} are allowed, so dt must be ≥ {:e} \
                     (or shorten the time limit)",
                    self.time_limit(),
                    self.time_limit() / MAX_EPISODE_STEPS as f64
                ),
            ));
        }
        for (field, v) in [
            ("crash_penalty", self.crash_penalty),
            ("time_penalty", self.time_penalty),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(field, v, "must be finite and >= 0"));
            }
        }
        if !(2..=3).contains(&self.lookahead_targets) {
            return Err(Error::invalid(
                "lookahead_targets",
                self.lookahead_targets,
                "must be 2 (the original) or 3",
            ));
        }
        if self.env.is_planar() {
            self.check_planar()?;
        }
        if !(2..=100_000).contains(&self.num_waypoints) {
            return Err(Error::invalid(
                "num_waypoints",
                self.num_waypoints,
                "must be in 2..=100000 (the start point counts; the course gets one more dummy point)",
            ));
        }
        match self.waypoints.resolve()? {
            WaypointSource::Fixed(points) => {
                if points.len() != self.num_waypoints + 1 {
                    return Err(Error::invalid(
                        "waypoints.points",
                        format!("{} points", points.len()),
                        format!(
                            "must hold num_waypoints + 1 = {} points (the last one is the dummy point)",
                            self.num_waypoints + 1
                        ),
                    ));
                }
                crate::sim::path::check_waypoints("waypoints.points", &points)?;
            }
            WaypointSource::Generator(_) => {}
        }
        let init = &self.initial;
        if let StartPosition::Point(p) = init.position {
            for (i, v) in p.iter().enumerate() {
                crate::error::ensure_finite(&format!("initial.position[{i}]"), *v)?;
            }
        }
        for (i, v) in init.velocity_b.iter().enumerate() {
            crate::error::ensure_finite(&format!("initial.velocity_b[{i}]"), *v)?;
        }
        for (i, v) in init.omega_b.iter().enumerate() {
            crate::error::ensure_finite(&format!("initial.omega_b[{i}]"), *v)?;
        }
        for (i, row) in init.rotation.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                crate::error::ensure_finite(&format!("initial.rotation[{i}][{j}]"), *v)?;
            }
        }
        crate::env::perturb::config::validate(
            self.env,
            self.randomize.as_ref(),
            self.noise.as_ref(),
            self.motor.as_ref(),
        )?;
        if let Some(w) = &self.wing {
            if self.env != EnvKind::Vtol3d {
                return Err(Error::invalid(
                    "wing",
                    "set",
                    format!(
                        "the side force and the stall are terms of vtol3d's wing; {} has none",
                        self.env.name()
                    ),
                ));
            }
            w.validate()?;
        }
        if let Some(rs) = &self.reference_starts {
            rs.validate("reference_starts")?;
            if !matches!(self.waypoints.resolve()?, WaypointSource::Fixed(_)) {
                return Err(Error::invalid(
                    "reference_starts",
                    "set",
                    "needs a fixed course (waypoints.points): a lap is recorded on one course",
                ));
            }
            let on = [
                ("randomize", self.randomize.is_some()),
                ("noise", self.noise.is_some()),
                ("motor", self.motor.is_some()),
                ("delay", self.delay.is_some()),
            ];
            if let Some((name, _)) = on.iter().find(|(_, on)| *on) {
                return Err(Error::invalid(
                    "reference_starts",
                    "set",
                    format!("cannot be combined with [{name}]: the lap is replayed on the nominal model"),
                ));
            }
        }
        let r = init.rotation_matrix();
        let err = crate::sim::rotation::orthonormality_error(&r);
        if err > 1e-9 || r.determinant() <= 0.0 {
            return Err(Error::invalid(
                "initial.rotation",
                format!("{:?}", init.rotation),
                format!(
                    "must be a rotation matrix (RᵀR = I to 1e-9, det = +1); |RᵀR − I| = {err:.3e}, det = {:.6}",
                    r.determinant()
                ),
            ));
        }
        Ok(())
    }
}

/// Largest accepted `‖gravity‖` \[m/s²\]: about 10 g (the faithful 9.81, the Moon's 1.62 and
/// Jupiter's 24.8 all lie inside).
pub const MAX_GRAVITY: f64 = 100.0;

/// Largest accepted acceptance radius `r_tol` \[m\]: ten times the faithful vtol2d radius (1 m;
/// the quadrotors' is 0.5 m). A radius of the course's scale reaches the targets without flying.
pub const MAX_R_TOL: f64 = 10.0;

/// Largest accepted time step `dt` \[s\]: four times the faithful 0.025 s.
pub const MAX_DT: f64 = 0.1;

/// The most steps an episode may take, `time_limit / dt` (so that every episode, and every
/// evaluation, ends in bounded time; the faithful 3D episode is 480 steps).
pub const MAX_EPISODE_STEPS: usize = 10_000_000;

impl EnvConfig {
    /// The rules of a planar kind (vtol2d), all in one place: it flies in the world x–z plane
    /// (every fixed waypoint, a generator's course and the start have y = 0), shows 2 targets
    /// ahead and observes the body-frame velocity.
    fn check_planar(&self) -> Result<()> {
        if self.lookahead_targets == 3 {
            return Err(Error::invalid(
                "lookahead_targets",
                self.lookahead_targets,
                "3 is for the 3D envs (quadrotor3d, office, vtol3d); vtol2d shows 2 targets",
            ));
        }
        if self.velocity_frame == VelocityFrame::World {
            return Err(Error::invalid(
                "velocity_frame",
                "\"world\"",
                "\"world\" is for the 3D envs (quadrotor3d, office, vtol3d); vtol2d observes \"body\"",
            ));
        }
        match self.waypoints.resolve()? {
            WaypointSource::Fixed(points) => {
                if let Some((i, p)) = points.iter().enumerate().find(|(_, p)| p.y != 0.0) {
                    return Err(Error::invalid(
                        format!("waypoints.points[{i}][1]"),
                        p.y,
                        "vtol2d flies in the x–z plane: every waypoint needs y = 0",
                    ));
                }
            }
            WaypointSource::Generator(g) => {
                if !(g.flatten_y && g.start[1] == 0.0) {
                    return Err(Error::invalid(
                        "waypoints.flatten_y",
                        g.flatten_y,
                        "vtol2d flies in the x–z plane: the generator must set y = 0 (flatten_y = true, \
                         start y = 0)",
                    ));
                }
            }
        }
        if let StartPosition::Point(p) = self.initial.position {
            if p[1] != 0.0 {
                return Err(Error::invalid(
                    "initial.position[1]",
                    p[1],
                    "vtol2d flies in the x–z plane: y must be 0",
                ));
            }
        }
        Ok(())
    }
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self::quadrotor3d()
    }
}

fn positive_finite(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(field, v, "must be a finite number > 0"))
    }
}

/// `v` in `(0, max]` (and finite), else an error naming the field, the value and the range with
/// `unit` and `why` the range is what it is.
fn in_range(field: &str, v: f64, max: f64, unit: &str, why: &str) -> Result<()> {
    if v > 0.0 && v <= max {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            num(v),
            format!("must lie in (0, {max}] {unit} ({why})"),
        ))
    }
}

/// Merge `patch` over `base` key by key (tables recursively); a `waypoints` table naming a
/// `generator` replaces the base's waypoint source instead of merging into it. Also used by the
/// trainer to merge a curriculum phase's or the evaluation's env overrides over the run's `[env]`.
pub(crate) fn merge(base: &mut toml::Value, patch: toml::Value) {
    match (base, patch) {
        (toml::Value::Table(b), toml::Value::Table(p)) => {
            for (k, v) in p {
                let replaces_source = k == "waypoints" && v.get("generator").is_some();
                match b.get_mut(&k) {
                    Some(slot) if !replaces_source => merge(slot, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::path::Increment;

    #[test]
    fn defaults_validate() {
        for kind in [
            EnvKind::Quadrotor3d,
            EnvKind::Vtol2d,
            EnvKind::Office,
            EnvKind::Vtol3d,
        ] {
            EnvConfig::default_for(kind).validate().unwrap();
        }
        // Office: N = 9 ⇒ time limit 27 s (docs/environments.md, Termination).
        assert_eq!(EnvConfig::office().time_limit(), 27.0);
        assert_eq!(EnvConfig::quadrotor3d().time_limit(), 12.0);
    }

    #[test]
    fn toml_round_trip_of_every_default() {
        for kind in [
            EnvKind::Quadrotor3d,
            EnvKind::Vtol2d,
            EnvKind::Office,
            EnvKind::Vtol3d,
        ] {
            let cfg = EnvConfig::default_for(kind);
            let text = cfg.to_toml_string().unwrap();
            assert_eq!(EnvConfig::from_toml_str(&text, "t").unwrap(), cfg, "{kind:?}");
        }
    }

    #[test]
    fn toml_overrides_and_switches() {
        let cfg = EnvConfig::from_toml_str(
            "env = \"quadrotor3d\"\nphase = \"fast\"\ngravity = false\noff_path_limit = 1.0\n\
             [fast]\nv_max = 30.0\n[waypoints]\ngenerator = \"spatial\"\nz = [0.5, 2.0]\n",
            "t",
        )
        .unwrap();
        assert_eq!(cfg.phase, Phase::Fast);
        assert_eq!(cfg.gravity, [0.0; 3]);
        assert_eq!(cfg.fast.v_max, 30.0);
        assert_eq!(cfg.fast.v_min, 4.0);
        assert_eq!(cfg.off_path_limit, 1.0);
        match cfg.waypoints.resolve().unwrap() {
            WaypointSource::Generator(g) => {
                assert_eq!(g.increments[2], Increment::Uniform { lo: 0.5, hi: 2.0 });
                assert_eq!(g.increments[0], Increment::Uniform { lo: -3.0, hi: 3.0 });
            }
            other => panic!("{other:?}"),
        }
        // A generator table replaces the office's fixed points instead of merging with them.
        let cfg = EnvConfig::from_toml_str(
            "env = \"office\"\nnum_waypoints = 4\n[waypoints]\ngenerator = \"horizontal\"\n",
            "t",
        )
        .unwrap();
        assert!(matches!(
            cfg.waypoints.resolve().unwrap(),
            WaypointSource::Generator(_)
        ));
        let cfg = EnvConfig::from_toml_str("env = \"vtol2d\"\ngravity = [0.0, 0.0, -1.62]\n", "t").unwrap();
        assert_eq!(cfg.gravity, [0.0, 0.0, -1.62]);
        assert_eq!(cfg.r_tol, 1.0);
    }

    #[test]
    fn invalid_values_name_the_field() {
        let cases = [
            ("env = \"quadrotor3d\"\nr_tol = -1.0\n", "r_tol"),
            ("env = \"quadrotor3d\"\nnum_waypoints = 1\n", "num_waypoints"),
            ("env = \"quadrotor3d\"\ndt = 0.0\n", "dt"),
            ("env = \"quadrotor3d\"\ndt = 1e-300\n", "at most 10000000"),
            ("env = \"quadrotor3d\"\n[slow]\nv_min = 5.0\n", "slow.v_min"),
            ("env = \"quadrotor3d\"\n[waypoints]\ngenerator = \"custom\"\n", "waypoints.start"),
            ("env = \"quadrotor3d\"\n[waypoints]\ngenerator = \"spatial\"\nx = [2.0, 1.0]\n", "lo"),
            ("env = \"office\"\nnum_waypoints = 4\n", "waypoints.points"),
            ("env = \"vtol2d\"\ncoefficients = \"uncorrected\"\n", "coefficients"),
            ("env = \"vtol2d\"\n[waypoints]\ngenerator = \"spatial\"\n", "flatten_y"),
            ("env = \"quadrotor3d\"\n[initial]\nrotation = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]]\n", "initial.rotation"),
            ("env = \"quadrotor3d\"\n[waypoints]\ngenerator = \"fixed\"\npoints = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]]\n", "zero-length"),
            ("r_tol = 1.0\n", "env"),
            ("env = \"quadrotor3d\"\nbogus = 1\n", "bogus"),
            ("env = \"plane\"\n", "env"),
        ];
        for (text, needle) in cases {
            let e = EnvConfig::from_toml_str(text, "t").unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }
}
