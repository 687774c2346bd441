//! Named PID set-ups, as `flyonic fly --controller` and `flyonic eval --controller` take them.

use crate::control::crazyflie_cascade::CascadeParams;
use crate::control::waypoint_follower::PidController;
use crate::error::{Error, Result};

/// A named gain set with its look-ahead.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PidPreset {
    /// `pid`: upstream Flyonic's gains ([`CascadeParams::upstream`]), set-point on the target.
    Upstream,
    /// `pid-notebook`: the paper repository's notebook copy ([`CascadeParams::notebook`]).
    Notebook,
    /// `pid-tuned`: tuned here for speed on the office track ([`CascadeParams::tuned`] and
    /// [`TUNED_LOOKAHEAD`]).
    Tuned,
}

/// The look-ahead \[m\] of [`PidPreset::Tuned`].
pub const TUNED_LOOKAHEAD: f64 = 2.5538325361204803;

impl PidPreset {
    /// Every preset.
    pub const ALL: [PidPreset; 3] = [PidPreset::Upstream, PidPreset::Notebook, PidPreset::Tuned];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            PidPreset::Upstream => "pid",
            PidPreset::Notebook => "pid-notebook",
            PidPreset::Tuned => "pid-tuned",
        }
    }

    /// The preset called `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        PidPreset::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The preset called `name`, or an error listing the names (for the command-line `field`).
    pub fn parse(field: &str, name: &str) -> Result<Self> {
        PidPreset::from_name(name)
            .ok_or_else(|| Error::invalid(field, name, "must be `pid`, `pid-tuned` or `pid-notebook`"))
    }

    /// Its cascade parameters.
    pub fn params(self) -> CascadeParams {
        match self {
            PidPreset::Upstream => CascadeParams::upstream(),
            PidPreset::Notebook => CascadeParams::notebook(),
            PidPreset::Tuned => CascadeParams::tuned(),
        }
    }

    /// Its look-ahead \[m\] (see [`PidController`]).
    pub fn lookahead(self) -> f64 {
        match self {
            PidPreset::Upstream | PidPreset::Notebook => 0.0,
            PidPreset::Tuned => TUNED_LOOKAHEAD,
        }
    }

    /// A controller with this preset stepping every `dt` \[s\].
    pub fn controller(self, dt: f64) -> Result<PidController> {
        PidController::new(self.params(), dt, self.lookahead())
    }

    /// A controller for env `cfg` (its `dt`). The PID reads the world position from observation
    /// entries 0–2 and `v_B` from 9–11, so an env with `lookahead_targets = 3`, which shows a
    /// segment there, or with `velocity_frame = "world"` is refused.
    pub fn controller_for(self, cfg: &crate::env::config::EnvConfig) -> Result<PidController> {
        if cfg.lookahead_targets != 2 {
            return Err(Error::invalid(
                "lookahead_targets",
                cfg.lookahead_targets,
                "the PID controller reads the world position from observation entries 0-2: it needs 2",
            ));
        }
        if cfg.velocity_frame != crate::env::config::VelocityFrame::Body {
            return Err(Error::invalid(
                "velocity_frame",
                format!("\"{}\"", cfg.velocity_frame.name()),
                "the PID controller reads the body velocity v_B from observation entries 9-11: it needs \"body\"",
            ));
        }
        self.controller(cfg.dt)
    }
}
