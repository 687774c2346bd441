//! Rotation helpers with the conventions of the original packages (docs/frames.md).
//!
//! [`Quaternion`] follows ReferenceFrameRotations.jl 3.0.0: scalar first, Hamilton product,
//! `inv(q) = conj(q)/|q|²`, vectors acting as pure quaternions. `rot_x/y/z` are the active
//! elementary rotations of Rotations.jl.

use crate::{Mat3, Vec3};
use std::ops::{Add, Mul};

/// A quaternion `q0 + q1 i + q2 j + q3 k` (not necessarily unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quaternion {
    /// Scalar part q0.
    pub w: f64,
    /// Vector part (q1, q2, q3).
    pub v: Vec3,
}

impl Quaternion {
    /// From `[q0, q1, q2, q3]`.
    pub fn from_array(q: [f64; 4]) -> Self {
        Quaternion {
            w: q[0],
            v: Vec3::new(q[1], q[2], q[3]),
        }
    }
    /// As `[q0, q1, q2, q3]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.w, self.v.x, self.v.y, self.v.z]
    }
    /// The pure quaternion `(0, v)`.
    pub fn pure(v: Vec3) -> Self {
        Quaternion { w: 0.0, v }
    }
    /// `|q|² = ((q0² + q1²) + q2²) + q3²`, summed in ReferenceFrameRotations' order.
    pub fn norm_squared(&self) -> f64 {
        self.w * self.w + self.v.x * self.v.x + self.v.y * self.v.y + self.v.z * self.v.z
    }
    /// `|q|`.
    pub fn norm(&self) -> f64 {
        self.norm_squared().sqrt()
    }
    /// `conj(q) = (q0, −q⃗)`.
    pub fn conj(&self) -> Self {
        Quaternion {
            w: self.w,
            v: -self.v,
        }
    }
    /// `inv(q) = conj(q) / |q|²` (partially compensates a non-unit q, as ReferenceFrameRotations).
    pub fn inv(&self) -> Self {
        let n2 = self.norm_squared();
        Quaternion {
            w: self.w / n2,
            v: -self.v / n2,
        }
    }
    /// The vector part `vect(q) = (q1, q2, q3)`.
    pub fn vect(&self) -> Vec3 {
        self.v
    }
    /// `q / |q|`.
    pub fn normalized(&self) -> Self {
        let n = self.norm();
        Quaternion {
            w: self.w / n,
            v: self.v / n,
        }
    }
    /// Rotations.jl's `Matrix(q)` for a unit quaternion (docs/frames.md):
    /// `[ww+xx−yy−zz, 2(xy−wz), 2(xz+yw); 2(xy+wz), ww−xx+yy−zz, 2(yz−wx); 2(xz−yw), 2(yz+wx), ww−xx−yy+zz]`.
    pub fn to_rotation_matrix(&self) -> Mat3 {
        let (w, x, y, z) = (self.w, self.v.x, self.v.y, self.v.z);
        Mat3::new(
            w * w + x * x - y * y - z * z,
            2.0 * (x * y - w * z),
            2.0 * (x * z + y * w),
            2.0 * (x * y + w * z),
            w * w - x * x + y * y - z * z,
            2.0 * (y * z - w * x),
            2.0 * (x * z - y * w),
            2.0 * (y * z + w * x),
            w * w - x * x - y * y + z * z,
        )
    }
    /// Time derivative of the attitude, `dquat(q, ω) = ½ q ⊗ (0, ω)` with ω in the body frame.
    pub fn dquat(&self, omega_b: &Vec3) -> Self {
        let p = *self * Quaternion::pure(*omega_b);
        Quaternion {
            w: p.w / 2.0,
            v: p.v / 2.0,
        }
    }
    /// Scale every component by `s`.
    pub fn scale(&self, s: f64) -> Self {
        Quaternion {
            w: self.w * s,
            v: self.v * s,
        }
    }
    /// Rotate a body vector into the world frame: `vect(q ⊗ (0, v) ⊗ q⁻¹)`. Because
    /// `q⁻¹ = conj(q)/|q|²`, this is an exact rotation even for a non-unit `q`.
    pub fn rotate(&self, v: &Vec3) -> Vec3 {
        (*self * Quaternion::pure(*v) * self.inv()).vect()
    }
    /// Rotate a world vector into the body frame as the original writes it, `vect((q⁻¹ ⊗ (0, v)) ⊗ q)`.
    pub fn inverse_rotate(&self, v: &Vec3) -> Vec3 {
        (self.inv() * Quaternion::pure(*v) * *self).vect()
    }
}

/// Hamilton product `q ⊗ p = (q0 p0 − q⃗·p⃗, q0 p⃗ + p0 q⃗ + q⃗ × p⃗)`.
impl Mul for Quaternion {
    type Output = Quaternion;
    fn mul(self, p: Quaternion) -> Quaternion {
        let (q0, q1, q2, q3) = (self.w, self.v.x, self.v.y, self.v.z);
        let (p0, p1, p2, p3) = (p.w, p.v.x, p.v.y, p.v.z);
        Quaternion {
            w: q0 * p0 - q1 * p1 - q2 * p2 - q3 * p3,
            v: Vec3::new(
                q0 * p1 + q1 * p0 + q2 * p3 - q3 * p2,
                q0 * p2 - q1 * p3 + q2 * p0 + q3 * p1,
                q0 * p3 + q1 * p2 - q2 * p1 + q3 * p0,
            ),
        }
    }
}

impl Add for Quaternion {
    type Output = Quaternion;
    fn add(self, p: Quaternion) -> Quaternion {
        Quaternion {
            w: self.w + p.w,
            v: self.v + p.v,
        }
    }
}

/// Active rotation about x: `[1 0 0; 0 c −s; 0 s c]`.
pub fn rot_x(theta: f64) -> Mat3 {
    let (s, c) = theta.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Active rotation about y: `[c 0 s; 0 1 0; −s 0 c]`.
pub fn rot_y(theta: f64) -> Mat3 {
    let (s, c) = theta.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Active rotation about z: `[c −s 0; s c 0; 0 0 1]`.
pub fn rot_z(theta: f64) -> Mat3 {
    let (s, c) = theta.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Skew-symmetric cross-product matrix `[0 −w3 w2; w3 0 −w1; −w2 w1 0]`, so `skew(w)·u = w × u`.
pub fn skew(w: &Vec3) -> Mat3 {
    Mat3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// The nearest rotation matrix to `r` (polar decomposition by SVD): `U·Vᵀ` for `r = U·Σ·Vᵀ`
/// (returns `r` unchanged if the SVD fails). Used by the `orthonormalize` integrator option,
/// never by default.
pub fn orthonormalize(r: &Mat3) -> Mat3 {
    let svd = r.svd(true, true);
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => u * v_t,
        _ => *r,
    }
}

/// Largest deviation of `RᵀR` from the identity, `max_ij |(RᵀR − I)_ij|` (0 for an exact rotation).
pub fn orthonormality_error(r: &Mat3) -> f64 {
    (r.transpose() * r - Mat3::identity()).amax()
}
