//! The floating-point type of the networks and the three matrix products they need.
//!
//! Training runs in `f32` (the original's weights are `Float32`); the same code is instantiated
//! in `f64` by the finite-difference gradient checks, so a check failure can only mean a wrong
//! derivative, never rounding. The products go to `matrixmultiply`'s `sgemm`/`dgemm` (pure Rust,
//! runtime-dispatched AVX2/FMA/AVX-512 kernels, arbitrary strides so transposes are free).
//!
//! All matrices are row-major slices. The safe wrappers check every slice length once per call
//! and then hand raw pointers to the kernel.

use std::fmt::Debug;

/// A network scalar: `f32` for training, `f64` for gradient checks.
pub trait Real:
    num_traits::Float + num_traits::FloatConst + Default + Debug + Send + Sync + std::iter::Sum + 'static
{
    /// The safetensors dtype tag ("F32" / "F64").
    const DTYPE: &'static str;

    /// `C ← α·A·B + β·C` for general strides (`rs*` row stride, `cs*` column stride, in elements).
    ///
    /// # Safety
    /// Every element addressed through the strides must lie inside its allocation, and `c` must
    /// not alias `a` or `b`.
    #[allow(clippy::too_many_arguments)]
    unsafe fn gemm_raw(
        m: usize,
        k: usize,
        n: usize,
        alpha: Self,
        a: *const Self,
        rsa: isize,
        csa: isize,
        b: *const Self,
        rsb: isize,
        csb: isize,
        beta: Self,
        c: *mut Self,
        rsc: isize,
        csc: isize,
    );

    /// Conversion from `f64` (rounding to nearest for `f32`).
    fn of(x: f64) -> Self;

    /// Conversion to `f64` (exact).
    fn f64(self) -> f64;
}

impl Real for f32 {
    const DTYPE: &'static str = "F32";

    unsafe fn gemm_raw(
        m: usize,
        k: usize,
        n: usize,
        alpha: f32,
        a: *const f32,
        rsa: isize,
        csa: isize,
        b: *const f32,
        rsb: isize,
        csb: isize,
        beta: f32,
        c: *mut f32,
        rsc: isize,
        csc: isize,
    ) {
        // SAFETY: forwarded contract of `gemm_raw`.
        unsafe { matrixmultiply::sgemm(m, k, n, alpha, a, rsa, csa, b, rsb, csb, beta, c, rsc, csc) }
    }

    #[inline]
    fn of(x: f64) -> f32 {
        x as f32
    }

    #[inline]
    fn f64(self) -> f64 {
        self as f64
    }
}

impl Real for f64 {
    const DTYPE: &'static str = "F64";

    unsafe fn gemm_raw(
        m: usize,
        k: usize,
        n: usize,
        alpha: f64,
        a: *const f64,
        rsa: isize,
        csa: isize,
        b: *const f64,
        rsb: isize,
        csb: isize,
        beta: f64,
        c: *mut f64,
        rsc: isize,
        csc: isize,
    ) {
        // SAFETY: forwarded contract of `gemm_raw`.
        unsafe { matrixmultiply::dgemm(m, k, n, alpha, a, rsa, csa, b, rsb, csb, beta, c, rsc, csc) }
    }

    #[inline]
    fn of(x: f64) -> f64 {
        x
    }

    #[inline]
    fn f64(self) -> f64 {
        self
    }
}

/// `C[m×n] ← A[m×k] · B[n×k]ᵀ + β·C` (a dense layer's forward pass `Y = X·Wᵀ`).
pub fn gemm_abt<T: Real>(m: usize, k: usize, n: usize, a: &[T], b: &[T], beta: T, c: &mut [T]) {
    assert!(a.len() >= m * k && b.len() >= n * k && c.len() >= m * n, "gemm_abt: slice too short");
    if m == 0 || n == 0 {
        return;
    }
    // SAFETY: lengths checked above; `c` is a unique borrow so it aliases neither input.
    unsafe {
        T::gemm_raw(
            m,
            k,
            n,
            T::one(),
            a.as_ptr(),
            k as isize,
            1,
            b.as_ptr(),
            1,
            k as isize,
            beta,
            c.as_mut_ptr(),
            n as isize,
            1,
        )
    }
}

/// `C[m×n] ← A[k×m]ᵀ · B[k×n] + β·C` (a weight gradient `dW = dZᵀ·X`).
pub fn gemm_atb<T: Real>(m: usize, k: usize, n: usize, a: &[T], b: &[T], beta: T, c: &mut [T]) {
    assert!(a.len() >= k * m && b.len() >= k * n && c.len() >= m * n, "gemm_atb: slice too short");
    if m == 0 || n == 0 {
        return;
    }
    // SAFETY: lengths checked above; `c` is a unique borrow so it aliases neither input.
    unsafe {
        T::gemm_raw(
            m,
            k,
            n,
            T::one(),
            a.as_ptr(),
            1,
            m as isize,
            b.as_ptr(),
            n as isize,
            1,
            beta,
            c.as_mut_ptr(),
            n as isize,
            1,
        )
    }
}

/// `C[m×n] ← A[m×k] · B[k×n] + β·C` (an input gradient `dX = dZ·W`).
pub fn gemm_ab<T: Real>(m: usize, k: usize, n: usize, a: &[T], b: &[T], beta: T, c: &mut [T]) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n, "gemm_ab: slice too short");
    if m == 0 || n == 0 {
        return;
    }
    // SAFETY: lengths checked above; `c` is a unique borrow so it aliases neither input.
    unsafe {
        T::gemm_raw(
            m,
            k,
            n,
            T::one(),
            a.as_ptr(),
            k as isize,
            1,
            b.as_ptr(),
            n as isize,
            1,
            beta,
            c.as_mut_ptr(),
            n as isize,
            1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Naive triple loop over explicit index formulas, the reference for the strided calls.
    fn naive(m: usize, k: usize, n: usize, a: impl Fn(usize, usize) -> f64, b: impl Fn(usize, usize) -> f64) -> Vec<f64> {
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..k).map(|l| a(i, l) * b(l, j)).sum();
            }
        }
        c
    }

    #[test]
    fn the_three_products_match_a_triple_loop() {
        let (m, k, n) = (5, 7, 3);
        let a: Vec<f64> = (0..m * k).map(|i| (i as f64 * 0.37).sin()).collect();
        let bt: Vec<f64> = (0..n * k).map(|i| (i as f64 * 0.11).cos()).collect();
        let bk: Vec<f64> = (0..k * n).map(|i| (i as f64 * 0.23).cos()).collect();
        let at: Vec<f64> = (0..k * m).map(|i| (i as f64 * 0.19).sin()).collect();

        let mut c = vec![1.0; m * n];
        gemm_abt(m, k, n, &a, &bt, 0.0, &mut c);
        let r = naive(m, k, n, |i, l| a[i * k + l], |l, j| bt[j * k + l]);
        c.iter().zip(&r).for_each(|(x, y)| assert!((x - y).abs() < 1e-12));

        let mut c = vec![1.0; m * n];
        gemm_atb(m, k, n, &at, &bk, 1.0, &mut c);
        let r = naive(m, k, n, |i, l| at[l * m + i], |l, j| bk[l * n + j]);
        c.iter().zip(&r).for_each(|(x, y)| assert!((x - (y + 1.0)).abs() < 1e-12));

        let mut c = vec![0.0; m * n];
        gemm_ab(m, k, n, &a, &bk, 0.0, &mut c);
        let r = naive(m, k, n, |i, l| a[i * k + l], |l, j| bk[l * n + j]);
        c.iter().zip(&r).for_each(|(x, y)| assert!((x - y).abs() < 1e-12));
    }
}
