//! Reading flights for the viewer: the JSON that `flyonic fly` writes, and a plain CSV for
//! trajectories from elsewhere (docs/viewer.md, "Input").
//!
//! CSV: a header row, then one row per instant. Required columns `t, x, y, z` (time \[s\],
//! strictly increasing; position in W \[m\]). Optional: attitude as `q0, q1, q2, q3` (as in the
//! trajectory CSV of `flyonic fly`) or `qw, qx, qy, qz` (unit quaternion, scalar first, body →
//! world) or as `r_w_00 … r_w_22` (the rows of `R_W`); `speed`; body rates `omega_b_x, omega_b_y,
//! omega_b_z` (or `wx_b, wy_b, wz_b`); `progress`, `reached`, `reward`. Any other column is ignored,
//! so `flyonic fly`'s own `trajectory.csv` reads too.

use crate::env::EnvKind;
use crate::error::{Error, Result};
use crate::sim::params::{Coefficients, CrazyflieParams, VtolParams};
use crate::sim::rotation::Quaternion;
use crate::view::{round6, round_times, Course, Flight, Rotors, Vehicle};
use serde::Deserialize;
use std::path::Path;

/// Read a flight file, JSON (from `flyonic fly`) or CSV by its extension; `label` names it in
/// the legend. `coefficients` turn a Crazyflie's recorded PWM into thrust (the file does not
/// say which set it was flown with).
pub fn flight_file(path: &Path, label: &str, coefficients: Coefficients) -> Result<(Flight, Option<Course>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let parse_err = |message: String| Error::Parse {
        path: path.to_path_buf(),
        message,
    };
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("json") => {
            let (flight, course) = from_json(&text, label, coefficients).map_err(parse_err)?;
            Ok((flight, Some(course)))
        }
        Some(e) if e.eq_ignore_ascii_case("csv") => {
            let description = format!("trajectory {}", path.display());
            Ok((from_csv(&text, label, &description).map_err(parse_err)?, None))
        }
        _ => Err(Error::invalid(
            "flight file",
            path.display(),
            "must end in .json (written by `flyonic fly`) or .csv (t, x, y, z, …; docs/viewer.md)",
        )),
    }
}

/// `trajectory.json` as `flyonic fly` writes it; unknown fields are ignored and numbers that
/// were non-finite (written as null) are `None`.
#[derive(Deserialize)]
struct FlightJson {
    env: EnvKind,
    controller: String,
    seed: u64,
    r_tol: f64,
    n_targets: usize,
    waypoints: Vec<[f64; 3]>,
    path_length: f64,
    points: Vec<PointJson>,
    end: Option<String>,
    completion_time: Option<f64>,
}

#[derive(Deserialize)]
struct PointJson {
    t: f64,
    x_w: [Option<f64>; 3],
    speed: Option<f64>,
    omega_b: [Option<f64>; 3],
    r_w: [[Option<f64>; 3]; 3],
    action: Vec<Option<f64>>,
    reward: Option<f64>,
    progress: Option<f64>,
    reached: usize,
}

fn finite<const N: usize>(v: [Option<f64>; N]) -> Option<[f64; N]> {
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(v) {
        *o = round6(x.filter(|x| x.is_finite())?);
    }
    Some(out)
}

/// A flight and its course from the JSON text of `flyonic fly`. A state that became non-finite
/// (only the last one can) is left out.
pub fn from_json(
    text: &str,
    label: &str,
    coefficients: Coefficients,
) -> std::result::Result<(Flight, Course), String> {
    if text.trim().is_empty() {
        return Err("empty file: expected the JSON written by `flyonic fly`".into());
    }
    let f: FlightJson = serde_json::from_str(text)
        .map_err(|e| format!("not a flight written by `flyonic fly` (JSON): {e}"))?;
    if f.waypoints.len() != f.n_targets + 1 || f.n_targets < 2 {
        return Err(format!(
            "invalid waypoints: {} points for n_targets = {} (must be n_targets + 1, n_targets >= 2)",
            f.waypoints.len(),
            f.n_targets
        ));
    }
    let mut flight = Flight {
        label: label.to_string(),
        description: format!("{} · {} · seed {}", f.env.name(), f.controller, f.seed),
        reference: false,
        course: None,
        vehicle: Some(match f.env {
            EnvKind::Vtol2d | EnvKind::Vtol3d => Vehicle::tailsitter(VtolParams::eth_vtol().prop_distance),
            _ => Vehicle::crazyflie(CrazyflieParams::with_coefficients(coefficients).thrust.arm),
        }),
        end: f.end,
        completion_time: f.completion_time,
        t: Vec::with_capacity(f.points.len()),
        x_w: Vec::with_capacity(f.points.len()),
        r_w: Some(Vec::with_capacity(f.points.len())),
        speed: Vec::with_capacity(f.points.len()),
        omega_b: Some(Vec::with_capacity(f.points.len())),
        rotors: None,
        flaps: None,
        progress: Some(Vec::with_capacity(f.points.len())),
        reached: Some(Vec::with_capacity(f.points.len())),
        return_so_far: Some(Vec::with_capacity(f.points.len())),
    };
    let mut actions: Vec<Vec<f64>> = Vec::with_capacity(f.points.len());
    let mut sum = 0.0;
    for (k, p) in f.points.iter().enumerate() {
        let (Some(x), Some(r), Some(w)) = (
            finite(p.x_w),
            finite([
                p.r_w[0][0],
                p.r_w[0][1],
                p.r_w[0][2],
                p.r_w[1][0],
                p.r_w[1][1],
                p.r_w[1][2],
                p.r_w[2][0],
                p.r_w[2][1],
                p.r_w[2][2],
            ]),
            finite(p.omega_b),
        ) else {
            break;
        };
        if let Some(&t0) = flight.t.last() {
            if p.t <= t0 {
                return Err(format!("points[{k}].t = {} does not follow t = {t0}", p.t));
            }
        }
        sum += p.reward.unwrap_or(0.0);
        flight.t.push(p.t);
        flight.x_w.push(x);
        flight.speed.push(round6(p.speed.unwrap_or(0.0)));
        push(&mut flight.r_w, r);
        push(&mut flight.omega_b, w);
        push(&mut flight.progress, round6(p.progress.unwrap_or(0.0)));
        push(&mut flight.reached, p.reached);
        push(&mut flight.return_so_far, round6(sum));
        // The action of point k led to it; the command shown at instant k is the next one.
        if k > 0 {
            actions.push(p.action.iter().map(|a| a.unwrap_or(0.0)).collect());
        }
    }
    if flight.t.is_empty() {
        return Err("no recorded point with a finite state (`points` is empty)".into());
    }
    round_times(&mut flight.t);
    actions.truncate(flight.t.len() - 1);
    if let Some(last) = actions.last().cloned() {
        actions.push(last);
        flight.rotors = Some(match f.env {
            EnvKind::Vtol2d | EnvKind::Vtol3d => Rotors::tailsitter(&actions, &VtolParams::eth_vtol()),
            _ => Rotors::crazyflie(&actions, coefficients),
        });
        if f.env == EnvKind::Vtol3d {
            let p = VtolParams::eth_vtol();
            let flap = |a: &[f64], i: usize| a.get(i).map_or(0.0, |d| d.clamp(p.delta_min, p.delta_max));
            flight.flaps = Some(actions.iter().map(|a| [flap(a, 2), flap(a, 3)]).collect());
        }
    }
    let course = Course {
        planar: f.env == EnvKind::Vtol2d,
        r_tol: f.r_tol,
        n_targets: f.n_targets,
        waypoints: f.waypoints,
        path_length: f.path_length,
    };
    Ok((flight, course))
}

fn push<T>(v: &mut Option<Vec<T>>, x: T) {
    if let Some(v) = v {
        v.push(x);
    }
}

/// Where a CSV keeps the attitude.
#[derive(Clone, Copy)]
enum Attitude {
    /// `q0, q1, q2, q3` (as `flyonic fly` writes it) or `qw, qx, qy, qz`.
    Quaternion([usize; 4]),
    /// `r_w_00 … r_w_22`.
    Matrix([usize; 9]),
}

/// The columns of a trajectory CSV, by header position.
struct Columns {
    t: usize,
    x: [usize; 3],
    attitude: Option<Attitude>,
    speed: Option<usize>,
    omega: Option<[usize; 3]>,
    progress: Option<usize>,
    reached: Option<usize>,
    reward: Option<usize>,
}

impl Columns {
    fn from_header(header: &[&str]) -> std::result::Result<Self, String> {
        let find = |name: &str| header.iter().position(|h| *h == name);
        let all = |names: &[&str]| names.iter().map(|n| find(n)).collect::<Option<Vec<usize>>>();
        let required = |name: &str| {
            find(name).ok_or_else(|| {
                format!(
                    "no `{name}` column (the header must name t, x, y, z; got: {})",
                    header.join(",")
                )
            })
        };
        let matrix_names: Vec<String> = (0..9).map(|i| format!("r_w_{}{}", i / 3, i % 3)).collect();
        let matrix_refs: Vec<&str> = matrix_names.iter().map(String::as_str).collect();
        Ok(Columns {
            t: required("t")?,
            x: [required("x")?, required("y")?, required("z")?],
            attitude: all(&["q0", "q1", "q2", "q3"])
                .or_else(|| all(&["qw", "qx", "qy", "qz"]))
                .map(|v| Attitude::Quaternion([v[0], v[1], v[2], v[3]]))
                .or_else(|| all(&matrix_refs).map(|v| Attitude::Matrix(std::array::from_fn(|i| v[i])))),
            speed: find("speed"),
            omega: all(&["omega_b_x", "omega_b_y", "omega_b_z"])
                .or_else(|| all(&["wx_b", "wy_b", "wz_b"]))
                .map(|v| [v[0], v[1], v[2]]),
            progress: find("progress"),
            reached: find("reached"),
            reward: find("reward"),
        })
    }
}

/// A flight from a trajectory CSV (see the module docs for the columns). Speed, if not a column,
/// is the distance between consecutive positions over their time step.
pub fn from_csv(text: &str, label: &str, description: &str) -> std::result::Result<Flight, String> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err("empty file: expected a header row naming t, x, y, z".into());
    };
    let header: Vec<&str> = header.split(',').map(str::trim).collect();
    let cols = Columns::from_header(&header)?;
    let mut f = Flight {
        label: label.to_string(),
        description: description.to_string(),
        reference: false,
        course: None,
        vehicle: None,
        end: None,
        completion_time: None,
        t: Vec::new(),
        x_w: Vec::new(),
        r_w: cols.attitude.map(|_| Vec::new()),
        speed: Vec::new(),
        omega_b: cols.omega.map(|_| Vec::new()),
        rotors: None,
        flaps: None,
        progress: cols.progress.map(|_| Vec::new()),
        reached: cols.reached.map(|_| Vec::new()),
        return_so_far: cols.reward.map(|_| Vec::new()),
    };
    let mut sum = 0.0;
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let num = |i: usize| -> std::result::Result<f64, String> {
            let cell = cells.get(i).copied().unwrap_or("");
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!(
                    "line {}: column `{}` = {cell:?} is not a finite number",
                    n + 1,
                    header[i]
                )),
            }
        };
        let t = num(cols.t)?;
        if let Some(&t0) = f.t.last() {
            if t <= t0 {
                return Err(format!(
                    "line {}: t = {t} does not follow t = {t0} (t must increase)",
                    n + 1
                ));
            }
        }
        let x = [num(cols.x[0])?, num(cols.x[1])?, num(cols.x[2])?];
        if let (Some(v), Some(a)) = (&mut f.r_w, cols.attitude) {
            let r = match a {
                Attitude::Quaternion(q) => {
                    let q = Quaternion::from_array([num(q[0])?, num(q[1])?, num(q[2])?, num(q[3])?]);
                    if q.norm() < 1e-9 {
                        return Err(format!("line {}: the quaternion qw, qx, qy, qz is zero", n + 1));
                    }
                    let m = q.normalized().to_rotation_matrix();
                    std::array::from_fn(|i| m[(i / 3, i % 3)])
                }
                Attitude::Matrix(m) => {
                    let mut r = [0.0; 9];
                    for (o, &i) in r.iter_mut().zip(&m) {
                        *o = num(i)?;
                    }
                    r
                }
            };
            v.push(r.map(round6));
        }
        if let (Some(v), Some(c)) = (&mut f.omega_b, cols.omega) {
            v.push([num(c[0])?, num(c[1])?, num(c[2])?].map(round6));
        }
        if let (Some(v), Some(c)) = (&mut f.progress, cols.progress) {
            v.push(round6(num(c)?));
        }
        if let (Some(v), Some(c)) = (&mut f.reached, cols.reached) {
            let r = num(c)?;
            if r < 0.0 || r.fract() != 0.0 {
                return Err(format!(
                    "line {}: column `reached` = {r} must be a count (0, 1, 2, …)",
                    n + 1
                ));
            }
            v.push(r as usize);
        }
        if let (Some(v), Some(c)) = (&mut f.return_so_far, cols.reward) {
            sum += num(c)?;
            v.push(round6(sum));
        }
        // Without a speed column: the distance from the previous (rounded) position for now,
        // divided by the time step once the times are rounded (below).
        let speed = match (cols.speed, f.x_w.last()) {
            (Some(c), _) => round6(num(c)?),
            (None, Some(x0)) => (0..3).map(|i| (x[i] - x0[i]).powi(2)).sum::<f64>().sqrt(),
            (None, None) => 0.0,
        };
        f.t.push(t);
        f.x_w.push(x.map(round6));
        f.speed.push(speed);
    }
    if f.t.is_empty() {
        return Err("no data rows after the header".into());
    }
    let raw = cols.speed.is_none().then(|| f.t.clone());
    round_times(&mut f.t);
    if let Some(raw) = raw {
        // Distance over the step from the previous rounded instant to this one as read.
        for ((s, t), t0) in f.speed.iter_mut().zip(&raw).skip(1).zip(&f.t) {
            *s = round6(*s / (t - t0));
        }
        if f.speed.len() > 1 {
            // The first instant has no earlier position: take the speed of the first step.
            f.speed[0] = f.speed[1];
        }
    }
    Ok(f)
}
