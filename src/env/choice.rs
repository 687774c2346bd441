//! The one place where the trainer turns the `[env]` table of a config into environments.
//!
//! `env = "quadrotor3d" | "vtol2d" | "office" | "vtol3d"` goes to the flight environments of
//! [`crate::env`] (the rest of the table is an [`EnvConfig`] file, merged onto that kind's
//! faithful defaults); `env = "point_mass"` is the toy task of [`crate::env::vec::point_mass`]. A new
//! environment is one more arm in [`EnvChoice::parse`] and in the two `make_*` functions.

use crate::env::vec::course_list::CourseVecEnv;
use crate::env::vec::point_mass::{PointMassConfig, PointMassVec};
use crate::env::{make_env, BoxSpace, EnvConfig, VecEnvironment};
use crate::{Error, Result};

/// Every environment kind a config's `env` key and a checkpoint's `env_kind` may name (an
/// allow-list: a checkpoint naming another is refused on load, so no other text reaches the
/// files written from it).
pub const ENV_KINDS: [&str; 5] = ["quadrotor3d", "vtol2d", "office", "vtol3d", "point_mass"];

/// [`ENV_KINDS`] as the allowed values of an error message: `must be "quadrotor3d", … or
/// "point_mass"`.
pub(crate) fn env_kinds_allowed() -> String {
    let quoted: Vec<String> = ENV_KINDS.iter().map(|k| format!("\"{k}\"")).collect();
    let (last, rest) = quoted.split_last().expect("ENV_KINDS is not empty");
    format!("must be {} or {last}", rest.join(", "))
}

/// A parsed `[env]` table.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvChoice {
    /// A flight environment.
    Flight(Box<EnvConfig>),
    /// The toy point mass.
    PointMass(PointMassConfig),
}

/// An env error placed under `env.` (the `[env]` table of a training config).
pub(crate) fn prefix_env(e: Error) -> Error {
    match e {
        Error::Invalid {
            field,
            value,
            allowed,
        } => Error::Invalid {
            field: format!("env.{field}"),
            value,
            allowed,
        },
        other => other,
    }
}

impl EnvChoice {
    /// Parse and validate the table (`env` names the kind).
    pub fn parse(table: &toml::Table) -> Result<Self> {
        let kind = match table.get("env") {
            Some(toml::Value::String(s)) => s.as_str(),
            Some(v) => {
                return Err(Error::invalid(
                    "env.env",
                    v,
                    "must be a string naming the environment",
                ))
            }
            None => {
                return Err(Error::invalid(
                    "env.env",
                    "missing",
                    "the [env] table must name the environment",
                ))
            }
        };
        match kind {
            "point_mass" => Ok(EnvChoice::PointMass(PointMassConfig::from_table(table)?)),
            "quadrotor3d" | "vtol2d" | "office" | "vtol3d" => Ok(EnvChoice::Flight(Box::new(
                EnvConfig::from_table(table, "[env] table").map_err(prefix_env)?,
            ))),
            other => Err(Error::invalid(
                "env.env",
                format!("\"{other}\""),
                env_kinds_allowed(),
            )),
        }
    }

    /// How many targets ahead the observation shows (env key `lookahead_targets`; the point mass
    /// has no course and counts as the default 2).
    pub fn lookahead_targets(&self) -> usize {
        match self {
            EnvChoice::Flight(c) => c.lookahead_targets,
            EnvChoice::PointMass(_) => 2,
        }
    }

    /// The frame of the observed velocity (env key `velocity_frame`; the point mass counts as
    /// the default `body`).
    pub fn velocity_frame(&self) -> crate::env::config::VelocityFrame {
        match self {
            EnvChoice::Flight(c) => c.velocity_frame,
            EnvChoice::PointMass(_) => crate::env::config::VelocityFrame::Body,
        }
    }

    /// The range of actions that has an effect and the names of the entries: a flight env's
    /// [`EnvSpec::effective_action_space`](crate::env::EnvSpec); the point mass's `[-1, 1]^dim`
    /// (it clamps its action there).
    pub fn effective_action_space(&self) -> Result<(BoxSpace, &'static [&'static str])> {
        match self {
            EnvChoice::Flight(c) => {
                let s = make_env(c)?.spec();
                Ok((s.effective_action_space, s.action_names))
            }
            EnvChoice::PointMass(c) => Ok((
                BoxSpace {
                    low: vec![-1.0; c.dim],
                    high: vec![1.0; c.dim],
                },
                &["u_1", "u_2", "u_3", "u_4"][..c.dim],
            )),
        }
    }

    /// The kind's name.
    pub fn kind_name(&self) -> &'static str {
        match self {
            EnvChoice::Flight(c) => c.env.name(),
            EnvChoice::PointMass(_) => "point_mass",
        }
    }

    /// `n` envs with auto-reset, env `i` seeded with stream `i` of `seed`; stepped on up to
    /// `threads` threads where the implementation finds it worthwhile.
    pub fn make_vec_env(
        &self,
        n: usize,
        seed: u64,
        threads: usize,
    ) -> Result<Box<dyn VecEnvironment + Send>> {
        match self {
            EnvChoice::Flight(c) => crate::env::make_vec_env(c, n, seed, threads),
            EnvChoice::PointMass(c) => Ok(Box::new(PointMassVec::new(c, n, seed))),
        }
    }

    /// `n` envs flying `courses` in turn (see [`CourseVecEnv`]).
    pub fn make_course_env(
        &self,
        n: usize,
        courses: &[Vec<[f64; 3]>],
    ) -> Result<Box<dyn VecEnvironment + Send>> {
        match self {
            EnvChoice::Flight(c) => {
                let envs = (0..n.min(courses.len()).max(1))
                    .map(|_| make_env(c))
                    .collect::<Result<Vec<_>>>()?;
                Ok(Box::new(CourseVecEnv::new(envs, courses)?))
            }
            EnvChoice::PointMass(c) => Ok(Box::new(PointMassVec::with_courses(
                c,
                n.min(courses.len()).max(1),
                courses,
            )?)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(s: &str) -> toml::Table {
        toml::from_str(s).unwrap()
    }

    #[test]
    fn kinds_and_errors() {
        assert_eq!(
            EnvChoice::parse(&table("env = \"point_mass\""))
                .unwrap()
                .kind_name(),
            "point_mass"
        );
        let e = EnvChoice::parse(&table("env = \"mars\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("env.env") && e.contains("mars"), "{e}");
        let q = EnvChoice::parse(&table("env = \"quadrotor3d\"\nphase = \"fast\"")).unwrap();
        let mut v = q.make_vec_env(8, 1, 1).unwrap();
        assert_eq!((v.num_envs(), v.obs_dim(), v.action_dim()), (8, 21, 4));
        let mut obs = vec![0.0; 8 * 21];
        v.reset_all(&mut obs);
        assert!(obs.iter().all(|x| x.is_finite()));
        let e = EnvChoice::parse(&table("env = \"quadrotor3d\"\nr_tol = -1.0"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("env.r_tol"), "{e}");
    }
}
