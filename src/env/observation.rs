//! Observation layouts (docs/environments.md, Observation). Both are written in place into the environment's
//! buffer, so entries that the original stops refreshing keep their previous values.

use crate::env::config::{NextNextAfterLast, VelocityFrame};
use crate::env::course::Course;
use crate::sim::integrate::RigidBodyState;
use crate::{Error, Result};

/// Length of the 3D observation.
pub const OBS_DIM_3D: usize = 21;
/// Length of the 2D observation.
pub const OBS_DIM_2D: usize = 11;

/// Names of the 3D observation entries (0-based index = the original's 1-based index − 1).
pub const NAMES_3D: [&str; OBS_DIM_3D] = [
    "x_W.x",
    "x_W.y",
    "x_W.z",
    "R_W[:,1].x",
    "R_W[:,1].y",
    "R_W[:,1].z",
    "R_W[:,3].x",
    "R_W[:,3].y",
    "R_W[:,3].z",
    "v_B.x",
    "v_B.y",
    "v_B.z",
    "omega_B.x",
    "omega_B.y",
    "omega_B.z",
    "target.x - x",
    "target.y - y",
    "target.z - z",
    "next.x - target.x",
    "next.y - target.y",
    "next.z - target.z",
];

/// The 3D entries that change meaning with `lookahead_targets`: the world x and y with 2 targets
/// ahead, the horizontal part of the third target's segment `w[cp+2] − w[cp+1]` with 3.
pub const LOOKAHEAD3_ENTRIES: [usize; 2] = [0, 1];

/// The 3D entries of the horizontal part of the next segment, `w[cp+1] − w[cp]`: the same kind of
/// quantity as [`LOOKAHEAD3_ENTRIES`] with 3 targets ahead, one target earlier.
pub const NEXT_SEGMENT_XY_ENTRIES: [usize; 2] = [18, 19];

/// Names of the 3D observation entries with `lookahead_targets = 3`: entries 0 and 1 show the
/// horizontal part of the third target's segment instead of the world x and y.
pub const NAMES_3D_LOOKAHEAD3: [&str; OBS_DIM_3D] = {
    let mut n = NAMES_3D;
    n[LOOKAHEAD3_ENTRIES[0]] = "after_next.x - next.x";
    n[LOOKAHEAD3_ENTRIES[1]] = "after_next.y - next.y";
    n
};

/// The 3D names with `velocity_frame = "world"`: entries 9–11 hold `v_W = R_W·v_B`.
pub const NAMES_3D_WORLD_VELOCITY: [&str; OBS_DIM_3D] = with_world_velocity(NAMES_3D);

/// The 3D names with `lookahead_targets = 3` and `velocity_frame = "world"`.
pub const NAMES_3D_LOOKAHEAD3_WORLD_VELOCITY: [&str; OBS_DIM_3D] = with_world_velocity(NAMES_3D_LOOKAHEAD3);

const fn with_world_velocity(mut n: [&'static str; OBS_DIM_3D]) -> [&'static str; OBS_DIM_3D] {
    n[9] = "v_W.x";
    n[10] = "v_W.y";
    n[11] = "v_W.z";
    n
}

/// Refuse a warm start (or an evaluation) across a change of `velocity_frame`: the velocity
/// entries would hold another quantity, and no weight surgery maps `v_B` to `R_W·v_B`.
/// `source` says what the policy is, for the error.
pub fn check_velocity_frame(trained: VelocityFrame, to: VelocityFrame, source: &str) -> Result<()> {
    if trained == to {
        return Ok(());
    }
    Err(Error::invalid(
        "env.velocity_frame",
        format!("\"{}\"", to.name()),
        format!(
            "{source} was trained with velocity_frame = \"{}\": the velocity entries would hold \
             another quantity; set it in the env",
            trained.name()
        ),
    ))
}

/// The names of the 3D observation entries for `lookahead_targets` (2 or 3) and the velocity frame.
pub fn names_3d(lookahead_targets: usize, frame: VelocityFrame) -> &'static [&'static str; OBS_DIM_3D] {
    match (lookahead_targets == 3, frame == VelocityFrame::World) {
        (false, false) => &NAMES_3D,
        (true, false) => &NAMES_3D_LOOKAHEAD3,
        (false, true) => &NAMES_3D_WORLD_VELOCITY,
        (true, true) => &NAMES_3D_LOOKAHEAD3_WORLD_VELOCITY,
    }
}

/// Names of the 2D observation entries.
pub const NAMES_2D: [&str; OBS_DIM_2D] = [
    "x_W.x",
    "x_W.z",
    "R_W[1,1]",
    "R_W[3,1]",
    "v_B.x",
    "v_B.y",
    "omega_B.z",
    "target.x - x",
    "target.z - z",
    "next.x - target.x",
    "next.z - target.z",
];

/// The 3D observation: `x_W`, `R_W[:,1]` (body x axis), `R_W[:,3]` (body z = thrust axis), `v_B`,
/// `ω_B`, `w[cp] − x_W`, and `w[cp+1] − w[cp]` — the last three only while cp ≤ N (otherwise kept,
/// or zeroed with [`NextNextAfterLast::Zero`]). cp is the current target; after the last one it
/// is the dummy point. `w[cp+1]` is [`Course::lookahead`] (for the last target the dummy point, or
/// with `final_lookahead = "straight"` the last segment continued).
///
/// With `lookahead_targets = 3` (improvement) entries 0 and 1 hold the x and y of
/// `w[cp+2] − w[cp+1]` ([`Course::lookahead_after`] minus [`Course::lookahead`]) instead of the
/// world x and y, under the same "only while cp ≤ N" rule; the world height `x_W.z` stays, since
/// the ground is the one thing in the env that is not invariant under a shift of the course.
#[inline]
pub fn write_3d(obs: &mut [f64], s: &RigidBodyState, course: &Course, after_last: NextNextAfterLast) {
    let obs = &mut obs[..OBS_DIM_3D];
    let x = &s.x_w;
    let r = &s.r_w;
    let cp = course.next_target();
    let target = course.points()[cp];
    let third = course.lookahead_targets() == 3;
    if !third {
        obs[0] = x.x;
        obs[1] = x.y;
    }
    obs[2] = x.z;
    for i in 0..3 {
        obs[3 + i] = r[(i, 0)];
        obs[6 + i] = r[(i, 2)];
        obs[9 + i] = s.v_b[i];
        obs[12 + i] = s.omega_b[i];
        obs[15 + i] = target[i] - x[i];
    }
    if cp < course.n_targets() {
        let next = course.lookahead(cp);
        for i in 0..3 {
            obs[18 + i] = next[i] - target[i];
        }
        if third {
            let after = course.lookahead_after(cp);
            obs[0] = after.x - next.x;
            obs[1] = after.y - next.y;
        }
    } else if after_last == NextNextAfterLast::Zero {
        obs[18..21].fill(0.0);
        if third {
            obs[..2].fill(0.0);
        }
    }
}

/// With `velocity_frame = "world"` (improvement, quadrotor envs): overwrite the velocity entries
/// `velocity` (3D entries 9–11, written as `v_B` by [`write_3d`]) with the world-frame velocity
/// `v_W = R_W·v_B`, the frame of the target entries `w[cp] − x_W` beside them.
#[inline]
pub fn write_world_velocity(velocity: &mut [f64], s: &RigidBodyState) {
    let v_w = s.r_w * s.v_b;
    velocity.copy_from_slice(v_w.as_slice());
}

/// The 2D observation: `x`, `z`, `R_W[1,1]`, `R_W[3,1]`, `v_B,x`, `v_B,y`, `ω_B,z`, the x and z
/// parts of `w[cp] − x_W`, and the x and z parts of `w[cp+1] − w[cp]` (only while cp ≤ N, as in 3D).
#[inline]
pub fn write_2d(obs: &mut [f64], s: &RigidBodyState, course: &Course, after_last: NextNextAfterLast) {
    let obs = &mut obs[..OBS_DIM_2D];
    let x = &s.x_w;
    let cp = course.next_target();
    let target = course.points()[cp];
    obs[0] = x.x;
    obs[1] = x.z;
    obs[2] = s.r_w[(0, 0)];
    obs[3] = s.r_w[(2, 0)];
    obs[4] = s.v_b.x;
    obs[5] = s.v_b.y;
    obs[6] = s.omega_b.z;
    obs[7] = target.x - x.x;
    obs[8] = target.z - x.z;
    if cp < course.n_targets() {
        let next = course.lookahead(cp);
        obs[9] = next.x - target.x;
        obs[10] = next.z - target.z;
    } else if after_last == NextNextAfterLast::Zero {
        obs[9] = 0.0;
        obs[10] = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::config::FinalLookahead;
    use crate::{Mat3, Vec3};

    /// With `final_lookahead = "straight"` only the last target's "waypoint after the next" changes,
    /// to the last segment continued; the dummy point is shown otherwise (3D and 2D).
    #[test]
    fn final_lookahead_changes_only_the_last_targets_entries() {
        // Start, two targets, then a dummy point at a right angle to the last segment.
        let pts = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 2.0),
            Vec3::new(3.0, 0.0, 3.0),
            Vec3::new(3.0, 0.0, 7.0),
        ];
        let s = RigidBodyState {
            x_w: Vec3::new(0.5, 0.0, 0.25),
            v_b: Vec3::zeros(),
            r_w: Mat3::identity(),
            omega_b: Vec3::zeros(),
            t: 0.0,
        };
        let obs = |f: FinalLookahead, next: usize| {
            let mut c = Course::with_lookahead(f, 2);
            c.load(3, &pts, "t").unwrap();
            c.restart_at(next);
            let (mut o3, mut o2) = (vec![0.0; OBS_DIM_3D], vec![0.0; OBS_DIM_2D]);
            write_3d(&mut o3, &s, &c, NextNextAfterLast::Keep);
            write_2d(&mut o2, &s, &c, NextNextAfterLast::Keep);
            (o3, o2)
        };
        let (d1, s1) = (obs(FinalLookahead::Dummy, 1), obs(FinalLookahead::Straight, 1));
        assert_eq!(d1, s1, "before the last target nothing changes");
        assert_eq!(&d1.0[18..21], &[2.0, 0.0, 1.0]);
        let (d2, s2) = (obs(FinalLookahead::Dummy, 2), obs(FinalLookahead::Straight, 2));
        // Dummy: w_3 − w_2 = (0, 0, 4); straight: w_2 − w_1 = (2, 0, 1).
        assert_eq!(&d2.0[18..21], &[0.0, 0.0, 4.0]);
        assert_eq!(&s2.0[18..21], &[2.0, 0.0, 1.0]);
        assert_eq!((d2.1[9], d2.1[10]), (0.0, 4.0));
        assert_eq!((s2.1[9], s2.1[10]), (2.0, 1.0));
        assert_eq!(&d2.0[..18], &s2.0[..18]);
        assert_eq!(&d2.1[..9], &s2.1[..9]);
    }

    /// With `lookahead_targets = 3` entries 0 and 1 show the horizontal part of
    /// `w[cp+2] − w[cp+1]` by hand: the third target while it exists, then the shown segment
    /// repeated (dummy or straight, as `final_lookahead` says); after the last target they are kept
    /// or zeroed as entries 18–20 are. Every other entry is the 2-target observation's.
    #[test]
    fn a_third_target_replaces_the_world_x_and_y() {
        // Start, three targets, dummy point.
        let pts = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 2.0, 0.5),
            Vec3::new(4.0, 3.0, 1.0),
            Vec3::new(4.0, -5.0, 1.0),
        ];
        let s = RigidBodyState {
            x_w: Vec3::new(7.0, 8.0, 0.25),
            v_b: Vec3::zeros(),
            r_w: Mat3::identity(),
            omega_b: Vec3::zeros(),
            t: 0.0,
        };
        let obs = |f: FinalLookahead, targets: usize, next: usize, after: NextNextAfterLast| {
            let mut c = Course::with_lookahead(f, targets);
            c.load(4, &pts, "t").unwrap();
            if next < 4 {
                c.restart_at(next);
            } else {
                c.restart_at(3);
                // Reaching the last target makes the dummy point current.
                assert!(c.check_arrival(&pts[3], 0.5).is_some());
            }
            let mut o = vec![-1.0; OBS_DIM_3D];
            write_3d(&mut o, &s, &c, after);
            o
        };
        use FinalLookahead::{Dummy, Straight};
        let keep = NextNextAfterLast::Keep;
        // cp = 1: w3 − w2 = (3, 1, ·); cp = 2: w4 − w3 (dummy) = (0, −8) or, straight, w3 − w2.
        let cases = [
            (Dummy, 1, [3.0, 1.0]),
            (Straight, 1, [3.0, 1.0]),
            (Dummy, 2, [0.0, -8.0]),
            (Straight, 2, [3.0, 1.0]),
            // cp = 3, the last target: the shown segment repeated, a + (a − w3).
            (Dummy, 3, [0.0, -8.0]),
            (Straight, 3, [3.0, 1.0]),
        ];
        for (f, next, xy) in cases {
            let (two, three) = (obs(f, 2, next, keep), obs(f, 3, next, keep));
            assert_eq!(&three[..2], &xy, "{f:?}, cp = {next}");
            assert_eq!(&two[..2], &[7.0, 8.0]);
            assert_eq!(&two[2..], &three[2..], "{f:?}, cp = {next}");
        }
        // After the last target: kept (here the buffer's −1) or zeroed, as entries 18–20.
        let kept = obs(Dummy, 3, 4, keep);
        assert_eq!((&kept[..2], &kept[18..21]), (&[-1.0, -1.0][..], &[-1.0; 3][..]));
        assert_eq!(kept[2], 0.25, "the height stays");
        let zeroed = obs(Dummy, 3, 4, NextNextAfterLast::Zero);
        assert_eq!((&zeroed[..2], &zeroed[18..21]), (&[0.0, 0.0][..], &[0.0; 3][..]));
    }
}
