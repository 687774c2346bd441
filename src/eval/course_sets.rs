//! Held-out course sets for a policy that is trained on random courses and reported on the office
//! track (docs/training.md, "Validation and test courses"). Two splits, drawn alike from seeds of
//! their own: the **validation** set, the only one a decision (phase settings, steps, which
//! checkpoint) may look at, and the **test** set, which is only reported.
//!
//! Each set holds `4·k` courses of the office track's shape (ten points at z = 0.4 m, the first the
//! start), `k` of each family, in this order:
//!
//! ```text
//! jittered   p'_i = p_i + (U(−J, J), U(−J, J), 0)                       i ≥ 1, J = 0.75 m
//! mirrored   p'_i = (x_i, 2·y_0 − y_i, z_i), then jittered               (mirror about the start's y)
//! rotated    p'_i = p_0 + R_z(θ)(p_i − p_0), θ ~ U(−30°, 30°), then jittered
//! random     the `horizontal` generator of the training courses (start (11, 3, 0.4), increments
//!            (U(−8, 0), U(−4, 4), 0))
//! ```
//!
//! The start `p_0` stays where the office track has it. All draws come from one ChaCha8 stream of
//! the split's seed, family after family and point after point, so a set is a pure function of
//! its seed and size (`flyonic courses office-like --split S` writes it).

use crate::sim::path::{office_track, WaypointGenerator};
use crate::{Error, Result, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seed of the validation split.
pub const VALIDATION_SEED: u64 = 20_270_001;
/// Seed of the test split.
pub const TEST_SEED: u64 = 20_270_002;
/// Courses per family in a shipped set (4 families: 200 courses).
pub const PER_FAMILY: usize = 50;
/// Jitter half-width `J` \[m\].
pub const JITTER: f64 = 0.75;
/// Largest rotation \[rad\] (30°).
pub const MAX_ROTATION: f64 = std::f64::consts::PI / 6.0;

/// Which set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Split {
    /// For decisions.
    Validation,
    /// For reports only.
    Test,
}

impl Split {
    /// Its seed.
    pub fn seed(self) -> u64 {
        match self {
            Split::Validation => VALIDATION_SEED,
            Split::Test => TEST_SEED,
        }
    }
}

/// `4·per_family` office-like courses drawn from `seed` (module docs); `per_family` in 1..=10 000.
pub fn office_like(seed: u64, per_family: usize) -> Result<Vec<Vec<Vec3>>> {
    if !(1..=10_000).contains(&per_family) {
        return Err(Error::invalid("--per-family", per_family, "1 to 10000 courses"));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let office = office_track();
    let p0 = office[0];
    let jitter = |pts: Vec<Vec3>, rng: &mut ChaCha8Rng| -> Vec<Vec3> {
        pts.into_iter()
            .enumerate()
            .map(|(i, p)| {
                if i == 0 {
                    return p;
                }
                let dx = rng.random_range(-JITTER..JITTER);
                let dy = rng.random_range(-JITTER..JITTER);
                p + Vec3::new(dx, dy, 0.0)
            })
            .collect()
    };
    let mut out = Vec::with_capacity(4 * per_family);
    for _ in 0..per_family {
        out.push(jitter(office.clone(), &mut rng));
    }
    for _ in 0..per_family {
        let mirrored = office
            .iter()
            .map(|p| Vec3::new(p.x, 2.0 * p0.y - p.y, p.z))
            .collect();
        out.push(jitter(mirrored, &mut rng));
    }
    for _ in 0..per_family {
        let th = rng.random_range(-MAX_ROTATION..MAX_ROTATION);
        let (s, c) = th.sin_cos();
        let rotated = office
            .iter()
            .map(|p| {
                let d = p - p0;
                p0 + Vec3::new(c * d.x - s * d.y, s * d.x + c * d.y, d.z)
            })
            .collect();
        out.push(jitter(rotated, &mut rng));
    }
    let horizontal = WaypointGenerator::horizontal();
    for _ in 0..per_family {
        out.push(horizontal.generate(office.len(), &mut rng));
    }
    Ok(out)
}

/// The courses as JSON, one course per line: `[[[x, y, z], …], …]` (what `flyonic eval
/// --trajectories` reads), with the shortest round-trip decimal of every number.
pub fn to_json(courses: &[Vec<Vec3>]) -> String {
    let mut s = String::from("[\n");
    for (k, c) in courses.iter().enumerate() {
        let pts: Vec<String> = c
            .iter()
            .map(|p| format!("[{:?}, {:?}, {:?}]", p.x, p.y, p.z))
            .collect();
        s.push_str(&format!(
            " [{}]{}\n",
            pts.join(", "),
            if k + 1 < courses.len() { "," } else { "" }
        ));
    }
    s.push_str("]\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_families_keep_the_start_and_the_shape_of_the_office_track() {
        let set = office_like(VALIDATION_SEED, 20).unwrap();
        assert_eq!(set.len(), 80);
        let office = office_track();
        for (k, c) in set.iter().enumerate() {
            assert_eq!(c.len(), office.len());
            assert_eq!(c[0], office[0], "course {k} starts at the office start");
            assert!(c.iter().all(|p| p.z == 0.4), "course {k} is horizontal");
            match k / 20 {
                0 => assert!(c.iter().zip(&office).all(|(p, q)| (p - q).amax() <= JITTER)),
                1 => assert!(c
                    .iter()
                    .zip(&office)
                    .all(|(p, q)| (p.x - q.x).abs() <= JITTER && (p.y - (6.0 - q.y)).abs() <= JITTER)),
                2 => {
                    // Distances from the start are those of the office track up to the jitter.
                    for (p, q) in c.iter().zip(&office).skip(1) {
                        let (d, e) = ((p - c[0]).norm(), (q - office[0]).norm());
                        assert!((d - e).abs() <= JITTER * 2f64.sqrt() + 1e-12, "{d} vs {e}");
                    }
                }
                _ => assert!(c.windows(2).all(|w| {
                    let d = w[1] - w[0];
                    (-8.0..0.0).contains(&d.x) && (-4.0..4.0).contains(&d.y)
                })),
            }
        }
        // A pure function of the seed; the splits differ.
        assert_eq!(set, office_like(VALIDATION_SEED, 20).unwrap());
        assert_ne!(set, office_like(TEST_SEED, 20).unwrap());
        assert!(office_like(1, 0)
            .unwrap_err()
            .to_string()
            .contains("--per-family"));
    }

    #[test]
    fn the_json_is_what_eval_reads() {
        let set = office_like(TEST_SEED, 1).unwrap();
        let back: Vec<Vec<[f64; 3]>> = serde_json::from_str(&to_json(&set)).unwrap();
        let again: Vec<Vec<Vec3>> = back
            .iter()
            .map(|c| c.iter().map(|&p| Vec3::from(p)).collect())
            .collect();
        assert_eq!(again, set);
    }
}
