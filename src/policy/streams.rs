//! The random streams of a run: one ChaCha8 generator per purpose, all seeded with the run's seed
//! (or `eval.seed`) and told apart by their stream number, so that adding draws to one purpose never
//! shifts another (docs/training.md).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Stream of the networks' initial weights.
pub const STREAM_INIT: u64 = 0;
/// Stream of the policy's action noise during training.
pub const STREAM_POLICY: u64 = 1;
/// Stream of the minibatch shuffles.
pub const STREAM_SHUFFLE: u64 = 2;
/// Stream of the evaluation's action noise (seeded with `eval.seed`).
pub const STREAM_EVAL: u64 = 3;

/// A seeded stream.
pub fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}
