//! The parts of `flyonic eval` that belong to the optional dynamics (docs/environments.md): the
//! per-episode record of the drawn parameters in `--json`, and the `--robustness` report
//! ([`flyonic::eval::robustness`]).

use flyonic::env::EpisodeSummary;
use flyonic::eval::robustness::{self, SweepOptions, SweepSpec};
use std::path::Path;

fn num(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// One entry per episode (success, completion time, return, end reason and the drawn scales),
/// when the env randomises parameters; `None` otherwise (the output is then unchanged).
pub fn per_episode_json(eps: &[EpisodeSummary]) -> Option<serde_json::Value> {
    if eps.iter().all(|e| e.drawn.is_none()) {
        return None;
    }
    Some(
        eps.iter()
            .map(|e| {
                serde_json::json!({
                    "success": e.success,
                    "t_end": num(e.t_end),
                    "path_length": num(e.path_length),
                    "episode_return": num(e.episode_return),
                    "end_reason": e.end_reason.map(|r| r.name()),
                    "drawn": e.drawn,
                })
            })
            .collect(),
    )
}

/// `flyonic eval POLICY --robustness SPEC [--robustness-out PREFIX]`: sweep, print the CSV and
/// write `PREFIX.csv` and `PREFIX.svg` when asked.
pub fn run_robustness(
    policy: &mut flyonic::policy::Policy,
    table: &toml::Table,
    spec: &str,
    opt: &SweepOptions,
    out: Option<&Path>,
) -> flyonic::Result<()> {
    let spec = SweepSpec::parse(spec)?;
    let rows = robustness::sweep(policy, table, &spec, opt)?;
    let csv = robustness::to_csv(spec.parameter, &rows);
    print!("{csv}");
    if let Some(prefix) = out {
        let with = |ext: &str| {
            let mut p = prefix.as_os_str().to_owned();
            p.push(ext);
            std::path::PathBuf::from(p)
        };
        let (c, s) = (with(".csv"), with(".svg"));
        let svg = flyonic::plot::robustness::sweep_svg(spec.parameter, &rows);
        flyonic::io::write_all_atomic(&[(&c, csv.as_bytes()), (&s, svg.as_bytes())])?;
        eprintln!("wrote {} and {}", c.display(), s.display());
    }
    Ok(())
}
