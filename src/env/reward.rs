//! The reward of docs/environments.md, as coded in every original environment (the paper's text differs; see
//! `docs/environments.md`).

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Training phase of the reward (docs/environments.md, Reward; `slow_mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// `slow_mode = true`: speed band [1, 3] m/s, d_max 0.5 m, k_ω 0.01.
    #[default]
    Slow,
    /// `slow_mode = false`: speed band [4, 50] m/s, d_max 1 m, k_ω 0.001, k_p and k_s divided by
    /// `norm_way` once more.
    Fast,
}

/// The phase constants of the reward scale `s` and the body-rate penalty (docs/environments.md, Reward).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseParams {
    /// Speed below which `s_vmin = 10^(‖v‖ − v_min)` scales the reward down \[m/s\].
    pub v_min: f64,
    /// Speed above which `s_vmax = 10^(v_max − ‖v‖)` scales it down; also in `k_s = s·2·v_max·Δt/L` \[m/s\].
    pub v_max: f64,
    /// Path distance above which `s_gd = exp(−e + d_max)` scales it down \[m\].
    pub d_max: f64,
    /// Weight k_ω of the body-rate penalty.
    pub k_omega: f64,
}

impl PhaseParams {
    /// Slow phase: v_min 1.0, v_max 3.0, d_max 0.5, k_ω 0.01.
    pub const SLOW: PhaseParams = PhaseParams {
        v_min: 1.0,
        v_max: 3.0,
        d_max: 0.5,
        k_omega: 0.01,
    };
    /// Fast phase: v_min 4.0, v_max 50.0, d_max 1.0, k_ω 0.001.
    pub const FAST: PhaseParams = PhaseParams {
        v_min: 4.0,
        v_max: 50.0,
        d_max: 1.0,
        k_omega: 0.001,
    };

    pub(crate) fn validate(&self, field: &str) -> Result<()> {
        for (name, v) in [
            ("v_min", self.v_min),
            ("v_max", self.v_max),
            ("d_max", self.d_max),
            ("k_omega", self.k_omega),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    format!("{field}.{name}"),
                    v,
                    "must be a finite number >= 0",
                ));
            }
        }
        if self.v_max <= 0.0 {
            return Err(Error::invalid(
                format!("{field}.v_max"),
                self.v_max,
                "must be > 0",
            ));
        }
        if self.v_min > self.v_max {
            return Err(Error::invalid(
                format!("{field}.v_min"),
                self.v_min,
                format!("must be <= {field}.v_max = {}", self.v_max),
            ));
        }
        Ok(())
    }
}

/// Weight of the progress term, `k_p = 5·s` (slow) or `5·s / L` (fast).
pub const K_PROGRESS: f64 = 5.0;
/// Weight of the waypoint bonus, `k_wp = 50`.
pub const K_WAYPOINT: f64 = 50.0;

/// How the waypoint bonus `k_wp·r_wp` depends on where the waypoint is reached (env config key
/// `waypoint_bonus`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WaypointBonus {
    /// Default, the original's: `r_wp = exp(−‖x − w‖/r_tol)`, 1 at the centre of the ball and
    /// e⁻¹ ≈ 0.37 at its edge, so the bonus pays for flying through the centre.
    #[default]
    Distance,
    /// Reward shaping, not in the original: `r_wp = 1` wherever in the ball the waypoint is
    /// reached. A minimum-time lap touches the balls near their edge; with `distance` that costs
    /// up to 0.63·k_wp ≈ 32 per waypoint, far more than the few steps it saves are worth.
    Flat,
}

/// The reward constants of one environment and phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardParams {
    /// Phase (fast divides k_p and k_s by `norm_way` once more).
    pub phase: Phase,
    /// v_min, v_max, d_max, k_ω of that phase.
    pub constants: PhaseParams,
    /// Δt \[s\] (in `k_s`).
    pub dt: f64,
    /// Waypoint radius r_tol \[m\] (in `r_wp`).
    pub r_tol: f64,
    /// Height below which the fall penalty 1 is paid: 0 m (3D), −2 m (2D).
    pub fall_height: f64,
    /// Shape of `r_wp`.
    pub waypoint_bonus: WaypointBonus,
}

/// Everything the reward reads from the environment after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardInputs {
    /// `‖v_B‖` \[m/s\].
    pub speed: f64,
    /// `e = ‖x_W − φ‖`, distance to the projected point \[m\].
    pub off_path: f64,
    /// Progress after the step \[m\].
    pub progress: f64,
    /// Progress before the step \[m\].
    pub progress_prev: f64,
    /// `norm_way`, length of the real path L \[m\].
    pub norm_way: f64,
    /// Distance to the waypoint reached in this step, `‖x_W − w[cp − 1]‖`, if one was \[m\].
    pub reached_distance: Option<f64>,
    /// Body-rate penalty measure: `‖ω_B‖` (3D) or `|ω_B,z|` (2D) \[rad/s\].
    pub body_rate: f64,
    /// Height `x_W,z` \[m\].
    pub height: f64,
}

/// The speed and path scale (original `scale_for_slowmode(true, …)`, applied in both phases):
/// `s = s_vmax · s_vmin · s_gd` with `s_vmax = 10^(v_max − ‖v‖)` if `‖v‖ > v_max` else 1,
/// `s_vmin = 10^(‖v‖ − v_min)` if `‖v‖ < v_min` else 1, `s_gd = exp(−e + d_max)` if `e > d_max`
/// else 1. At rest on the path: slow `s = 10^(−1) = 0.1`, fast `s = 10^(−4)`.
#[inline]
pub fn scale(c: &PhaseParams, speed: f64, off_path: f64) -> f64 {
    let s_vmax = if speed > c.v_max {
        10f64.powf(c.v_max - speed)
    } else {
        1.0
    };
    let s_vmin = if speed < c.v_min {
        10f64.powf(speed - c.v_min)
    } else {
        1.0
    };
    let s_gd = if off_path > c.d_max {
        (-off_path + c.d_max).exp()
    } else {
        1.0
    };
    s_vmax * s_vmin * s_gd
}

/// `reward = k_p·r_p + k_s·r_s + k_wp·r_wp − k_ω·n_ω − fall` with
/// `k_p = 5s`, `r_p = progress − progress_prev`, `k_s = s·(2·v_max·Δt)/L`, `r_s = progress`,
/// `k_wp = 50`, `r_wp = exp(−‖x − w_reached‖/r_tol)` (1 with [`WaypointBonus::Flat`]) in the step
/// a waypoint is reached, 0 in every other step,
/// `n_ω` the body-rate measure, `fall = 1` below the fall height; in the fast phase k_p and k_s are
/// divided by L once more (k_p = 5s/L, k_s = 2·v_max·Δt·s/L²).
#[inline]
pub fn reward(p: &RewardParams, r: &RewardInputs) -> f64 {
    let c = &p.constants;
    let s = scale(c, r.speed, r.off_path);
    let mut k_p = K_PROGRESS * s;
    let r_p = r.progress - r.progress_prev;
    let mut k_s = s * (2.0 * c.v_max * p.dt) / r.norm_way;
    let r_s = r.progress;
    let r_wp = match (r.reached_distance, p.waypoint_bonus) {
        (Some(d), WaypointBonus::Distance) => (-d / p.r_tol).exp(),
        (Some(_), WaypointBonus::Flat) => 1.0,
        (None, _) => 0.0,
    };
    let fall = if r.height < p.fall_height { 1.0 } else { 0.0 };
    if p.phase == Phase::Fast {
        k_s /= r.norm_way;
        k_p /= r.norm_way;
    }
    k_p * r_p + k_s * r_s + K_WAYPOINT * r_wp - c.k_omega * r.body_rate - fall
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(phase: Phase) -> RewardParams {
        RewardParams {
            phase,
            constants: match phase {
                Phase::Slow => PhaseParams::SLOW,
                Phase::Fast => PhaseParams::FAST,
            },
            dt: 0.025,
            r_tol: 0.5,
            fall_height: 0.0,
            waypoint_bonus: WaypointBonus::Distance,
        }
    }

    #[test]
    fn scale_at_rest_is_ten_to_minus_v_min() {
        // ‖v‖ = 0 < v_min: s = 10^(0 − v_min); on the path (e = 0) s_gd = 1 (docs/environments.md).
        assert!((scale(&PhaseParams::SLOW, 0.0, 0.0) - 0.1).abs() < 1e-17);
        assert!((scale(&PhaseParams::FAST, 0.0, 0.0) - 1e-4).abs() < 1e-19);
        // Inside the band and on the path: 1. Above it: 10^(3 − 4) = 0.1. Far off: exp(−2 + 0.5).
        assert_eq!(scale(&PhaseParams::SLOW, 2.0, 0.1), 1.0);
        assert!((scale(&PhaseParams::SLOW, 4.0, 0.0) - 0.1).abs() < 1e-16);
        assert!((scale(&PhaseParams::SLOW, 2.0, 2.0) - (-1.5f64).exp()).abs() < 1e-16);
    }

    #[test]
    fn reward_terms_by_hand() {
        // Slow, s = 1 (speed 2, on path), progress 1.0 → 1.1, L = 4: k_p r_p = 5·0.1 = 0.5,
        // k_s r_s = (2·3·0.025/4)·1.1 = 0.04125, waypoint at 0.25 m: 50·exp(−0.5),
        // body rate 2 rad/s: −0.02; height 1: no fall.
        let r = RewardInputs {
            speed: 2.0,
            off_path: 0.0,
            progress: 1.1,
            progress_prev: 1.0,
            norm_way: 4.0,
            reached_distance: Some(0.25),
            body_rate: 2.0,
            height: 1.0,
        };
        let want = 0.5 + 0.04125 + 50.0 * (-0.5f64).exp() - 0.02;
        assert!((reward(&params(Phase::Slow), &r) - want).abs() < 1e-12);
        // Fast (speed 2 < 4 ⇒ s = 10^(−2)): k_p = 5·0.01/4, k_s = 0.01·2·50·0.025/16.
        let s = 0.01;
        let want = 5.0 * s / 4.0 * 0.1 + s * 2.5 / 16.0 * 1.1 + 50.0 * (-0.5f64).exp() - 0.002;
        assert!((reward(&params(Phase::Fast), &r) - want).abs() < 1e-12);
        // Below the fall height: −1 more.
        let low = RewardInputs { height: -0.1, ..r };
        let d = reward(&params(Phase::Slow), &r) - reward(&params(Phase::Slow), &low);
        assert!((d - 1.0).abs() < 1e-12);
    }

    #[test]
    fn flat_waypoint_bonus_pays_k_wp_anywhere_in_the_ball() {
        // Reached at 0.25 m and at 0.499 m: flat pays 50 both times, distance 50·exp(−d/0.5);
        // every other term is the same, and no bonus is paid in a step without a waypoint.
        let flat = RewardParams {
            waypoint_bonus: WaypointBonus::Flat,
            ..params(Phase::Fast)
        };
        let r = RewardInputs {
            speed: 6.0,
            off_path: 0.2,
            progress: 2.0,
            progress_prev: 1.8,
            norm_way: 10.0,
            reached_distance: Some(0.25),
            body_rate: 1.0,
            height: 1.0,
        };
        for d in [0.25, 0.499] {
            let r = RewardInputs {
                reached_distance: Some(d),
                ..r
            };
            let gap = reward(&flat, &r) - reward(&params(Phase::Fast), &r);
            assert!((gap - 50.0 * (1.0 - (-d / 0.5f64).exp())).abs() < 1e-12, "{d}");
        }
        let none = RewardInputs {
            reached_distance: None,
            ..r
        };
        assert_eq!(reward(&flat, &none), reward(&params(Phase::Fast), &none));
    }
}
