//! Warm starts across a change of the observation (docs/training.md, Seeing a third target).
//!
//! A policy trained with `env.lookahead_targets = 2` reads the world x and y in observation
//! entries 0 and 1; with `lookahead_targets = 3` the same entries hold the horizontal part of the
//! third target's segment, `w[cp+2] − w[cp+1]`. Continuing such a policy ("network surgery", as in
//! OpenAI Five's continual training) sets, for both networks' first layers, the weight columns of
//! those entries to zero, with their ADAM moments, so the continued policy starts out ignoring
//! the new entries instead of reading them as a position, and gives entries 0 and 1 the
//! normaliser statistics of entries 18 and 19 (`w[cp+1] − w[cp]`, the same kind of quantity one
//! target earlier), so that the new inputs arrive at a scale the first layer can learn from.

use crate::env::observation::{LOOKAHEAD3_ENTRIES, NEXT_SEGMENT_XY_ENTRIES};
use crate::train::learner::Learner;
use crate::{Error, Result};

/// Prepare `learner` (just loaded from a checkpoint whose training env showed `from` targets
/// ahead) for an env that shows `to`. Returns a message for the log when it changed anything.
pub fn adapt_lookahead(learner: &mut Learner, from: usize, to: usize) -> Result<Option<String>> {
    match (from, to) {
        (a, b) if a == b => Ok(None),
        (2, 3) => {
            let od = learner.net.obs_dim();
            if od != crate::env::observation::OBS_DIM_3D {
                return Err(Error::invalid(
                    "env.lookahead_targets",
                    to,
                    format!("a warm start to 3 targets needs the quadrotor's 21 observations, not {od}"),
                ));
            }
            let first = |m: &crate::policy::mlp::Mlp| {
                let l = &m.layers()[0];
                (l.weight, l.in_dim, l.out_dim)
            };
            for (w, cols, rows) in [first(learner.net.actor()), first(learner.net.critic())] {
                for row in 0..rows {
                    for c in LOOKAHEAD3_ENTRIES {
                        let i = w + row * cols + c;
                        learner.net.params[i] = 0.0;
                        learner.adam.m[i] = 0.0;
                        learner.adam.v[i] = 0.0;
                    }
                }
            }
            if let Some(s) = learner.obs_norm.as_mut() {
                for (c, f) in LOOKAHEAD3_ENTRIES.into_iter().zip(NEXT_SEGMENT_XY_ENTRIES) {
                    s.mean[c] = s.mean[f];
                    s.var[c] = s.var[f];
                }
            }
            Ok(Some(
                "warm start from 2 targets ahead to 3: first-layer weights of observation entries 0 and 1 \
                 set to zero (train.init_from; docs/training.md, Seeing a third target)"
                    .into(),
            ))
        }
        _ => Err(Error::invalid(
            "env.lookahead_targets",
            to,
            format!(
                "train.init_from was trained with lookahead_targets = {from}; a warm start can only \
                 keep it or go from 2 to 3"
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TrainConfig;
    use crate::policy::RunningMeanStd;

    fn learner() -> Learner {
        let cfg = TrainConfig::from_toml_str(
            "[env]\nenv = \"office\"\n[policy]\nhidden = [6, 5]\nobs_norm = true\n",
            std::path::Path::new("t.toml"),
        )
        .unwrap();
        let mut l = Learner::new(&cfg, 21, 4).unwrap();
        let n = l.net.params.len();
        l.adam.m = (0..n).map(|i| 1.0 + i as f32).collect();
        l.adam.v = (0..n).map(|i| 2.0 + i as f32).collect();
        let mut s = RunningMeanStd::new(21);
        s.mean = (0..21).map(|i| i as f64).collect();
        s.var = (0..21).map(|i| 100.0 + i as f64).collect();
        l.obs_norm = Some(s);
        l
    }

    /// Exactly the first-layer weights of entries 0 and 1 (both networks) and their ADAM moments
    /// become zero, nothing else changes, and the two entries take the statistics of 18 and 19.
    #[test]
    fn from_two_to_three_targets_zeroes_exactly_the_changed_inputs() {
        let before = learner();
        let mut after = learner();
        let note = adapt_lookahead(&mut after, 2, 3).unwrap().unwrap();
        assert!(note.contains("entries 0 and 1"), "{note}");
        let mut zeroed = Vec::new();
        for m in [before.net.actor(), before.net.critic()] {
            let l = &m.layers()[0];
            assert_eq!(l.in_dim, 21);
            for row in 0..l.out_dim {
                zeroed.extend([l.weight + row * 21, l.weight + row * 21 + 1]);
            }
        }
        assert_eq!(zeroed.len(), 2 * (6 + 6));
        for i in 0..before.net.params.len() {
            let (p, m, v) = (after.net.params[i], after.adam.m[i], after.adam.v[i]);
            if zeroed.contains(&i) {
                assert_eq!((p, m, v), (0.0, 0.0, 0.0), "parameter {i}");
            } else {
                assert_eq!(
                    (p, m, v),
                    (before.net.params[i], before.adam.m[i], before.adam.v[i])
                );
            }
        }
        let s = after.obs_norm.unwrap();
        assert_eq!(
            (&s.mean[..3], &s.var[..3]),
            (&[18.0, 19.0, 2.0][..], &[118.0, 119.0, 102.0][..])
        );
        assert_eq!(&s.mean[3..], &before.obs_norm.as_ref().unwrap().mean[3..]);
    }

    #[test]
    fn other_changes_are_refused_and_no_change_is_a_no_op() {
        let mut l = learner();
        let p = l.net.params.clone();
        assert!(adapt_lookahead(&mut l, 3, 3).unwrap().is_none());
        assert!(adapt_lookahead(&mut l, 2, 2).unwrap().is_none());
        assert_eq!(l.net.params, p);
        let e = adapt_lookahead(&mut l, 3, 2).unwrap_err().to_string();
        assert!(
            e.contains("env.lookahead_targets") && e.contains("from 2 to 3"),
            "{e}"
        );
    }
}
