//! The panels of the paper's Fig. 3 from the faithful runs in `results/paper/`: success rate and
//! average velocity over vector steps, 2D (a, b) and 3D (c, d), slow and fast phase, with the
//! paper's reported values marked (its thresholds as horizontal lines, the step counts it
//! names as short vertical ticks on them). No digitised curve: only what the paper states.
//!
//! ```sh
//! cargo run --release --example paper_figures                          # writes runs/paper_figures/fig3_{a,b,c,d}.svg
//! cargo run --release --example paper_figures -- --out results/paper    # rewrites the shipped panels
//! ```
//! A phase without an `eval.csv` yet is left out of its panel (the panel says so).

use flyonic::plot::line::{LineChart, Series};
use flyonic::train::metrics::read_columns;
use std::path::Path;

/// A value the paper reports for one panel: a threshold from some step on.
struct Mark {
    label: &'static str,
    value: f64,
    /// The step the paper names with it (a tick on the line), if any.
    at_step: Option<f64>,
}

struct Panel {
    file: &'static str,
    title: &'static str,
    column: &'static str,
    y_label: &'static str,
    phases: &'static [&'static str],
    marks: &'static [Mark],
}

const PANELS: [Panel; 4] = [
    Panel {
        file: "fig3_a",
        title: "(a) 2D tailsitter: success rate (faithful recipe)",
        column: "success_rate",
        y_label: "success rate",
        phases: &["vtol2d_slow", "vtol2d_fast"],
        marks: &[Mark {
            label: "paper: > 90 % (slow)",
            value: 0.9,
            at_step: Some(500_000.0),
        }],
    },
    Panel {
        file: "fig3_b",
        title: "(b) 2D tailsitter: average velocity (faithful recipe)",
        column: "avg_velocity",
        y_label: "m/s",
        phases: &["vtol2d_slow", "vtol2d_fast"],
        marks: &[
            Mark {
                label: "paper: ≈ 3 m/s (slow)",
                value: 3.0,
                at_step: Some(500_000.0),
            },
            Mark {
                label: "paper: up to 6 m/s (fast)",
                value: 6.0,
                at_step: Some(1_500_000.0),
            },
        ],
    },
    Panel {
        file: "fig3_c",
        title: "(c) 3D quadrotor: success rate (faithful recipe)",
        column: "success_rate",
        y_label: "success rate",
        phases: &["quadrotor3d_slow", "quadrotor3d_slow_relu", "quadrotor3d_fast"],
        marks: &[
            Mark {
                label: "paper: 96–100 % (slow)",
                value: 0.96,
                at_step: Some(15_000_000.0),
            },
            Mark {
                label: "paper: > 96 % (fast)",
                value: 0.96,
                at_step: Some(40_000_000.0),
            },
        ],
    },
    Panel {
        file: "fig3_d",
        title: "(d) 3D quadrotor: average velocity (faithful recipe)",
        column: "avg_velocity",
        y_label: "m/s",
        phases: &["quadrotor3d_slow", "quadrotor3d_slow_relu", "quadrotor3d_fast"],
        marks: &[Mark {
            label: "paper: ≈ 4 m/s (fast)",
            value: 4.0,
            at_step: Some(40_000_000.0),
        }],
    },
];

/// `500000` → `500 k`, `15000000` → `15 M`.
fn steps_label(s: f64) -> String {
    if s >= 1e6 {
        format!("{} M", s / 1e6)
    } else {
        format!("{} k", s / 1e3)
    }
}

fn main() -> flyonic::Result<()> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper");
    // Where the panels go: `--out DIR`, else runs/paper_figures (results/paper/ holds the shipped
    // ones: `--out results/paper` rewrites them).
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out_dir = match args.as_slice() {
        [] => Path::new("runs/paper_figures").to_path_buf(),
        [flag, d] if flag == "--out" => Path::new(d).to_path_buf(),
        _ => {
            return Err(flyonic::Error::invalid(
                "arguments",
                args.join(" "),
                "none, or --out DIR",
            ))
        }
    };
    std::fs::create_dir_all(&out_dir).map_err(|e| flyonic::Error::io(&out_dir, e))?;
    for p in &PANELS {
        let mut series = Vec::new();
        let mut x_max: f64 = 0.0;
        for phase in p.phases {
            let csv = dir.join(phase).join("eval.csv");
            if !csv.exists() {
                continue;
            }
            let cols = read_columns(&csv, &["step", p.column])?;
            let points: Vec<(f64, f64)> = cols[0].iter().copied().zip(cols[1].iter().copied()).collect();
            x_max = cols[0].iter().copied().fold(x_max, f64::max);
            series.push(Series::new(
                &format!("this port: {}", phase.replace('_', " ")),
                points,
            ));
        }
        for m in p.marks {
            let end = x_max.max(m.at_step.unwrap_or(0.0));
            series.push(Series::new(m.label, vec![(0.0, m.value), (end, m.value)]));
            if let Some(s) = m.at_step {
                let h = 0.04 * m.value.abs().max(1.0);
                series.push(Series::new(
                    &format!("paper: at {}", steps_label(s)),
                    vec![(s, m.value - h), (s, m.value + h)],
                ));
            }
        }
        let mut chart = LineChart::new(p.title, "vector steps (each phase from 0)", p.y_label, series);
        if p.column == "success_rate" {
            chart.y_range = Some((-0.02, 1.02));
        }
        chart.empty_note = "no successful flight yet".into();
        let out = out_dir.join(format!("{}.svg", p.file));
        std::fs::write(&out, chart.to_svg()).map_err(|e| flyonic::Error::io(&out, e))?;
        println!("wrote {}", out.display());
    }
    Ok(())
}
