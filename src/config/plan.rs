//! The run plan: a training config resolved once into the phases it runs. Each phase has its
//! effective config (the run's with the phase's overrides: [`TrainConfig::phase_config`]), its
//! training and evaluation environments as typed values, and its advance rule. A run without a
//! curriculum is one phase of the config as it is. The TOML tables of the file are merged here
//! and nowhere later: the run loop, a resume and a phase change read the plan.

use crate::config::curriculum::Advance;
use crate::config::TrainConfig;
use crate::env::choice::EnvChoice;
use crate::Result;

/// One phase of a [`RunPlan`].
#[derive(Clone, Debug)]
pub struct PhasePlan {
    /// The phase's name (none without a curriculum).
    pub name: Option<String>,
    /// The phase's effective config (what its checkpoints embed).
    pub config: TrainConfig,
    /// The environment it trains on.
    pub env: EnvChoice,
    /// The environment of its periodic evaluation (`eval.env` over the phase's env).
    pub eval_env: EnvChoice,
    /// When it ends ([`Advance::Never`] for the only phase of a run without a curriculum).
    pub advance: Advance,
    /// It starts like a new run (fresh episodes and streams of its seed).
    pub restart: bool,
}

/// A training config resolved into its phases (module docs).
#[derive(Clone, Debug)]
pub struct RunPlan {
    /// The phases in order; at least one.
    pub phases: Vec<PhasePlan>,
}

impl RunPlan {
    /// Resolve `cfg` (already validated: [`TrainConfig::validate`] checks every phase's tables and
    /// names the field of an error).
    pub fn resolve(cfg: &TrainConfig) -> Result<Self> {
        let phases = if cfg.phases().is_empty() {
            vec![PhasePlan {
                name: None,
                env: EnvChoice::parse(&cfg.env)?,
                eval_env: cfg.eval_env()?,
                config: cfg.clone(),
                advance: Advance::Never,
                restart: false,
            }]
        } else {
            cfg.phases()
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    let config = cfg.phase_config(k);
                    Ok(PhasePlan {
                        name: Some(p.name.clone()),
                        env: EnvChoice::parse(&config.env)?,
                        eval_env: config.eval_env()?,
                        advance: p.advance(),
                        restart: p.restart,
                        config,
                    })
                })
                .collect::<Result<_>>()?
        };
        Ok(RunPlan { phases })
    }

    /// Phase `k` (0 for a run without a curriculum).
    pub fn phase(&self, k: usize) -> &PhasePlan {
        &self.phases[k]
    }

    /// The last phase: its env has the observation layout the run's policy reads.
    pub fn last(&self) -> &PhasePlan {
        self.phases.last().expect("a plan has at least one phase")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn a_curriculum_resolves_into_its_phases_and_a_plain_run_into_one() {
        let plain =
            TrainConfig::from_toml_str("[env]\nenv = \"quadrotor3d\"\n", Path::new("p.toml")).unwrap();
        let plan = RunPlan::resolve(&plain).unwrap();
        assert_eq!(plan.phases.len(), 1);
        assert_eq!(plan.phase(0).env, EnvChoice::parse(&plain.env).unwrap());
        assert_eq!(plan.phase(0).advance, Advance::Never);
        let text = "[env]\nenv = \"quadrotor3d\"\n[eval]\nenv = { r_tol = 0.3 }\n\
                    [[curriculum.phase]]\nname = \"a\"\nsteps = 10\n\
                    [[curriculum.phase]]\nname = \"b\"\nenv = { phase = \"fast\" }\nrestart = true\nseed = 4\n";
        let cfg = TrainConfig::from_toml_str(text, Path::new("c.toml")).unwrap();
        let plan = RunPlan::resolve(&cfg).unwrap();
        let names: Vec<_> = plan.phases.iter().map(|p| p.name.as_deref().unwrap()).collect();
        assert_eq!(names, ["a", "b"]);
        assert_eq!(plan.phase(0).advance, Advance::Steps(10));
        let (EnvChoice::Flight(a), EnvChoice::Flight(b), EnvChoice::Flight(eb)) =
            (&plan.phase(0).env, &plan.phase(1).env, &plan.phase(1).eval_env)
        else {
            panic!("flight envs");
        };
        assert_eq!(
            (a.phase, b.phase),
            (crate::env::Phase::Slow, crate::env::Phase::Fast)
        );
        assert_eq!((eb.phase, eb.r_tol), (crate::env::Phase::Fast, 0.3));
        assert!(plan.phase(1).restart && plan.phase(1).config.seed == 4);
        assert_eq!(plan.last().name.as_deref(), Some("b"));
    }
}
