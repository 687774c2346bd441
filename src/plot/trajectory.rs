//! A flown trajectory as a stand-alone SVG (no fonts or plotting crates needed): the path with
//! its waypoints and r_tol circles — top view x–y and side view x–z for the 3D environments, x–z
//! for Vtol2d — and the speed over time.

use crate::env::config::EnvKind;
use crate::env::rollout::Trajectory;
use std::fmt::Write as _;

const PANEL: f64 = 360.0;
const MARGIN: f64 = 48.0;
const GAP: f64 = 64.0;
const TOP: f64 = 40.0;

/// Data range → pixel box, with "nice" ticks.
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
    /// Pixels per data unit along x (equal aspect frames use it for circles).
    fn scale(&self) -> f64 {
        self.w / (self.x.1 - self.x.0)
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

/// Ranges of two coordinates with equal scale, both widened to the larger span.
fn equal_aspect(a: (f64, f64), b: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let span = (a.1 - a.0).max(b.1 - b.0).max(1.0);
    let ca = 0.5 * (a.0 + a.1);
    let cb = 0.5 * (b.0 + b.1);
    (
        (ca - span / 2.0, ca + span / 2.0),
        (cb - span / 2.0, cb + span / 2.0),
    )
}

fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return vec![];
    }
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = vec![];
    while t <= hi + 1e-9 * span && out.len() < 20 {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn axes(s: &mut String, f: &Frame, title: &str, xlabel: &str, ylabel: &str) {
    let _ = writeln!(
        s,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="white" stroke="#444"/>"##,
        f.px, f.py, f.w, f.h
    );
    for t in ticks(f.x.0, f.x.1) {
        let x = f.sx(t);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#eee"/><text x="{x:.1}" y="{:.1}" font-size="10" text-anchor="middle">{}</text>"##,
            f.py,
            f.py + f.h,
            f.py + f.h + 13.0,
            fmt_tick(t)
        );
    }
    for t in ticks(f.y.0, f.y.1) {
        let y = f.sy(t);
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#eee"/><text x="{:.1}" y="{:.1}" font-size="10" text-anchor="end">{}</text>"##,
            f.px,
            f.px + f.w,
            f.px - 4.0,
            y + 3.5,
            fmt_tick(t)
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

fn fmt_tick(t: f64) -> String {
    let s = format!("{t:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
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

/// A spatial panel: course (dashed), waypoints with r_tol circles, flown path.
fn spatial_panel(s: &mut String, traj: &Trajectory, px: f64, axes_ij: (usize, usize), labels: (&str, &str)) {
    let (i, j) = axes_ij;
    // The waypoints with their r_tol circles, and the flown path.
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
    let (xr, yr) = equal_aspect(padded(xr.0, xr.1, 0.08), padded(yr.0, yr.1, 0.08));
    let f = Frame {
        px,
        py: TOP,
        w: PANEL,
        h: PANEL,
        x: xr,
        y: yr,
    };
    let title = format!(
        "{} – {} ({})",
        labels.0,
        labels.1,
        if (i, j) == (0, 1) { "top view" } else { "side view" }
    );
    axes(
        s,
        &f,
        &title,
        &format!("{} [m]", labels.0),
        &format!("{} [m]", labels.1),
    );
    clip(s, &f);
    // Course polyline (dummy segment fainter).
    let n = traj.n_targets;
    polyline(s, &f, traj.waypoints[..n].iter().map(|w| (w[i], w[j])), "#999");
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
    for (k, w) in traj.waypoints.iter().enumerate() {
        let (cx, cy) = (f.sx(w[i]), f.sy(w[j]));
        if k >= n {
            let _ = writeln!(
                s,
                r##"<circle cx="{cx:.1}" cy="{cy:.1}" r="3" fill="none" stroke="#bbb"/><text x="{:.1}" y="{:.1}" font-size="9" fill="#999">dummy</text>"##,
                cx + 5.0,
                cy - 5.0
            );
            continue;
        }
        let color = if k < reached { "#2a8a2a" } else { "#c03030" };
        let _ = writeln!(
            s,
            r##"<circle cx="{cx:.1}" cy="{cy:.1}" r="{:.1}" fill="{color}" fill-opacity="0.12" stroke="{color}"/><circle cx="{cx:.1}" cy="{cy:.1}" r="2.5" fill="{color}"/><text x="{:.1}" y="{:.1}" font-size="10" fill="{color}">{}</text>"##,
            (traj.r_tol * f.scale()).max(2.5),
            cx + 5.0,
            cy - 5.0,
            k + 1
        );
    }
    polyline(s, &f, traj.points.iter().map(|p| (p.x_w[i], p.x_w[j])), "#1f5fbf");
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
    polyline(s, &f, traj.points.iter().map(|p| (p.t, p.speed)), "#1f5fbf");
    // Mark the steps in which a waypoint was reached.
    for w in traj.points.windows(2) {
        if w[1].reached > w[0].reached {
            let x = f.sx(w[1].t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#2a8a2a" stroke-dasharray="3 3"/>"##,
                f.py,
                f.py + f.h
            );
        }
    }
    s.push_str("</g>\n");
}

/// The SVG document for `traj`.
pub fn svg(traj: &Trajectory) -> String {
    let planar = traj.env == EnvKind::Vtol2d;
    let panels = if planar { 2.0 } else { 3.0 };
    let width = MARGIN + panels * PANEL + (panels - 1.0) * GAP + 24.0;
    let height = TOP + PANEL + 80.0;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let t = ticks(-0.3, 4.2);
        assert_eq!(t, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        assert!(ticks(1.0, 1.0).is_empty());
        assert_eq!(fmt_tick(2.5), "2.5");
        assert_eq!(fmt_tick(-0.0), "0");
    }
}
