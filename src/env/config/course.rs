//! Where an episode's course and start come from (the `[waypoints]` and `[initial]` tables of an env
//! config, docs/environments.md and docs/paths.md): a named generator or fixed points, and the
//! start state.

use crate::error::{Error, Result};
use crate::sim::path::{Increment, WaypointGenerator};
use crate::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// Named waypoint sources (docs/paths.md, docs/environments.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GeneratorKind {
    /// `generate_trajectory` 3D: increments (U(−3,3), U(−3,3), U(0.5,3)).
    Spatial,
    /// `generate_trajectory_2D`: increments (U(−7,7), 0, U(1.5,7)), y = 0 (the 2D default).
    Planar,
    /// Utils 15bd1f0 2D `generate_trajectory`: increments U(1.5,7) in x and z, y = 0.
    PlanarForward,
    /// `generate_straight_trajectory` (office-like, horizontal): start (11, 3, 0.4),
    /// increments (U(−8,0), U(−4,4), 0).
    Horizontal,
    /// The tailsitter's 3D courses (vtol3d, not in the original): increments (U(−7,7), U(−7,7),
    /// U(1.5,7)).
    VtolSpatial,
    /// No preset: `start`, `x`, `y`, `z` and `flatten_y` must all be given.
    Custom,
    /// A fixed list `points` of N + 1 points (the office track is one).
    Fixed,
}

/// One coordinate increment of a generator: `[lo, hi]` (uniform) or a number (constant).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RangeSpec {
    /// `w_i = w_{i−1} + U(lo, hi)`.
    Uniform([f64; 2]),
    /// `w_i = w_{i−1} + c`.
    Constant(f64),
}

impl From<RangeSpec> for Increment {
    fn from(r: RangeSpec) -> Increment {
        match r {
            RangeSpec::Uniform([lo, hi]) => Increment::Uniform { lo, hi },
            RangeSpec::Constant(c) => Increment::Constant(c),
        }
    }
}

impl From<Increment> for RangeSpec {
    fn from(i: Increment) -> RangeSpec {
        match i {
            Increment::Uniform { lo, hi } => RangeSpec::Uniform([lo, hi]),
            Increment::Constant(c) => RangeSpec::Constant(c),
        }
    }
}

/// Where the waypoints of each episode come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointConfig {
    /// The preset (or `custom` / `fixed`).
    pub generator: GeneratorKind,
    /// Override of the first point (generators only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<[f64; 3]>,
    /// Override of the x increment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<RangeSpec>,
    /// Override of the y increment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<RangeSpec>,
    /// Override of the z increment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<RangeSpec>,
    /// Override of "set y = 0 after drawing".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flatten_y: Option<bool>,
    /// The N + 1 points of `generator = "fixed"` (the last one is the dummy point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 3]>>,
}

impl WaypointConfig {
    /// A preset generator without overrides.
    pub fn preset(generator: GeneratorKind) -> Self {
        WaypointConfig {
            generator,
            start: None,
            x: None,
            y: None,
            z: None,
            flatten_y: None,
            points: None,
        }
    }

    /// A fixed list of N + 1 points.
    pub fn fixed(points: &[Vec3]) -> Self {
        WaypointConfig {
            points: Some(points.iter().map(|p| [p.x, p.y, p.z]).collect()),
            ..Self::preset(GeneratorKind::Fixed)
        }
    }

    /// The resolved source: a generator (preset plus overrides) or the fixed points.
    pub fn resolve(&self) -> Result<WaypointSource> {
        let base = match self.generator {
            GeneratorKind::Spatial => Some(WaypointGenerator::spatial()),
            GeneratorKind::Planar => Some(WaypointGenerator::planar()),
            GeneratorKind::PlanarForward => Some(WaypointGenerator::planar_forward()),
            GeneratorKind::Horizontal => Some(WaypointGenerator::horizontal()),
            GeneratorKind::VtolSpatial => Some(WaypointGenerator::vtol_spatial()),
            GeneratorKind::Custom => None,
            GeneratorKind::Fixed => {
                for (name, given) in [
                    ("start", self.start.is_some()),
                    ("x", self.x.is_some()),
                    ("y", self.y.is_some()),
                    ("z", self.z.is_some()),
                    ("flatten_y", self.flatten_y.is_some()),
                ] {
                    if given {
                        return Err(Error::invalid(
                            format!("waypoints.{name}"),
                            "given",
                            "is a generator setting; not allowed with generator = \"fixed\"",
                        ));
                    }
                }
                let pts = self.points.as_ref().ok_or_else(|| {
                    Error::invalid(
                        "waypoints.points",
                        "missing",
                        "generator = \"fixed\" needs points = [[x, y, z], ...] (N + 1 points)",
                    )
                })?;
                return Ok(WaypointSource::Fixed(
                    pts.iter().map(|p| Vec3::from(*p)).collect(),
                ));
            }
        };
        if self.points.is_some() {
            return Err(Error::invalid(
                "waypoints.points",
                "given",
                "only allowed with generator = \"fixed\"",
            ));
        }
        let g = match base {
            Some(mut g) => {
                if let Some(s) = self.start {
                    g.start = s;
                }
                for (axis, r) in [self.x, self.y, self.z].into_iter().enumerate() {
                    if let Some(r) = r {
                        g.increments[axis] = r.into();
                    }
                }
                if let Some(f) = self.flatten_y {
                    g.flatten_y = f;
                }
                g
            }
            None => {
                let need = |name: &str| {
                    Error::invalid(
                        format!("waypoints.{name}"),
                        "missing",
                        "generator = \"custom\" needs start, x, y, z and flatten_y",
                    )
                };
                WaypointGenerator {
                    start: self.start.ok_or_else(|| need("start"))?,
                    increments: [
                        self.x.ok_or_else(|| need("x"))?.into(),
                        self.y.ok_or_else(|| need("y"))?.into(),
                        self.z.ok_or_else(|| need("z"))?.into(),
                    ],
                    flatten_y: self.flatten_y.ok_or_else(|| need("flatten_y"))?,
                }
            }
        };
        g.validate("waypoints")?;
        let can_move = g.increments.iter().enumerate().any(|(axis, inc)| {
            let flattened = axis == 1 && g.flatten_y;
            !flattened
                && match *inc {
                    Increment::Uniform { lo, hi } => lo != 0.0 || hi != 0.0,
                    Increment::Constant(c) => c != 0.0,
                }
        });
        if !can_move {
            return Err(Error::invalid(
                "waypoints",
                "all increments 0",
                "at least one coordinate increment must be non-zero (equal consecutive waypoints \
                 make a zero-length segment)",
            ));
        }
        Ok(WaypointSource::Generator(g))
    }
}

/// Resolved waypoint source.
#[derive(Debug, Clone, PartialEq)]
pub enum WaypointSource {
    /// Drawn anew at every reset.
    Generator(WaypointGenerator),
    /// The same N + 1 points at every reset.
    Fixed(Vec<Vec3>),
}

/// The named start position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NamedStart {
    /// Start at the first waypoint (the office reset `x_W = waypoints[1]`).
    FirstWaypoint,
}

/// Initial position: a point or the first waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum StartPosition {
    /// A fixed point in W \[m\] (3D and 2D resets: the origin).
    Point([f64; 3]),
    /// A named position.
    Named(NamedStart),
}

/// The state every episode starts from (docs/environments.md, Reset); t = 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// Start position.
    pub position: StartPosition,
    /// Attitude `R_W` as rows (columns are the body axes in W). Must be a rotation (to 1e-9).
    pub rotation: [[f64; 3]; 3],
    /// Body velocity `v_B` \[m/s\].
    #[serde(default)]
    pub velocity_b: [f64; 3],
    /// Body rate `ω_B` \[rad/s\].
    #[serde(default)]
    pub omega_b: [f64; 3],
}

/// The 2D reset attitude `RotZ(−π/2)·RotY(−π/2)·RotX(π)` as its exact matrix
/// `[0 −1 0; 0 0 −1; 1 0 0]`: body x (thrust) → world +z, body y → world −x, body z → world −y.
pub const VTOL2D_ROTATION: [[f64; 3]; 3] = [[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]];

pub(super) const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

impl InitialState {
    /// The rotation as a matrix.
    pub fn rotation_matrix(&self) -> Mat3 {
        let r = &self.rotation;
        Mat3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        )
    }
}
