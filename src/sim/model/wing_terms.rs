//! Two named additions to the ETH tailsitter model for flight in 3D, both off by default (the model
//! as Flyonic has it): a side force against the side-slip velocity and a stall of the lift
//! polynomial (docs/models.md, "Side force and stall"; env key `wing` of `vtol3d`).
//!
//! ```text
//! side force   F_y += −k_Y · v_y · |v_y|                                       (v_y: body y, the span)
//! stall        f_lift = (1 − (1 − p)·σ(α)) · (kl1 sin α cos²α + kl2 sin³α) ν² + kl3 f_avg
//!              σ(α) = (1 + e^{−M(α−α₀)} + e^{M(α+α₀)}) / ((1 + e^{−M(α−α₀)}) (1 + e^{M(α+α₀)}))
//! ```
//!
//! `σ` is the sigmoid blend of Beard & McLain (Small Unmanned Aircraft, 2012, eq. 4.10): about 0 for
//! `|α| < α₀`, ½ at `|α| = α₀` and about 1 beyond, at a sharpness `M` \[1/rad\]. Past the stall the
//! polynomial is scaled to the fraction `p` of itself. The model's polynomial rises like `sin α` to
//! 90° (the slope of an attached wing carried to a broadside plate), where a wing's normal force
//! drops once the flow separates and then follows a flat plate's, about half of that line.

use crate::error::{Error, Result};
use crate::io::number_text::num;
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// The terms a `vtol3d` environment adds to the model (`[env.wing]`); the default adds none.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WingTerms {
    /// `k_Y` \[N·s²/m²\] of the side force `F_y = −k_Y·v_y·|v_y|`, `½ ρ C_Y A_side` of the airframe
    /// seen from the side; 0 (default) leaves the model's `F_y = 0`. In `[0, MAX_SIDE_FORCE]`.
    #[serde(default)]
    pub side_force: f64,
    /// The stall of the lift polynomial; `None` (default) keeps the polynomial at every angle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stall: Option<Stall>,
}

/// Largest accepted `k_Y` \[N·s²/m²\]: ten times the model's lift coefficient `kl1 = 0.1`.
pub const MAX_SIDE_FORCE: f64 = 1.0;

/// Largest accepted sharpness `M` \[1/rad\]: `e^{M(π + α₀)}` stays far inside f64's range.
pub const MAX_STALL_SHARPNESS: f64 = 200.0;

/// The stall of [`WingTerms`]: angle `α₀`, sharpness `M` and the fraction `p` of the lift kept past it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stall {
    /// `α₀` \[rad\], in `(0, π/2)`; default 0.26 (15°, a thin wing at a small UAV's Reynolds number).
    #[serde(default = "Stall::default_angle")]
    pub angle: f64,
    /// `M` \[1/rad\], in `(0, MAX_STALL_SHARPNESS]`; default 50 (Beard & McLain's value).
    #[serde(default = "Stall::default_sharpness")]
    pub sharpness: f64,
    /// `p`, the share of the polynomial kept past the stall, in `[0, 1]`; default 0.5.
    #[serde(default = "Stall::default_post_stall")]
    pub post_stall: f64,
}

impl Stall {
    fn default_angle() -> f64 {
        0.26
    }
    fn default_sharpness() -> f64 {
        50.0
    }
    fn default_post_stall() -> f64 {
        0.5
    }

    /// The blend `σ(α)` of the module docs, in `[0, 1]`.
    pub fn blend(&self, alpha: f64) -> f64 {
        let (m, a0) = (self.sharpness, self.angle);
        let below = (-m * (alpha - a0)).exp();
        let above = (m * (alpha + a0)).exp();
        (1.0 + below + above) / ((1.0 + below) * (1.0 + above))
    }

    /// The factor `1 − (1 − p)·σ(α)` on the lift polynomial.
    pub fn lift_factor(&self, alpha: f64) -> f64 {
        1.0 - (1.0 - self.post_stall) * self.blend(alpha)
    }
}

impl Default for Stall {
    fn default() -> Self {
        Stall {
            angle: Self::default_angle(),
            sharpness: Self::default_sharpness(),
            post_stall: Self::default_post_stall(),
        }
    }
}

impl WingTerms {
    /// Whether any term is on (the env then takes the longer path of
    /// [`crate::sim::model::vtol_wrench_with`]).
    pub fn any(&self) -> bool {
        self.side_force != 0.0 || self.stall.is_some()
    }

    /// Errors name the field (`wing.side_force`, `wing.stall.angle`, …), the value and the range.
    pub fn validate(&self) -> Result<()> {
        let k = self.side_force;
        if !(k.is_finite() && (0.0..=MAX_SIDE_FORCE).contains(&k)) {
            return Err(Error::invalid(
                "wing.side_force",
                num(k),
                format!("must lie in [0, {MAX_SIDE_FORCE}] N·s²/m² (0 = off)"),
            ));
        }
        if let Some(s) = &self.stall {
            if !(s.angle > 0.0 && s.angle < std::f64::consts::FRAC_PI_2) {
                return Err(Error::invalid(
                    "wing.stall.angle",
                    num(s.angle),
                    "must lie in (0, π/2) rad",
                ));
            }
            if !(s.sharpness > 0.0 && s.sharpness <= MAX_STALL_SHARPNESS) {
                return Err(Error::invalid(
                    "wing.stall.sharpness",
                    num(s.sharpness),
                    format!("must lie in (0, {MAX_STALL_SHARPNESS}] 1/rad"),
                ));
            }
            if !(0.0..=1.0).contains(&s.post_stall) {
                return Err(Error::invalid(
                    "wing.stall.post_stall",
                    num(s.post_stall),
                    "must lie in [0, 1] (the share of the lift kept past the stall)",
                ));
            }
        }
        Ok(())
    }

    /// The side force `−k_Y·v_y·|v_y|` along body y for the body velocity `v_b` \[N\].
    pub fn side_force(&self, v_b: &Vec3) -> f64 {
        -self.side_force * v_b.y * v_b.y.abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// σ by hand: at α = 0 with M = 50, α₀ = 0.26: `E = e^{13}`, `σ = (1 + 2E)/(1 + E)² ≈ 2/E`;
    /// at α = α₀ one exponential is 1: `σ = (2 + B)/(2(1 + B)) → ½`; far past it and far
    /// below −α₀ it is 1 to round-off; it is even in α.
    #[test]
    fn the_blend_is_zero_before_the_stall_half_at_it_and_one_past_it() {
        let s = Stall::default();
        let e = 13f64.exp();
        assert!((s.blend(0.0) - (1.0 + 2.0 * e) / (1.0 + e).powi(2)).abs() < 1e-18);
        assert!(s.blend(0.0) < 5e-6);
        let b = 26f64.exp();
        assert!((s.blend(0.26) - (2.0 + b) / (2.0 * (1.0 + b))).abs() < 1e-15);
        assert!((s.blend(0.26) - 0.5).abs() < 1e-11);
        for a in [0.6, 1.0, 1.5, 3.0, std::f64::consts::PI] {
            assert!((s.blend(a) - 1.0).abs() < 1e-7, "{a}");
            assert!((s.blend(a) - s.blend(-a)).abs() < 1e-15, "{a}");
        }
        assert!((s.lift_factor(1.2) - 0.5).abs() < 1e-12);
        assert!((s.lift_factor(0.0) - 1.0).abs() < 5e-6);
    }

    /// The side force opposes the side-slip (its power `F_y v_y ≤ 0`) and grows with its square:
    /// `k_Y = 0.025`, `v_y = 3` gives −0.225 N, `v_y = −6` gives +0.9 N.
    #[test]
    fn the_side_force_opposes_the_side_slip() {
        let w = WingTerms {
            side_force: 0.025,
            stall: None,
        };
        assert!((w.side_force(&Vec3::new(5.0, 3.0, -1.0)) + 0.225).abs() < 1e-15);
        assert!((w.side_force(&Vec3::new(0.0, -6.0, 0.0)) - 0.9).abs() < 1e-15);
        assert_eq!(WingTerms::default().side_force(&Vec3::new(0.0, 4.0, 0.0)), 0.0);
    }

    #[test]
    fn bad_terms_name_the_field_and_the_range() {
        let cases = [
            (
                WingTerms {
                    side_force: -0.1,
                    stall: None,
                },
                "wing.side_force",
            ),
            (
                WingTerms {
                    side_force: f64::NAN,
                    stall: None,
                },
                "wing.side_force",
            ),
            (
                WingTerms {
                    side_force: 0.0,
                    stall: Some(Stall {
                        angle: 1.6,
                        ..Stall::default()
                    }),
                },
                "wing.stall.angle",
            ),
            (
                WingTerms {
                    side_force: 0.0,
                    stall: Some(Stall {
                        sharpness: 500.0,
                        ..Stall::default()
                    }),
                },
                "wing.stall.sharpness",
            ),
            (
                WingTerms {
                    side_force: 0.0,
                    stall: Some(Stall {
                        post_stall: 1.5,
                        ..Stall::default()
                    }),
                },
                "wing.stall.post_stall",
            ),
        ];
        for (w, field) in cases {
            let e = w.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        WingTerms::default().validate().unwrap();
        assert!(!WingTerms::default().any());
    }
}
