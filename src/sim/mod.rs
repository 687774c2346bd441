//! The simulator: typed parameter sets ([`params`]), rotation conventions ([`rotation`]), force and
//! torque models ([`model`]), rigid-body integrators ([`integrate`]), waypoint paths ([`path`]) and
//! their throughput ([`throughput`]). Pure functions of their inputs; nothing here knows about
//! episodes, rewards or learning.

pub mod integrate;
pub mod model;
pub mod params;
pub mod path;
pub mod rotation;
pub mod throughput;
