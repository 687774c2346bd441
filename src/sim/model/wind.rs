//! Wind correction of the body velocity, `vtol_add_wind` (docs/models.md, Wind).

use crate::{Mat3, Vec3};

/// `v_B + R_Wᵀ · wind_W`. The original *adds* the wind although its docstring says subtract
/// [quirk, kept]; every environment has zero wind, so this returns `v_b` unchanged there.
pub fn add_wind(v_b: &Vec3, r_w: &Mat3, wind_w: &Vec3) -> Vec3 {
    v_b + r_w.tr_mul(wind_w)
}
