//! Multi-layer perceptrons over a flat parameter vector, forward and backward by hand.
//!
//! A layer `l` maps a batch `X_l [B × in]` (row-major, one sample per row) to
//! `Y_l = σ_l(X_l · W_lᵀ + 1·b_lᵀ)` with `W_l [out × in]` (PyTorch's and Flux's layout: row `o` holds
//! the weights into output `o`) and `b_l [out]`. The backward pass, given `∂L/∂Y_L`, runs
//! `dZ = ∂L/∂Y ⊙ σ'(Y)`, `∂L/∂W += dZᵀ·X`, `∂L/∂b += Σ_rows dZ`, `∂L/∂X = dZ·W`; the activation
//! derivative is taken from the stored output (`tanh' = 1 − y²`, `relu' = [y > 0]`).
//!
//! The network does not own its numbers: [`Mlp`] is only a shape with offsets into a parameter
//! slice, so an actor, a critic and their optimiser state can share one flat vector. Each layer's
//! weight is stored before its bias: `W_0, b_0, W_1, b_1, …`.

use crate::policy::scalar::{gemm_ab, gemm_abt, gemm_atb, Real};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Element-wise nonlinearity of a layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// `tanh(z)` (the original networks).
    Tanh,
    /// `max(0, z)` (the architecture of the trained 3D checkpoint, docs/training.md).
    Relu,
    /// `z` (output layers).
    Identity,
}

impl Activation {
    fn apply<T: Real>(self, y: &mut [T]) {
        match self {
            Activation::Tanh => T::tanh_inplace(y),
            Activation::Relu => y.iter_mut().for_each(|v| *v = v.max(T::zero())),
            Activation::Identity => {}
        }
    }

    /// `d ← d ⊙ σ'(z)` written with the layer output `y = σ(z)`.
    fn backprop<T: Real>(self, y: &[T], d: &mut [T]) {
        match self {
            Activation::Tanh => T::tanh_backprop(y, d),
            Activation::Relu => d.iter_mut().zip(y).for_each(|(d, &y)| {
                if y <= T::zero() {
                    *d = T::zero()
                }
            }),
            Activation::Identity => {}
        }
    }
}

/// One dense layer: sizes, activation and where its numbers live in the parameter vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// Input width.
    pub in_dim: usize,
    /// Output width.
    pub out_dim: usize,
    /// Nonlinearity applied to the output.
    pub activation: Activation,
    /// Offset of `W [out × in]` (row-major) in the parameter vector.
    pub weight: usize,
    /// Offset of `b [out]`.
    pub bias: usize,
}

/// A chain of dense layers (the shape only; see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    layers: Vec<Layer>,
}

impl Mlp {
    /// Layers `sizes[0] → sizes[1] → … → sizes[L]`, every layer but the last with `hidden`,
    /// the last with `output`; parameters laid out from `offset` on.
    pub fn new(sizes: &[usize], hidden: Activation, output: Activation, offset: usize) -> Mlp {
        assert!(
            sizes.len() >= 2,
            "an MLP needs at least an input and an output size"
        );
        let mut off = offset;
        let mut layers = Vec::with_capacity(sizes.len() - 1);
        for (l, w) in sizes.windows(2).enumerate() {
            let activation = if l + 2 == sizes.len() { output } else { hidden };
            let weight = off;
            let bias = weight + w[0] * w[1];
            off = bias + w[1];
            layers.push(Layer {
                in_dim: w[0],
                out_dim: w[1],
                activation,
                weight,
                bias,
            });
        }
        Mlp { layers }
    }

    /// The layers in order.
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// Input width.
    pub fn in_dim(&self) -> usize {
        self.layers[0].in_dim
    }

    /// Output width.
    pub fn out_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].out_dim
    }

    /// Widest layer output (sizes the workspaces).
    pub fn max_width(&self) -> usize {
        self.layers
            .iter()
            .map(|l| l.out_dim.max(l.in_dim))
            .max()
            .unwrap_or(0)
    }

    /// One past the last parameter index used.
    pub fn end(&self) -> usize {
        let last = &self.layers[self.layers.len() - 1];
        last.bias + last.out_dim
    }

    /// Flux 0.12's `glorot_uniform` for every weight, zero biases:
    /// `W_oi = (u − ½)·√(24/(in + out))`, `u ~ U[0, 1)` in f32, i.e. `U(−a, a)` with `a = √(6/(in+out))`.
    /// Draws go in Julia's column-major order of `W [out × in]` (output index fastest), layer by
    /// layer; biases draw nothing (Flux's `zeros` bias).
    pub fn init_glorot<T: Real, R: Rng + ?Sized>(&self, params: &mut [T], rng: &mut R) {
        self.init_glorot_stacked_head(params, rng, 1);
    }

    /// As [`Mlp::init_glorot`], but the last layer `[out × in]` is `heads` separate
    /// `Dense(in, out/heads)` layers stacked row-wise (the fused `μ`/`logσ` head of
    /// [`crate::policy::ActorCritic`]): block `k` (rows `k·out/heads .. (k+1)·out/heads`) is drawn whole,
    /// column-major, before block `k + 1`, each with its own bound `√(24/(in + out/heads))·½`.
    ///
    /// # Panics
    /// If `heads` is 0 or does not divide the last layer's width (a programming error).
    pub fn init_glorot_stacked_head<T: Real, R: Rng + ?Sized>(
        &self,
        params: &mut [T],
        rng: &mut R,
        heads: usize,
    ) {
        let last = self.layers.len() - 1;
        for (n, l) in self.layers.iter().enumerate() {
            let blocks = if n == last { heads } else { 1 };
            assert!(
                blocks > 0 && l.out_dim % blocks == 0,
                "{blocks} heads do not split {} outputs",
                l.out_dim
            );
            let rows = l.out_dim / blocks;
            let w = &mut params[l.weight..l.weight + l.out_dim * l.in_dim];
            // Row-major storage: block k is the contiguous slice of rows k·rows .. (k+1)·rows.
            for block in w.chunks_exact_mut(rows * l.in_dim) {
                glorot_fill(block, rows, l.in_dim, rng);
            }
            params[l.bias..l.bias + l.out_dim]
                .iter_mut()
                .for_each(|b| *b = T::zero());
        }
    }

    /// Forward pass of `batch` rows of `x [batch × in]`; the layer outputs stay in `ws`
    /// (read the result with [`MlpWorkspace::output`]).
    pub fn forward<T: Real>(&self, params: &[T], x: &[T], batch: usize, ws: &mut MlpWorkspace<T>) {
        assert!(
            batch <= ws.max_batch,
            "batch {batch} exceeds the workspace ({})",
            ws.max_batch
        );
        assert!(x.len() >= batch * self.in_dim(), "input too short");
        for (l, layer) in self.layers.iter().enumerate() {
            let (done, rest) = ws.outs.split_at_mut(l);
            let input: &[T] = if l == 0 { x } else { &done[l - 1] };
            let y = &mut rest[0][..batch * layer.out_dim];
            let b = &params[layer.bias..layer.bias + layer.out_dim];
            y.chunks_exact_mut(layer.out_dim)
                .for_each(|row| row.copy_from_slice(b));
            let w = &params[layer.weight..layer.weight + layer.out_dim * layer.in_dim];
            gemm_abt(batch, layer.in_dim, layer.out_dim, input, w, T::one(), y);
            layer.activation.apply(y);
        }
    }

    /// Backward pass after [`Mlp::forward`] on the same `x` and `batch`: reads `∂L/∂Y_L` from
    /// [`MlpWorkspace::output_grad_mut`] and **adds** `∂L/∂θ` into `grads` (same layout as
    /// `params`). The workspace's gradient buffers are overwritten.
    pub fn backward<T: Real>(
        &self,
        params: &[T],
        x: &[T],
        batch: usize,
        ws: &mut MlpWorkspace<T>,
        grads: &mut [T],
    ) {
        for (l, layer) in self.layers.iter().enumerate().rev() {
            let (lo, hi) = ws.deltas.split_at_mut(l);
            let dz = &mut hi[0][..batch * layer.out_dim];
            layer
                .activation
                .backprop(&ws.outs[l][..batch * layer.out_dim], dz);
            let input: &[T] = if l == 0 { x } else { &ws.outs[l - 1] };
            let gw = &mut grads[layer.weight..layer.weight + layer.out_dim * layer.in_dim];
            gemm_atb(layer.out_dim, batch, layer.in_dim, dz, input, T::one(), gw);
            let gb = &mut grads[layer.bias..layer.bias + layer.out_dim];
            for row in dz.chunks_exact(layer.out_dim) {
                gb.iter_mut().zip(row).for_each(|(g, &d)| *g = *g + d);
            }
            if l > 0 {
                let w = &params[layer.weight..layer.weight + layer.out_dim * layer.in_dim];
                let dx = &mut lo[l - 1][..batch * layer.in_dim];
                gemm_ab(batch, layer.out_dim, layer.in_dim, dz, w, T::zero(), dx);
            }
        }
    }
}

/// Fill a row-major `w [out × in]` as Flux 0.12's `glorot_uniform(rng, out, in)`:
/// `w_oi = (u − ½)·√(24/(in + out))`, `u ~ U[0, 1)` drawn in f32 in column-major order
/// (output index fastest, as Julia fills `rand(Float32, out, in)`).
pub fn glorot_fill<T: Real, R: Rng + ?Sized>(w: &mut [T], out_dim: usize, in_dim: usize, rng: &mut R) {
    assert_eq!(w.len(), out_dim * in_dim, "weight block has the wrong size");
    let scale = (24.0f32 / (in_dim + out_dim) as f32).sqrt();
    for i in 0..in_dim {
        for o in 0..out_dim {
            let u: f32 = rng.random();
            w[o * in_dim + i] = T::of(((u - 0.5) * scale) as f64);
        }
    }
}

/// Preallocated activations and gradients for batches of up to `max_batch` rows.
#[derive(Clone, Debug)]
pub struct MlpWorkspace<T> {
    outs: Vec<Vec<T>>,
    deltas: Vec<Vec<T>>,
    max_batch: usize,
}

impl<T: Real> MlpWorkspace<T> {
    /// Buffers for `mlp` and up to `max_batch` rows.
    pub fn new(mlp: &Mlp, max_batch: usize) -> Self {
        let outs: Vec<Vec<T>> = mlp
            .layers
            .iter()
            .map(|l| vec![T::zero(); max_batch * l.out_dim])
            .collect();
        MlpWorkspace {
            deltas: outs.clone(),
            outs,
            max_batch,
        }
    }

    /// Largest batch these buffers hold.
    pub fn max_batch(&self) -> usize {
        self.max_batch
    }

    /// The network output of the last forward pass (`batch × out`).
    pub fn output(&self, batch: usize) -> &[T] {
        let last = self.outs.last().expect("MLP has layers");
        &last[..batch * (last.len() / self.max_batch.max(1))]
    }

    /// Where the caller writes `∂L/∂Y_L` before [`Mlp::backward`] (`batch × out`).
    pub fn output_grad_mut(&mut self, batch: usize) -> &mut [T] {
        let width = self.outs.last().expect("MLP has layers").len() / self.max_batch.max(1);
        &mut self.deltas.last_mut().expect("MLP has layers")[..batch * width]
    }

    /// Both at once: the output and the buffer for its gradient.
    pub fn output_and_grad_mut(&mut self, batch: usize) -> (&[T], &mut [T]) {
        let width = self.outs.last().expect("MLP has layers").len() / self.max_batch.max(1);
        let out = &self.outs.last().expect("MLP has layers")[..batch * width];
        let grad = &mut self.deltas.last_mut().expect("MLP has layers")[..batch * width];
        (out, grad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// L = Σ c ⊙ Y over a 3-layer net with every activation; ∂L/∂θ by central differences.
    #[test]
    fn backward_matches_central_differences_in_f64() {
        for (hidden, output) in [
            (Activation::Tanh, Activation::Identity),
            (Activation::Relu, Activation::Tanh),
        ] {
            let mlp = Mlp::new(&[3, 5, 4, 2], hidden, output, 0);
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let mut p = vec![0.0f64; mlp.end()];
            mlp.init_glorot(&mut p, &mut rng);
            // Non-zero biases so ReLU kinks are not hit at exactly zero.
            p.iter_mut()
                .enumerate()
                .for_each(|(i, v)| *v += 0.05 * ((i as f64) * 1.3).sin());
            let batch = 4;
            let x: Vec<f64> = (0..batch * 3).map(|i| ((i as f64) * 0.7).cos()).collect();
            let c: Vec<f64> = (0..batch * 2).map(|i| 1.0 + 0.1 * i as f64).collect();
            let mut ws = MlpWorkspace::new(&mlp, batch);
            let loss = |p: &[f64], ws: &mut MlpWorkspace<f64>| {
                mlp.forward(p, &x, batch, ws);
                ws.output(batch).iter().zip(&c).map(|(y, c)| y * c).sum::<f64>()
            };
            loss(&p, &mut ws);
            ws.output_grad_mut(batch).copy_from_slice(&c);
            let mut g = vec![0.0; p.len()];
            mlp.backward(&p, &x, batch, &mut ws, &mut g);
            for j in 0..p.len() {
                let h = 1e-6;
                let mut q = p.clone();
                q[j] += h;
                let lp = loss(&q, &mut ws);
                q[j] -= 2.0 * h;
                let lm = loss(&q, &mut ws);
                let fd = (lp - lm) / (2.0 * h);
                assert!(
                    (fd - g[j]).abs() < 1e-7 * (1.0 + fd.abs()),
                    "param {j}: fd {fd} vs {}",
                    g[j]
                );
            }
        }
    }

    #[test]
    fn layout_and_glorot_bounds() {
        // 21→256→256→8: W0 at 0, b0 at 21·256, W1 after it, …
        let mlp = Mlp::new(&[21, 256, 256, 8], Activation::Tanh, Activation::Identity, 10);
        let l = mlp.layers();
        assert_eq!((l[0].weight, l[0].bias), (10, 10 + 21 * 256));
        assert_eq!(l[1].weight, 10 + 21 * 256 + 256);
        assert_eq!(
            mlp.end(),
            10 + (21 * 256 + 256) + (256 * 256 + 256) + (256 * 8 + 8)
        );
        let mut p = vec![1.0f32; mlp.end()];
        mlp.init_glorot(&mut p, &mut ChaCha8Rng::seed_from_u64(1));
        // |W| ≤ √(6/(21+256)) = 0.14718 for the first layer; mean of U(−a,a) ≈ 0 (5376 draws:
        // std of the mean = a/√3/√5376 ≈ 0.0012).
        let w0 = &p[l[0].weight..l[0].bias];
        let a = (6.0f32 / 277.0).sqrt();
        assert!(w0.iter().all(|w| w.abs() <= a));
        assert!(w0.iter().map(|w| w.abs()).fold(0.0, f32::max) > 0.95 * a);
        assert!((w0.iter().sum::<f32>() / w0.len() as f32).abs() < 0.006);
        assert!(p[l[0].bias..l[1].weight].iter().all(|&b| b == 0.0));
        assert!(
            p[..10].iter().all(|&v| v == 1.0),
            "params before the offset untouched"
        );
    }

    #[test]
    fn forward_matches_a_hand_computed_net() {
        // 2→2 tanh → 1 identity with W0 = [[1, 2], [−1, 0.5]], b0 = [0.1, −0.2], W1 = [[2, −3]], b1 = [0.5].
        // x = (0.3, −0.4): z0 = (0.3 − 0.8 + 0.1, −0.3 − 0.2 − 0.2) = (−0.4, −0.7);
        // y = 2·tanh(−0.4) − 3·tanh(−0.7) + 0.5.
        let mlp = Mlp::new(&[2, 2, 1], Activation::Tanh, Activation::Identity, 0);
        let p = [1.0, 2.0, -1.0, 0.5, 0.1, -0.2, 2.0, -3.0, 0.5f64];
        let mut ws = MlpWorkspace::new(&mlp, 1);
        mlp.forward(&p, &[0.3, -0.4], 1, &mut ws);
        let expected = 2.0 * (-0.4f64).tanh() - 3.0 * (-0.7f64).tanh() + 0.5;
        assert!((ws.output(1)[0] - expected).abs() < 1e-15);
    }
}
