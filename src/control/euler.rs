//! ZYX (yaw–pitch–roll) Euler angles of a rotation matrix, as Rotations.jl's `RotZYX(R)` extracts
//! them.

use crate::Mat3;

/// ZYX Euler angles `(θ_z, θ_y, θ_x)` \[rad\] (yaw, pitch, roll) with `R = R_z(θ_z)·R_y(θ_y)·R_x(θ_x)`.
///
/// Expanding the product, `R = [[cz·cy, cz·sy·sx − sz·cx, cz·sy·cx + sz·sx],
/// [sz·cy, sz·sy·sx + cz·cx, sz·sy·cx − cz·sx], [−sy, cy·sx, cy·cx]]`, so
///
/// ```text
/// θ_z = atan2(R21, R11)
/// θ_y = atan2(−R31, sqrt(R32² + R33²))
/// θ_x = atan2(R13·sin θ_z − R23·cos θ_z,  R22·cos θ_z − R12·sin θ_z)
/// ```
///
/// (1-based indices; the last line is `atan2(sx, cx)` after eliminating `θ_z`.) θ_z, θ_x ∈ (−π, π],
/// θ_y ∈ [−π/2, π/2]. At θ_y = ±π/2 (gimbal lock) the split between θ_z and θ_x is arbitrary.
#[inline]
pub fn euler_zyx(r: &Mat3) -> [f64; 3] {
    let t1 = r[(1, 0)].atan2(r[(0, 0)]);
    let (s1, c1) = t1.sin_cos();
    let t2 = (-r[(2, 0)]).atan2((r[(2, 1)] * r[(2, 1)] + r[(2, 2)] * r[(2, 2)]).sqrt());
    let t3 = (r[(0, 2)] * s1 - r[(1, 2)] * c1).atan2(r[(1, 1)] * c1 - r[(0, 1)] * s1);
    [t1, t2, t3]
}
