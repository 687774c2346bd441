//! The environment kinds (docs/environments.md) and what follows from the kind alone.

use serde::{Deserialize, Serialize};

/// Which environment (docs/environments.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum EnvKind {
    /// Crazyflie 2.0 racing through random 3D waypoints (`RL_PPO_quadcopter_3D`).
    #[serde(rename = "quadrotor3d")]
    #[cfg_attr(feature = "cli", value(name = "quadrotor3d"))]
    Quadrotor3d,
    /// ETH tailsitter restricted to the world x–z plane (`RL_2D_elektra_PPO`).
    #[serde(rename = "vtol2d")]
    #[cfg_attr(feature = "cli", value(name = "vtol2d"))]
    Vtol2d,
    /// The Crazyflie on the fixed nine-waypoint office track (`RL_PPO_quadcopter_3D_office`).
    #[serde(rename = "office")]
    #[cfg_attr(feature = "cli", value(name = "office"))]
    Office,
    /// The ETH tailsitter in full 3D with its wing, through random 3D waypoints (not in the
    /// original: docs/environments.md, Vtol3d).
    #[serde(rename = "vtol3d")]
    #[cfg_attr(feature = "cli", value(name = "vtol3d"))]
    Vtol3d,
}

impl EnvKind {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            EnvKind::Quadrotor3d => "quadrotor3d",
            EnvKind::Vtol2d => "vtol2d",
            EnvKind::Office => "office",
            EnvKind::Vtol3d => "vtol3d",
        }
    }

    /// Whether it flies in the world x–z plane only (vtol2d).
    pub fn is_planar(self) -> bool {
        matches!(self, EnvKind::Vtol2d)
    }

    /// The vehicle's rotors: 4 for the Crazyflie, 2 for the tailsitter.
    pub fn rotors(self) -> usize {
        if self.is_quadrotor() {
            4
        } else {
            2
        }
    }

    /// Whether the Crazyflie flies it (Quadrotor3d dynamics and observation).
    pub fn is_quadrotor(self) -> bool {
        matches!(self, EnvKind::Quadrotor3d | EnvKind::Office)
    }

    /// Whether the ETH tailsitter flies it (vtol2d, vtol3d).
    pub fn is_tailsitter(self) -> bool {
        !self.is_quadrotor()
    }
}
