//! A flown trajectory as stand-alone SVG (no fonts or plotting crates needed):
//!
//! * [`svg`]: the path with its waypoints and r_tol circles — top view x–y and side view x–z for
//!   the 3D environments, x–z for Vtol2d — and the speed over time, with a legend;
//! * [`attitude_svg`]: the attitude over time (roll, pitch, yaw; for Vtol2d the tilt of the
//!   thrust axis in the x–z plane), see `docs/frames.md`;
//! * [`actions_svg`]: the rotor commands (the actions) over time.
//!
//! The side view keeps the top view's scale unless the course is flat: its vertical range is at
//! least a quarter of the horizontal one (four times the flown height range, at least 1 m), and
//! the title states the vertical exaggeration when that stretches z.

use crate::env::flight::{Trajectory, TrajectoryPoint};
use crate::env::kind::EnvKind;
use crate::plot::line::{LineChart, Series, COLORS};
use crate::plot::{escape, nice_ticks, tick_labels};
use crate::Result;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const PANEL: f64 = 360.0;
const MARGIN: f64 = 48.0;
const GAP: f64 = 64.0;
const TOP: f64 = 40.0;
/// Height of the legend row under the panels.
const LEGEND: f64 = 28.0;
const PATH: &str = "#1f5fbf";
const COURSE: &str = "#999";
const REACHED: &str = "#2a8a2a";
const MISSED: &str = "#c03030";
const DUMMY: &str = "#bbb";

/// Data range → pixel box.
struct Frame {
    px: f64,
    py: f64,
    w: f64,
    h: f64,
    x: (f64, f64),
    y: (f64, f64),
}

impl Frame {
    fn sx(&self, x: f64) -> f64 {
        self.px + (x - self.x.0) / (self.x.1 - self.x.0) * self.w
    }
    fn sy(&self, y: f64) -> f64 {
        self.py + self.h - (y - self.y.0) / (self.y.1 - self.y.0) * self.h
    }
    /// Pixels per data unit along x and along y.
    fn scale(&self) -> (f64, f64) {
        (self.w / (self.x.1 - self.x.0), self.h / (self.y.1 - self.y.0))
    }
}

fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let span = (hi - lo).max(1e-9);
    (lo - pad * span, hi + pad * span)
}

fn centred(r: (f64, f64), span: f64) -> (f64, f64) {
    let c = 0.5 * (r.0 + r.1);
    (c - span / 2.0, c + span / 2.0)
}

/// Ranges of the two axes of a square panel. Top view: equal scale, both widened to the larger
/// span (at least 1 m). Side view (`flat_ok`): the same unless z spans less than a quarter of x;
/// then z gets `max(4·span_z, 1 m)` (but no more than x), which stretches it.
fn panel_ranges(a: (f64, f64), b: (f64, f64), flat_ok: bool) -> ((f64, f64), (f64, f64)) {
    let (sa, sb) = (a.1 - a.0, b.1 - b.0);
    let span = sa.max(sb).max(1.0);
    let vertical = if flat_ok && sb < span / 4.0 {
        (4.0 * sb).max(1.0).min(span)
    } else {
        span
    };
    (centred(a, span), centred(b, vertical))
}

fn axes(s: &mut String, f: &Frame, title: &str, xlabel: &str, ylabel: &str) {
    let _ = writeln!(
        s,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="white" stroke="#444"/>"##,
        f.px, f.py, f.w, f.h
    );
    let xt = nice_ticks(f.x.0, f.x.1, 5);
    for (t, label) in xt.iter().zip(tick_labels(&xt)) {
        let x = f.sx(*t);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#eee"/><text class="xtick" x="{x:.1}" y="{:.1}" font-size="10" text-anchor="middle">{label}</text>"##,
            f.py,
            f.py + f.h,
            f.py + f.h + 13.0,
        );
    }
    let yt = nice_ticks(f.y.0, f.y.1, 5);
    for (t, label) in yt.iter().zip(tick_labels(&yt)) {
        let y = f.sy(*t);
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#eee"/><text class="ytick" x="{:.1}" y="{:.1}" font-size="10" text-anchor="end">{label}</text>"##,
            f.px,
            f.px + f.w,
            f.px - 4.0,
            y + 3.5,
        );
    }
    let _ = writeln!(
        s,
        r##"<text x="{:.1}" y="{:.1}" font-size="13" text-anchor="middle" font-weight="bold">{}</text>"##,
        f.px + f.w / 2.0,
        f.py - 8.0,
        escape(title)
    );
    let _ = writeln!(
        s,
        r##"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"##,
        f.px + f.w / 2.0,
        f.py + f.h + 30.0,
        escape(xlabel)
    );
    let _ = writeln!(
        s,
        r##"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">{}</text>"##,
        f.px - 34.0,
        f.py + f.h / 2.0,
        f.px - 34.0,
        f.py + f.h / 2.0,
        escape(ylabel)
    );
}

/// Open a group clipped to the frame (closed by `</g>`), so circles near the edge stay inside.
fn clip(s: &mut String, f: &Frame) {
    let id = format!("clip{:.0}", f.px);
    let _ = writeln!(
        s,
        r##"<clipPath id="{id}"><rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}"/></clipPath><g clip-path="url(#{id})">"##,
        f.px, f.py, f.w, f.h
    );
}

fn polyline(s: &mut String, f: &Frame, pts: impl Iterator<Item = (f64, f64)>, color: &str) {
    let mut d = String::new();
    for (x, y) in pts {
        if x.is_finite() && y.is_finite() {
            let _ = write!(d, "{:.2},{:.2} ", f.sx(x), f.sy(y));
        }
    }
    let _ = writeln!(
        s,
        r##"<polyline points="{d}" fill="none" stroke="{color}" stroke-width="1.6" stroke-linejoin="round"/>"##
    );
}

/// Axis-aligned box of a label in pixels: (x0, y0, x1, y1).
type LabelBox = (f64, f64, f64, f64);

/// Where to put a label of `chars` characters (10 px font) next to a marker at `(cx, cy)`: the
/// first of 8 directions, at distances 7, 16 and 28 px, whose box overlaps none of `taken` (the
/// nearest spot if every one does). Returns the text's anchor point and records its box.
fn place_label(cx: f64, cy: f64, chars: usize, taken: &mut Vec<LabelBox>) -> (f64, f64) {
    let (w, h) = (6.0 * chars as f64, 10.0);
    let overlaps = |b: &LabelBox| {
        taken
            .iter()
            .filter(|t| b.0 < t.2 && t.0 < b.2 && b.1 < t.3 && t.1 < b.3)
            .count()
    };
    let mut best: Option<(usize, LabelBox)> = None;
    'search: for dist in [7.0, 16.0, 28.0] {
        for (dx, dy) in [
            (1.0, -1.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (-1.0, 1.0),
            (0.0, -1.4),
            (0.0, 1.4),
            (1.4, 0.0),
            (-1.4, 0.0),
        ] {
            // Box centre at dist·(dx, dy) from the marker, pushed out by half the box.
            let bx = cx + dist * dx + dx.signum() * w / 2.0;
            let by = cy + dist * dy + dy.signum() * h / 2.0;
            let b = (bx - w / 2.0, by - h / 2.0, bx + w / 2.0, by + h / 2.0);
            let n = overlaps(&b);
            if best.is_none_or(|(m, _)| n < m) {
                best = Some((n, b));
            }
            if n == 0 {
                break 'search;
            }
        }
    }
    let (_, b) = best.expect("at least one candidate");
    taken.push(b);
    // SVG text: x at the left edge, y at the baseline (≈ 2 px above the box bottom).
    (b.0, b.3 - 2.0)
}

/// A spatial panel: course, waypoints with r_tol circles and labels, flown path.
fn spatial_panel(s: &mut String, traj: &Trajectory, px: f64, axes_ij: (usize, usize), labels: (&str, &str)) {
    let (i, j) = axes_ij;
    let side = (i, j) != (0, 1);
    let r = traj.r_tol;
    let all = traj
        .waypoints
        .iter()
        .flat_map(|w| [(w[i] - r, w[j] - r), (w[i] + r, w[j] + r)])
        .chain(traj.points.iter().map(|p| (p.x_w[i], p.x_w[j])))
        .filter(|(a, b)| a.is_finite() && b.is_finite());
    let (mut xr, mut yr) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    for (a, b) in all {
        xr = (xr.0.min(a), xr.1.max(a));
        yr = (yr.0.min(b), yr.1.max(b));
    }
    let (xr, yr) = panel_ranges(padded(xr.0, xr.1, 0.08), padded(yr.0, yr.1, 0.08), side);
    let f = Frame {
        px,
        py: TOP,
        w: PANEL,
        h: PANEL,
        x: xr,
        y: yr,
    };
    let (kx, ky) = f.scale();
    let stretch = if ky > 1.05 * kx {
        format!(", {} ×{:.1}", labels.1, ky / kx)
    } else {
        String::new()
    };
    let title = format!(
        "{} – {} ({}{stretch})",
        labels.0,
        labels.1,
        if side { "side view" } else { "top view" }
    );
    axes(
        s,
        &f,
        &title,
        &format!("{} [m]", labels.0),
        &format!("{} [m]", labels.1),
    );
    clip(s, &f);
    // Course polyline (the segment to the dummy point dashed).
    let n = traj.n_targets;
    polyline(s, &f, traj.waypoints[..n].iter().map(|w| (w[i], w[j])), COURSE);
    if traj.waypoints.len() > n {
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#ccc" stroke-dasharray="4 3"/>"##,
            f.sx(traj.waypoints[n - 1][i]),
            f.sy(traj.waypoints[n - 1][j]),
            f.sx(traj.waypoints[n][i]),
            f.sy(traj.waypoints[n][j])
        );
    }
    let reached = traj.points.last().map_or(1, |p| p.reached);
    let mut taken: Vec<LabelBox> = traj
        .waypoints
        .iter()
        .map(|w| {
            (
                f.sx(w[i]) - 3.0,
                f.sy(w[j]) - 3.0,
                f.sx(w[i]) + 3.0,
                f.sy(w[j]) + 3.0,
            )
        })
        .collect();
    for (k, w) in traj.waypoints.iter().enumerate() {
        let (cx, cy) = (f.sx(w[i]), f.sy(w[j]));
        let (text, color) = match k {
            k if k >= n => ("dummy".to_string(), "#999"),
            k if k < reached => ((k + 1).to_string(), REACHED),
            k => ((k + 1).to_string(), MISSED),
        };
        if k >= n {
            let _ = writeln!(
                s,
                r##"<circle cx="{cx:.1}" cy="{cy:.1}" r="3" fill="none" stroke="{DUMMY}"/>"##
            );
        } else {
            let _ = writeln!(
                s,
                r##"<ellipse cx="{cx:.1}" cy="{cy:.1}" rx="{:.1}" ry="{:.1}" fill="{color}" fill-opacity="0.12" stroke="{color}"/><circle cx="{cx:.1}" cy="{cy:.1}" r="2.5" fill="{color}"/>"##,
                (r * kx).max(2.5),
                (r * ky).max(2.5),
            );
        }
        let (lx, ly) = place_label(cx, cy, text.chars().count(), &mut taken);
        let _ = writeln!(
            s,
            r##"<text class="waypoint" x="{lx:.1}" y="{ly:.1}" font-size="10" fill="{color}">{text}</text>"##
        );
    }
    polyline(s, &f, traj.points.iter().map(|p| (p.x_w[i], p.x_w[j])), PATH);
    s.push_str("</g>\n");
}

fn speed_panel(s: &mut String, traj: &Trajectory, px: f64) {
    let t_end = traj.points.last().map_or(1.0, |p| p.t).max(traj.dt);
    let vmax = traj
        .points
        .iter()
        .map(|p| p.speed)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(0.1);
    let f = Frame {
        px,
        py: TOP,
        w: PANEL,
        h: PANEL,
        x: (0.0, t_end),
        y: (0.0, vmax * 1.08),
    };
    axes(s, &f, "speed ‖v‖ over time", "t [s]", "speed [m/s]");
    clip(s, &f);
    polyline(s, &f, traj.points.iter().map(|p| (p.t, p.speed)), PATH);
    // Mark the steps in which a waypoint was reached.
    for w in traj.points.windows(2) {
        if w[1].reached > w[0].reached {
            let x = f.sx(w[1].t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="{REACHED}" stroke-dasharray="3 3"/>"##,
                f.py,
                f.py + f.h
            );
        }
    }
    s.push_str("</g>\n");
}

/// The legend row at height `y`: one swatch and label per drawn element.
fn legend(s: &mut String, y: f64) {
    let entries = [
        (
            format!(r##"<line x1="0" y1="0" x2="18" y2="0" stroke="{PATH}" stroke-width="2"/>"##),
            "flown path",
        ),
        (
            format!(r##"<line x1="0" y1="0" x2="18" y2="0" stroke="{COURSE}" stroke-width="2"/>"##),
            "course",
        ),
        (
            format!(
                r##"<circle cx="9" cy="0" r="5" fill="{REACHED}" fill-opacity="0.12" stroke="{REACHED}"/>"##
            ),
            "waypoint reached (r_tol)",
        ),
        (
            format!(
                r##"<circle cx="9" cy="0" r="5" fill="{MISSED}" fill-opacity="0.12" stroke="{MISSED}"/>"##
            ),
            "waypoint not reached",
        ),
        (
            format!(r##"<circle cx="9" cy="0" r="3" fill="none" stroke="{DUMMY}"/>"##),
            "dummy point",
        ),
        (
            format!(r##"<line x1="9" y1="-6" x2="9" y2="6" stroke="{REACHED}" stroke-dasharray="3 3"/>"##),
            "waypoint reached (speed plot)",
        ),
    ];
    let mut x = MARGIN;
    for (swatch, label) in entries {
        let _ = writeln!(
            s,
            r##"<g class="legend" transform="translate({x:.1} {y:.1})">{swatch}<text x="24" y="4" font-size="11" fill="#333">{}</text></g>"##,
            escape(label)
        );
        x += 24.0 + 6.0 * label.chars().count() as f64 + 18.0;
    }
}

/// Write `trajectory.csv`, `trajectory.json`, `trajectory.svg` (path and speed),
/// `attitude.svg` and `actions.svg` (rotor commands) into `dir` (created if needed; the files
/// written atomically, none if one exists as something other than a regular file); returns
/// the paths.
pub fn write_flight_files(traj: &Trajectory, dir: &Path) -> Result<Vec<PathBuf>> {
    let files = [
        ("trajectory.csv", traj.to_csv()),
        ("trajectory.json", traj.to_json()?),
        ("trajectory.svg", svg(traj)),
        ("attitude.svg", attitude_svg(traj)),
        ("actions.svg", actions_svg(traj)),
    ];
    let mut files = files.to_vec();
    if traj.env == EnvKind::Vtol3d {
        files.push(("wing.svg", wing_svg(traj)));
    }
    let paths: Vec<PathBuf> = files.iter().map(|(name, _)| dir.join(name)).collect();
    let writes: Vec<(&Path, &[u8])> = paths
        .iter()
        .zip(&files)
        .map(|(p, (_, text))| (p.as_path(), text.as_bytes()))
        .collect();
    crate::io::write_all_atomic(&writes)?;
    Ok(paths)
}

/// The flights path and speed as one SVG (module docs).
pub fn svg(traj: &Trajectory) -> String {
    let planar = traj.env == EnvKind::Vtol2d;
    let panels = if planar { 2.0 } else { 3.0 };
    let width = (MARGIN + panels * PANEL + (panels - 1.0) * GAP + 24.0).max(1100.0);
    let height = TOP + PANEL + 80.0 + LEGEND;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif">"##
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#fafafa"/>"##);
    let mut px = MARGIN;
    if !planar {
        spatial_panel(&mut s, traj, px, (0, 1), ("x", "y"));
        px += PANEL + GAP;
    }
    spatial_panel(&mut s, traj, px, (0, 2), ("x", "z"));
    px += PANEL + GAP;
    speed_panel(&mut s, traj, px);
    legend(&mut s, TOP + PANEL + 52.0);
    let end = traj.end.map_or("max steps".to_string(), |r| r.to_string());
    let caption = format!(
        "{} · {} · seed {} · {} steps · end: {} · reached {}/{} · return {:.3}{}",
        traj.env.name(),
        traj.controller,
        traj.seed,
        traj.points.len().saturating_sub(1),
        end,
        traj.points.last().map_or(1, |p| p.reached),
        traj.n_targets,
        traj.episode_return,
        traj.completion_time
            .map_or(String::new(), |t| format!(" · completion {t:.3} s"))
    );
    // A caption wider than the figure (≈ 6 px per character at 11 px) goes on two lines, split at
    // the " · " nearest to its middle.
    let lines: Vec<&str> = match caption
        .match_indices(" · ")
        .map(|(i, _)| i)
        .min_by_key(|&i| (i as i64 - caption.len() as i64 / 2).abs())
    {
        Some(i) if caption.chars().count() as f64 * 6.0 > width - MARGIN - 12.0 => {
            vec![&caption[..i], &caption[i + " · ".len()..]]
        }
        _ => vec![caption.as_str()],
    };
    for (k, line) in lines.iter().enumerate() {
        let _ = writeln!(
            s,
            r##"<text x="{MARGIN:.1}" y="{:.1}" font-size="11" fill="#333">{}</text>"##,
            height - 12.0 - 14.0 * (lines.len() - 1 - k) as f64,
            escape(line)
        );
    }
    s.push_str("</svg>\n");
    s
}

/// One series per name: `(t, value(point, k))` for the points where the value exists.
fn over_time(
    traj: &Trajectory,
    names: &[&str],
    value: impl Fn(&TrajectoryPoint, usize) -> Option<f64>,
) -> Vec<Series> {
    let points = |k| {
        traj.points
            .iter()
            .filter_map(|p| value(p, k).map(|v| (p.t, v)))
            .collect()
    };
    names
        .iter()
        .enumerate()
        .map(|(k, name)| Series::new(name, points(k)))
        .collect()
}

fn time_chart(traj: &Trajectory, title: &str, y_label: &str, series: Vec<Series>) -> String {
    let title = format!("{title} · {} · seed {}", traj.env.name(), traj.seed);
    LineChart::new(&title, "t [s]", y_label, series).to_svg()
}

/// Angles in degrees made continuous: each value moves by a multiple of 360° to within 180° of
/// the one before, so a turn through ±180° shows as a smooth line instead of a jump.
fn unwrapped_degrees(points: impl Iterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    let mut prev: Option<f64> = None;
    points
        .map(|(t, rad)| {
            let mut a = rad.to_degrees();
            if let Some(p) = prev.filter(|p| p.is_finite() && a.is_finite()) {
                a -= 360.0 * ((a - p) / 360.0).round();
            }
            prev = Some(a);
            (t, a)
        })
        .collect()
}

/// The attitude over time in degrees (unwrapped, see `unwrapped_degrees`): roll, pitch and yaw (`Trajectory::roll_pitch_yaw`) for the
/// 3D environments; for Vtol2d the tilt of the thrust axis `x_B` from world up towards +x,
/// `atan2(x_B·x_W, x_B·z_W)` (its one rotational degree of freedom; the Z-Y-X angles are at
/// their singularity there, pitch = −90° when hovering).
pub fn attitude_svg(traj: &Trajectory) -> String {
    let series = if traj.env == EnvKind::Vtol2d {
        let tilt = unwrapped_degrees(traj.points.iter().map(|p| (p.t, p.r_w[0][0].atan2(p.r_w[2][0]))));
        vec![Series::new("thrust-axis tilt", tilt)]
    } else {
        let rpy = |p: &TrajectoryPoint, k: usize| Some(Trajectory::roll_pitch_yaw(&p.r_w)[k]);
        over_time(traj, &["roll", "pitch", "yaw"], rpy)
            .into_iter()
            .map(|mut s| {
                s.points = unwrapped_degrees(s.points.into_iter());
                s
            })
            .collect()
    };
    time_chart(traj, "Attitude", "angle [°]", series)
}

/// How the wing carries a vtol3d flight, from each recorded state and the action applied from it
/// (the next point's; the model of docs/models.md with the ETH parameters):
///
/// ```text
/// α = atan2(v_B,z, v_B,x)  [°],   ν = √(v_B,x² + v_B,z²)  [m/s],   side-slip speed v_B,y  [m/s]
/// lift / weight = f_lift / (m·g),  f_lift = (kl1 sin α cos²α + kl2 sin³α)·ν² + kl3·f̄
/// ```
///
/// (the polynomial times the stall factor where the flown env's `wing` has a stall).
///
/// The title gives the share of the flight's time with lift above half the weight ("wing-borne").
pub fn wing_svg(traj: &Trajectory) -> String {
    use crate::sim::model::{aerodynamic_force_with, Airflow};
    let p = crate::sim::params::VtolParams::eth_vtol();
    let terms = traj.wing.unwrap_or_default();
    let weight = p.body.mass() * 9.81;
    let n = traj.points.len();
    let mut alpha = Vec::with_capacity(n);
    let mut airspeed = Vec::with_capacity(n);
    let mut slip = Vec::with_capacity(n);
    let mut lift = Vec::with_capacity(n);
    let mut borne = 0usize;
    for (k, pt) in traj.points.iter().enumerate() {
        let v = crate::Vec3::from(pt.v_b);
        let flow = Airflow::from_velocity(&v);
        let a = traj.points.get(k + 1).map_or(&pt.action, |q| &q.action);
        let a4 = [0, 1, 2, 3].map(|i| a.get(i).copied().unwrap_or(0.0));
        let l = -aerodynamic_force_with(&v, &a4, &flow, &p, &terms).z / weight;
        borne += usize::from(l > 0.5);
        alpha.push((pt.t, flow.angle_of_attack.to_degrees()));
        airspeed.push((pt.t, flow.airspeed));
        slip.push((pt.t, v.y));
        lift.push((pt.t, l));
    }
    let share = 100.0 * borne as f64 / n.max(1) as f64;
    let airflow = time_chart(
        traj,
        "Airflow",
        "angle of attack [°], airspeed and side-slip [m/s]",
        vec![
            Series::new("angle of attack α [°]", alpha),
            Series::new("airspeed ν [m/s]", airspeed),
            Series::new("side-slip speed v_y [m/s]", slip),
        ],
    );
    let lift = time_chart(
        traj,
        &format!("Lift / weight (wing-borne, lift > ½ weight, {share:.0} % of the flight)"),
        "lift / weight",
        vec![Series::new("lift / weight", lift)],
    );
    // The two charts one above the other in one document.
    let strip = |svg: &str| svg.replacen("<svg ", "<svg y=\"0\" ", 1);
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"640\" height=\"800\" viewBox=\"0 0 640 800\">\n{}<g transform=\"translate(0 400)\">{}</g></svg>\n",
        strip(&airflow),
        lift
    )
}

/// The actions (rotor commands) over time, one line per action (`EnvSpec::action_names`); the
/// reset state has no action and is left out.
pub fn actions_svg(traj: &Trajectory) -> String {
    let names: Vec<&str> = traj.action_names.iter().map(String::as_str).collect();
    let series = over_time(traj, &names, |p, k| p.action.get(k).copied());
    debug_assert!(series.len() <= COLORS.len());
    time_chart(traj, "Rotor commands (actions)", "action", series)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_side_views_are_stretched_and_others_keep_equal_scale() {
        // Office-like: x spans 20 m, z 0.5 m ⇒ z range 4·0.5 = 2 m (×10), x unchanged.
        let (x, z) = panel_ranges((-10.0, 10.0), (0.0, 0.5), true);
        assert_eq!((x, z), ((-10.0, 10.0), (-0.75, 1.25)));
        // Exactly flat: the 1 m minimum.
        assert_eq!(panel_ranges((0.0, 8.0), (2.0, 2.0), true).1, (1.5, 2.5));
        // A z span of half the x span: equal scale, z widened to 20 m.
        assert_eq!(panel_ranges((-10.0, 10.0), (0.0, 10.0), true).1, (-5.0, 15.0));
        // Top view: always equal scale.
        assert_eq!(panel_ranges((-10.0, 10.0), (0.0, 0.5), false).1, (-9.75, 10.25));
    }

    #[test]
    fn angles_are_unwrapped() {
        let d = |a: f64| a.to_radians();
        let pts = [
            (0.0, d(170.0)),
            (1.0, d(-175.0)),
            (2.0, d(-160.0)),
            (3.0, d(10.0)),
        ];
        let u: Vec<f64> = unwrapped_degrees(pts.into_iter()).iter().map(|p| p.1).collect();
        // −175° is 185° after 170°, −160° is 200°; 10° is 370° (nearest to 200°: 370 − 200 = 170).
        for (a, b) in u.iter().zip([170.0, 185.0, 200.0, 370.0]) {
            assert!((a - b).abs() < 1e-9, "{u:?}");
        }
    }

    #[test]
    fn labels_avoid_each_other() {
        let mut taken = vec![];
        let boxes: Vec<(f64, f64)> = (0..6).map(|_| place_label(100.0, 100.0, 2, &mut taken)).collect();
        for (a, b) in taken
            .iter()
            .enumerate()
            .flat_map(|(k, a)| taken[k + 1..].iter().map(move |b| (a, b)))
        {
            assert!(
                !(a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3),
                "{a:?} overlaps {b:?}"
            );
        }
        assert_eq!(boxes.len(), 6);
    }
}
