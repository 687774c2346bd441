//! Optional dynamics beyond the original, every one off by default (docs/environments.md, Domain
//! randomisation): what a config asks for ([`config`]) and the per-env state that carries it out
//! during an episode ([`state`]).

pub mod config;
pub mod state;
