//! A policy-only copy of a checkpoint: the same file format with the training state left out.
//!
//! A training checkpoint of a 256×256 network is three quarters training state: ADAM's two
//! moments (twice the weights) and the rollout in progress. A trained policy that is shipped to
//! be evaluated, flown or exported needs none of it. The copy keeps every tensor but
//! `optimizer.*`, `rollout.*` and `env.obs`, and the metadata with `policy_only = true`,
//! `rollout_len = 0` and no saved env state, under a new checksum. Acting with it is acting with
//! the original, bit for bit (the weights and observation statistics are the same bytes);
//! [`Checkpoint::restore`] and [`Checkpoint::load_adam`] refuse it by name.

use crate::checkpoint::format::{serialize, NamedTensor, CHECKSUM_ALGORITHM};
use crate::checkpoint::Checkpoint;
use crate::io::write_atomic;
use crate::Result;
use std::path::Path;

/// Whether the tensor `name` is training state, left out of a policy-only copy.
pub fn is_training_state(name: &str) -> bool {
    name.starts_with("optimizer.") || name.starts_with("rollout.") || name == "env.obs"
}

impl Checkpoint {
    /// The bytes of a policy-only copy of this checkpoint (module docs).
    pub fn policy_only_bytes(&self) -> Result<Vec<u8>> {
        let st = self.tensors();
        let mut named: Vec<NamedTensor> = st
            .tensors()
            .into_iter()
            .filter(|(name, _)| !is_training_state(name))
            .map(|(name, t)| (name, t.dtype(), t.shape().to_vec(), t.data().to_vec()))
            .collect();
        named.sort_by(|a, b| a.0.cmp(&b.0));
        let mut meta = self.meta.clone();
        meta.rollout_len = 0;
        meta.env_state = None;
        meta.policy_only = true;
        meta.checksum = Some(CHECKSUM_ALGORITHM.into());
        serialize(&named, &meta)
    }

    /// Write a policy-only copy of this checkpoint to `out`, atomically.
    pub fn write_policy_only(&self, out: &Path) -> Result<()> {
        write_atomic(out, &self.policy_only_bytes()?)
    }

    /// Refuse a policy-only file where the training state is needed (`what`: resuming a run, or
    /// a warm start with ADAM's moments), saying what to use instead.
    pub(crate) fn require_training_state(&self, what: &str, instead: &str) -> Result<()> {
        if self.meta.policy_only {
            return Err(self.err(format!(
                "holds the policy alone (written by `flyonic export --format checkpoint`: no ADAM \
                 moments, no rollout), so it cannot serve {what}; {instead}"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::load_policy;
    use rand::SeedableRng;

    const SHIPPED: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/vtol2d_slow_improved.safetensors"
    );

    /// The copy loses exactly the training tensors, reads back as a valid checkpoint (checksum
    /// included) and acts bit for bit like the original, deterministic and sampled.
    #[test]
    fn the_copy_acts_like_the_original_and_keeps_no_training_state() {
        let full = Checkpoint::read(Path::new(SHIPPED)).unwrap();
        let bytes = full.policy_only_bytes().unwrap();
        let dir = std::env::temp_dir().join(format!("flyonic-policy-only-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("policy.safetensors");
        full.write_policy_only(&out).unwrap();
        assert_eq!(std::fs::read(&out).unwrap().len(), bytes.len());
        let slim = Checkpoint::read(&out).unwrap();
        assert!(slim.meta.policy_only && !full.meta.policy_only);
        assert_eq!(slim.meta.rollout_len, 0);
        let names = |c: &Checkpoint| {
            let mut v: Vec<String> = c.tensors().names().into_iter().map(str::to_string).collect();
            v.sort();
            v
        };
        let kept: Vec<String> = names(&full)
            .into_iter()
            .filter(|n| !is_training_state(n))
            .collect();
        assert_eq!(names(&slim), kept);
        assert!(names(&full)
            .iter()
            .any(|n| n.starts_with("optimizer.exp_avg_sq.")));
        assert!(
            bytes.len() * 2 < full.bytes().len(),
            "{} of {}",
            bytes.len(),
            full.bytes().len()
        );

        let (mut a, mut b) = (
            load_policy(Path::new(SHIPPED)).unwrap(),
            load_policy(&out).unwrap(),
        );
        let (od, na) = (a.policy.obs_dim(), a.policy.action_dim());
        let rows = 5;
        let obs: Vec<f64> = (0..rows * od)
            .map(|i| ((i * 37 % 23) as f64 - 11.0) * 0.3)
            .collect();
        for deterministic in [true, false] {
            let (mut xa, mut xb) = (vec![0.0; rows * na], vec![0.0; rows * na]);
            let mut ra = rand_chacha::ChaCha8Rng::seed_from_u64(9);
            let mut rb = rand_chacha::ChaCha8Rng::seed_from_u64(9);
            a.policy.act(&obs, rows, deterministic, &mut ra, &mut xa);
            b.policy.act(&obs, rows, deterministic, &mut rb, &mut xb);
            assert_eq!(xa, xb, "deterministic = {deterministic}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Resuming from the copy or taking ADAM's moments from it is refused with the reason and
    /// the way out; the original serves both.
    #[test]
    fn the_copy_refuses_to_resume_or_to_hand_on_adam() {
        let full = Checkpoint::read(Path::new(SHIPPED)).unwrap();
        let slim = Checkpoint::from_bytes(Path::new("policy.safetensors"), full.policy_only_bytes().unwrap())
            .unwrap();
        assert!(full.require_training_state("x", "y").is_ok());
        let e = slim
            .require_training_state("resuming a run", "resume from the run's own checkpoint")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("policy.safetensors") && e.contains("policy alone") && e.contains("resuming a run"),
            "{e}"
        );
    }
}
