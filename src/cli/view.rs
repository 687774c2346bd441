//! `flyonic view`: one self-contained HTML page that shows flights in 3D (docs/viewer.md).

use flyonic::sim::params::Coefficients;
use flyonic::view::{load, Scene};
use flyonic::Error;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `flyonic view`.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  flyonic view results/office_fast_min_time_stage6/fly_final/trajectory.json
  flyonic view runs/a/trajectory.json runs/b/trajectory.json --label policy-a --label policy-b --out ab.html
  flyonic view runs/office/trajectory.json --reference lap.csv      (a time-optimal lap, dashed)

Writes one HTML file that works offline (no network, no server): the course, each flight's path
coloured by speed, the vehicle at its attitude, play/pause, a time slider shared by all flights,
step keys, an orbit/zoom/pan/follow camera and the telemetry of the selected flight. Open it in a
browser. Input: trajectory.json from `flyonic fly`, or a CSV with columns t, x, y, z and optional
attitude (qw, qx, qy, qz or r_w_00 … r_w_22); other columns are ignored.")]
pub struct ViewArgs {
    /// Flight files: `trajectory.json` from `flyonic fly`, or a trajectory CSV.
    #[arg(required = true, value_name = "FLIGHT")]
    flights: Vec<PathBuf>,
    /// Output page [default: the first flight's path with extension .html].
    #[arg(long, value_name = "FILE.html")]
    out: Option<PathBuf>,
    /// A reference trajectory CSV (t, x, y, z, optional attitude), drawn dashed; repeatable.
    #[arg(long, value_name = "CSV")]
    reference: Vec<PathBuf>,
    /// Legend name of each FLIGHT, in order [default: the file name, or its folder's name for
    /// trajectory.json / trajectory.csv]; repeatable.
    #[arg(long = "label", value_name = "NAME")]
    labels: Vec<String>,
    /// Crazyflie coefficient set that turns the recorded PWM into rotor thrust.
    #[arg(long, value_enum, default_value_t = Coefficients::Corrected)]
    coefficients: Coefficients,
}

/// Run `flyonic view`.
pub fn run(args: ViewArgs) -> flyonic::Result<ExitCode> {
    if args.labels.len() > args.flights.len() {
        return Err(Error::invalid(
            "--label",
            args.labels.len(),
            format!("at most one per FLIGHT ({} given)", args.flights.len()),
        ));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.flights[0].with_extension("html"));
    let labels: Vec<Option<&str>> = (0..args.flights.len())
        .map(|i| args.labels.get(i).map(String::as_str))
        .collect();
    let written = write_page(&args.flights, &labels, &args.reference, args.coefficients, &out)?;
    println!("wrote {}", written.display());
    Ok(ExitCode::SUCCESS)
}

/// The page for one `trajectory.json` of `flyonic fly`, written beside it as `trajectory.html`.
pub fn page_for_flight(json: &Path, coefficients: Coefficients) -> flyonic::Result<PathBuf> {
    write_page(
        &[json.to_path_buf()],
        &[None],
        &[],
        coefficients,
        &json.with_extension("html"),
    )
}

/// Read every flight (nothing is written if one fails), build the scene and write the page.
fn write_page(
    flights: &[PathBuf],
    labels: &[Option<&str>],
    references: &[PathBuf],
    coefficients: Coefficients,
    out: &Path,
) -> flyonic::Result<PathBuf> {
    let mut scene = Scene::default();
    let mut used: Vec<String> = Vec::new();
    let files = flights
        .iter()
        .zip(labels)
        .map(|(p, l)| (p, false, *l))
        .chain(references.iter().map(|p| (p, true, None)));
    for (path, reference, label) in files {
        let label = unique(
            label.map_or_else(|| default_label(path), str::to_string),
            &mut used,
        );
        let (mut flight, course) = load::flight_file(path, &label, coefficients)?;
        flight.reference = reference;
        scene.add(flight, course);
    }
    let title = format!("flyonic · {}", used.join(" · "));
    let html = scene.to_html(&title)?;
    flyonic::io::write_atomic(out, html.as_bytes())?;
    Ok(out.to_path_buf())
}

/// `runs/a/trajectory.json` → `a`; `lap.csv` → `lap`.
fn default_label(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    match path.parent().and_then(Path::file_name) {
        Some(dir) if stem == "trajectory" => dir.to_string_lossy().into_owned(),
        _ => stem,
    }
}

/// `label`, or `label (2)`, `label (3)`, … if already used; records it.
fn unique(label: String, used: &mut Vec<String>) -> String {
    let mut name = label.clone();
    let mut n = 1;
    while used.contains(&name) {
        n += 1;
        name = format!("{label} ({n})");
    }
    used.push(name.clone());
    name
}
