//! Running observation normalisation (an optional improvement; off in the faithful setup).
//!
//! Statistics are merged batch by batch with the parallel-variance formula (Chan et al.), as
//! gymnasium's `RunningMeanStd`: for a batch of `n_b` rows with mean `μ_b` and population variance
//! `σ_b²`, `δ = μ_b − μ`, `n' = n + n_b`, `μ' = μ + δ n_b/n'`,
//! `σ'² = (σ² n + σ_b² n_b + δ² n n_b/n')/n'`, starting from `μ = 0`, `σ² = 1`, `n = 10⁻⁴`.
//! An observation is fed to the networks as `clip((x − μ)/√(σ² + 10⁻⁸), −10, 10)`.

use crate::policy::scalar::Real;
use serde::{Deserialize, Serialize};

/// Clip applied after normalisation.
pub const OBS_CLIP: f64 = 10.0;

/// Added to the variance before the square root: `x̂ = (x − μ)/√(σ² + OBS_VAR_EPS)`.
pub const OBS_VAR_EPS: f64 = 1e-8;

/// Per-dimension running mean and variance (f64).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    /// Mean per dimension.
    pub mean: Vec<f64>,
    /// Population variance per dimension.
    pub var: Vec<f64>,
    /// Number of rows merged (starts at 1e-4).
    pub count: f64,
}

impl RunningMeanStd {
    /// Fresh statistics for `dim` dimensions.
    pub fn new(dim: usize) -> Self {
        RunningMeanStd {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Merge `rows` observations laid out row-major in `x`.
    pub fn update(&mut self, x: &[f64], rows: usize) {
        if rows == 0 {
            return;
        }
        let d = self.dim();
        let nb = rows as f64;
        let n = self.count;
        let tot = n + nb;
        for j in 0..d {
            let mb = (0..rows).map(|r| x[r * d + j]).sum::<f64>() / nb;
            let vb = (0..rows).map(|r| (x[r * d + j] - mb).powi(2)).sum::<f64>() / nb;
            let delta = mb - self.mean[j];
            self.mean[j] += delta * nb / tot;
            self.var[j] = (self.var[j] * n + vb * nb + delta * delta * n * nb / tot) / tot;
        }
        self.count = tot;
    }

    /// Write the normalised, clipped `rows` observations into `out`.
    pub fn normalize<T: Real>(&self, x: &[f64], rows: usize, out: &mut [T]) {
        let d = self.dim();
        for r in 0..rows {
            for j in 0..d {
                let z = (x[r * d + j] - self.mean[j]) / (self.var[j] + OBS_VAR_EPS).sqrt();
                out[r * d + j] = T::of(z.clamp(-OBS_CLIP, OBS_CLIP));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_statistics_equal_the_direct_ones() {
        // Rows 1..=6 of a 1-D signal merged in two batches: mean 3.5, population variance 35/12,
        // up to the 1e-4 prior (weight 1e-4/6 ≈ 1.7e-5).
        let mut s = RunningMeanStd::new(1);
        s.update(&[1.0, 2.0, 3.0], 3);
        s.update(&[4.0, 5.0, 6.0], 3);
        assert!((s.mean[0] - 3.5).abs() < 1e-3 && (s.var[0] - 35.0 / 12.0).abs() < 1e-3);
        let mut out = [0.0f64; 1];
        s.normalize(&[3.5 + 1000.0], 1, &mut out);
        assert_eq!(out[0], OBS_CLIP);
    }
}
