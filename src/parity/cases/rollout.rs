//! `env_rollout` cases (docs/cases.md): parse, evaluate with [`crate::env`], and draw random
//! input-only ones.
//!
//! `params`: `env` (required: `"quadrotor3d"`, `"vtol2d"` or `"office"`), `phase` (`"slow"`),
//! `gravity` ([0, 0, −9.81]), `coefficients` (`"corrected"`; the Crazyflie set, ignored by
//! `vtol2d` as on the Julia side), `off_path_limit` (5.0), `r_tol` (0.5 for the quadrotors, 1.0
//! for `vtol2d`), `next_next_after_last` (`"keep"` or `"zero"`).
//! `input`: `waypoints` \[N+1\]\[3\] (required except for `office`, which flies its fixed track and
//! ignores them; N ≥ 2), `actions` \[T\]\[na\] (na = 4, or 2 for `vtol2d`; raw policy outputs).
//! The quadrotor and 2D rollouts start at rest at the origin, the office one at its first point;
//! N (and with it the time limit 3·N s) comes from the waypoint list.

use crate::env::config::{EnvConfig, NextNextAfterLast, Phase};
use crate::env::flight::replay_actions;
use crate::env::kind::EnvKind;
use crate::env::{make_env, RandomController};
use crate::error::Result;
use crate::parity::cases::eval::{Output, Outputs};
use crate::parity::cases::input::Fields;
use crate::sim::params::Coefficients;
use crate::sim::path::WaypointGenerator;
use crate::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Map, Value};

/// A parsed `env_rollout` case.
#[derive(Debug, Clone, PartialEq)]
pub struct RolloutCase {
    /// The environment configuration the params select.
    pub config: EnvConfig,
    /// `input.waypoints` (None for `office`).
    pub waypoints: Option<Vec<Vec3>>,
    /// `input.actions`.
    pub actions: Vec<Vec<f64>>,
}

/// The `params` keys of `env_rollout`.
pub const PARAM_KEYS: [&str; 7] = [
    "env",
    "phase",
    "gravity",
    "coefficients",
    "off_path_limit",
    "r_tol",
    "next_next_after_last",
];

/// Extract an `env_rollout` case from its `params` and `input`.
pub fn parse(params: &Fields<'_>, input: &Fields<'_>) -> Result<RolloutCase> {
    params.check_keys(&PARAM_KEYS)?;
    input.check_keys(&["waypoints", "actions"])?;
    let kinds = [
        ("quadrotor3d", EnvKind::Quadrotor3d),
        ("vtol2d", EnvKind::Vtol2d),
        ("office", EnvKind::Office),
    ];
    if params.get("env").is_none() {
        return Err(params.error(
            "env",
            "missing",
            "required: \"quadrotor3d\", \"vtol2d\" or \"office\"",
        ));
    }
    let kind = params.choice("env", &kinds, EnvKind::Quadrotor3d)?;
    let mut cfg = EnvConfig::default_for(kind);
    cfg.phase = params.choice(
        "phase",
        &[("slow", Phase::Slow), ("fast", Phase::Fast)],
        Phase::Slow,
    )?;
    cfg.gravity = params.vec3_or("gravity", cfg.gravity_w())?.into();
    let coefficients = params.choice(
        "coefficients",
        &[
            ("corrected", Coefficients::Corrected),
            ("uncorrected", Coefficients::Uncorrected),
        ],
        Coefficients::Corrected,
    )?;
    if kind.is_quadrotor() {
        cfg.coefficients = coefficients;
    }
    cfg.off_path_limit = params.real_or("off_path_limit", cfg.off_path_limit)?;
    cfg.r_tol = params.real_or("r_tol", cfg.r_tol)?;
    cfg.next_next_after_last = params.choice(
        "next_next_after_last",
        &[
            ("keep", NextNextAfterLast::Keep),
            ("zero", NextNextAfterLast::Zero),
        ],
        NextNextAfterLast::Keep,
    )?;
    cfg.validate().map_err(|e| prefix(e, &params.field("")))?;

    let waypoints = if kind == EnvKind::Office {
        None
    } else {
        let w = input.points3("waypoints")?;
        if w.len() < 3 {
            return Err(input.error(
                "waypoints",
                format!("{} point(s)", w.len()),
                "needs N + 1 >= 3 points: N >= 2 targets (the start point included) and the dummy last point",
            ));
        }
        crate::sim::path::check_waypoints(&input.field("waypoints"), &w)?;
        Some(w)
    };
    let na = if kind == EnvKind::Vtol2d { 2 } else { 4 };
    let actions = match input.get("actions") {
        Some(Value::Array(a)) if a.is_empty() => Vec::new(),
        _ => input.rows("actions", Some(na))?,
    };
    Ok(RolloutCase {
        config: cfg,
        waypoints,
        actions,
    })
}

fn prefix(e: crate::Error, field_prefix: &str) -> crate::Error {
    match e {
        crate::Error::Invalid {
            field,
            value,
            allowed,
        } => crate::Error::Invalid {
            field: format!("{field_prefix}{field}"),
            value,
            allowed,
        },
        other => other,
    }
}

/// Run the rollout: reset, then one step per action row until the first `done`; outputs
/// `observations` (after reset and after each step), `rewards`, `dones`, `t_end`, `reached`.
pub fn evaluate(c: &RolloutCase) -> Result<Outputs> {
    let mut env = make_env(&c.config)?;
    let mut rng = ChaCha8Rng::seed_from_u64(0); // unused: the course is given or fixed
    let rec = replay_actions(env.as_mut(), c.waypoints.as_deref(), &mut rng, &c.actions)?;
    let mut o = Outputs::new();
    o.push("observations", Output::Matrix(rec.observations));
    o.push("rewards", Output::Vector(rec.rewards));
    o.push("dones", Output::Bools(rec.dones));
    o.push("t_end", Output::Real(rec.t_end));
    o.push("reached", Output::Bools(rec.reached));
    Ok(o)
}

/// A random input-only `env_rollout` case: `(params, input)`.
///
/// Draws, in this order: the env (quadrotor3d 50 %, vtol2d 30 %, office 20 %), the phase, optional
/// `r_tol` (U(0.3, 2)), `off_path_limit` (1.0 or U(1, 6)) and `next_next_after_last`, gravity
/// (absent / off / on, unless `gravity` fixes it), coefficients (unless fixed), N ∈ 2..=4 and the
/// course from the env's generator (3D `generate_trajectory`, 2D `generate_trajectory_2D`), T ∈
/// 1..=150 and one action style: near hover with noise, a climb, or uniform over a range wider
/// than the effective one (so the clamps are hit).
pub fn random_case(
    rng: &mut ChaCha8Rng,
    gravity: Option<[f64; 3]>,
    coefficients: Option<Coefficients>,
) -> (Option<Map<String, Value>>, Map<String, Value>) {
    let mut params = Map::new();
    let u: f64 = rng.random();
    let kind = if u < 0.5 {
        EnvKind::Quadrotor3d
    } else if u < 0.8 {
        EnvKind::Vtol2d
    } else {
        EnvKind::Office
    };
    params.insert("env".into(), json!(kind.name()));
    if rng.random_bool(0.5) {
        params.insert(
            "phase".into(),
            json!(if rng.random_bool(0.5) { "fast" } else { "slow" }),
        );
    }
    if rng.random_bool(0.3) {
        params.insert("r_tol".into(), json!(rng.random_range(0.3..2.0)));
    }
    if rng.random_bool(0.3) {
        let limit = if rng.random_bool(0.5) {
            1.0
        } else {
            rng.random_range(1.0..6.0)
        };
        params.insert("off_path_limit".into(), json!(limit));
    }
    if rng.random_bool(0.3) {
        params.insert(
            "next_next_after_last".into(),
            json!(if rng.random_bool(0.5) { "zero" } else { "keep" }),
        );
    }
    let g_draw = rng.random_range(0..3u32);
    let g = match gravity {
        Some(g) => Some(g),
        None => match g_draw {
            0 => None,
            1 => Some([0.0, 0.0, 0.0]),
            _ => Some([0.0, 0.0, -9.81]),
        },
    };
    if let Some(g) = g {
        params.insert("gravity".into(), json!(g));
    }
    let c_draw = rng.random_range(0..3u32);
    if kind.is_quadrotor() {
        let c = match coefficients {
            Some(Coefficients::Corrected) => Some("corrected"),
            Some(Coefficients::Uncorrected) => Some("uncorrected"),
            None => [None, Some("corrected"), Some("uncorrected")][c_draw as usize],
        };
        if let Some(c) = c {
            params.insert("coefficients".into(), json!(c));
        }
    }

    let mut input = Map::new();
    let n = rng.random_range(2..=4usize);
    let generator = if kind == EnvKind::Vtol2d {
        WaypointGenerator::planar()
    } else {
        WaypointGenerator::spatial()
    };
    let course = generator.generate(n + 1, rng);
    if kind != EnvKind::Office {
        let pts: Vec<[f64; 3]> = course.iter().map(|p| [p.x, p.y, p.z]).collect();
        input.insert("waypoints".into(), json!(pts));
    }

    let t = rng.random_range(1..=150usize);
    let cfg = {
        let mut c = EnvConfig::default_for(kind);
        if let Some(g) = g {
            c.gravity = g;
        }
        if let Some(Value::String(s)) = params.get("coefficients") {
            if s == "uncorrected" {
                c.coefficients = Coefficients::Uncorrected;
            }
        }
        c
    };
    let g_norm = crate::env::controller::gravity_magnitude(&cfg);
    let hover = if kind.is_quadrotor() {
        crate::env::Quadrotor {
            params: crate::sim::params::CrazyflieParams::with_coefficients(cfg.coefficients),
        }
        .hover_action(g_norm)
    } else {
        crate::env::PlanarTailsitter {
            params: crate::sim::params::VtolParams::eth_vtol(),
        }
        .hover_thrust(g_norm)
    };
    let na = if kind == EnvKind::Vtol2d { 2 } else { 4 };
    let style = rng.random_range(0..3u32);
    let mut actions = Vec::with_capacity(t);
    let (lo, hi) = if kind == EnvKind::Vtol2d {
        (-0.2, 1.5)
    } else {
        (-0.2, 3.2)
    };
    let mut uniform = RandomController::new(
        crate::env::BoxSpace {
            low: vec![lo; na],
            high: vec![hi; na],
        },
        rng.random(),
    );
    let climb = 1.0 + rng.random_range(0.02..0.15);
    for _ in 0..t {
        let mut a = vec![0.0; na];
        match style {
            0 => {
                for ai in &mut a {
                    *ai = hover * (1.0 + rng.random_range(-0.02..0.02));
                }
            }
            1 => {
                for ai in &mut a {
                    *ai = hover * climb * (1.0 + rng.random_range(-0.005..0.005));
                }
            }
            _ => crate::env::Controller::act(&mut uniform, &[], &mut a),
        }
        actions.push(a);
    }
    input.insert("actions".into(), json!(actions));
    (Some(params), input)
}
