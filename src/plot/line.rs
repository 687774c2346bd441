//! Line charts as stand-alone SVG (the training curves of the paper's Fig. 3 and of `train.csv`).
//!
//! NaN y-values (e.g. "average completion time" when nothing succeeded) break a line into
//! segments instead of being drawn; a chart without any finite point shows its
//! [`LineChart::empty_note`]. A series may carry a band (a confidence interval), drawn as a
//! translucent polygon behind its line.

use crate::plot::{escape, nice_ticks, tick_labels};
use std::fmt::Write as _;

/// A shaded interval around a series.
#[derive(Clone, Debug, PartialEq)]
pub struct Band {
    /// Legend label.
    pub label: String,
    /// `(lo, hi)` for each point of the series (NaN: no band there).
    pub bounds: Vec<(f64, f64)>,
}

/// One named line.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// `(x, y)` points in order of x.
    pub points: Vec<(f64, f64)>,
    /// Optional interval around the points.
    pub band: Option<Band>,
    /// Drawn thin and translucent (the raw curve under its smoothed line).
    pub faint: bool,
    /// A short note beside some points (`(index into points, text)`), e.g. the few successes an
    /// average is made of.
    pub notes: Vec<(usize, String)>,
}

impl Series {
    /// A series without a band.
    pub fn new(name: &str, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            band: None,
            faint: false,
            notes: Vec::new(),
        }
    }

    /// The trailing mean over the last `window` finite points (fewer at the start): the smoothed
    /// line `ȳ_k = mean(y_j : k − window < j ≤ k, y_j finite)` of a noisy series, named `name`.
    pub fn trailing_mean(&self, name: &str, window: usize) -> Series {
        let mut out = Vec::with_capacity(self.points.len());
        for (k, &(x, _)) in self.points.iter().enumerate() {
            let from = (k + 1).saturating_sub(window.max(1));
            let (sum, n) = self.points[from..=k]
                .iter()
                .filter(|p| p.1.is_finite())
                .fold((0.0, 0usize), |(s, n), p| (s + p.1, n + 1));
            out.push((x, if n == 0 { f64::NAN } else { sum / n as f64 }));
        }
        Series::new(name, out)
    }
}

/// A labelled vertical line (the start of a curriculum phase).
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Where, on the x axis.
    pub x: f64,
    /// Text beside the top of the line.
    pub label: String,
}

/// A chart with one or more series.
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    /// Title above the plot.
    pub title: String,
    /// X-axis label.
    pub x_label: String,
    /// Y-axis label.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Fixed y range (e.g. `[0, 1]` for a rate); `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// Fixed x range (the charts of one run share it); `None` fits the data and markers.
    pub x_range: Option<(f64, f64)>,
    /// A line under the title in small grey type (the run and its config); empty: none.
    pub subtitle: String,
    /// Shown in the plot area when no series has a finite point (e.g. "no successful flight yet").
    pub empty_note: String,
    /// Dashed vertical lines, drawn behind the series (default: none); their x values count in
    /// the x range.
    pub markers: Vec<Marker>,
}

const W: f64 = 640.0;
const H: f64 = 400.0;
const LEFT: f64 = 72.0;
const RIGHT: f64 = 24.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 56.0;
/// Line colours, one per series in order.
pub const COLORS: [&str; 6] = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"];
/// Line styles (SVG `stroke-dasharray`), one per series in order beside its colour, so that
/// overlapping curves stay apart in grey print too: solid, dashed, dotted, dash-dot.
pub const DASHES: [&str; 4] = ["", "7 3", "2 3", "8 3 2 3"];

/// `(lo, hi)` of the finite values of `v`, or `None`.
fn extent(v: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    v.filter(|x| x.is_finite()).fold(None, |r, x| {
        Some(r.map_or((x, x), |(a, b): (f64, f64)| (a.min(x), b.max(x))))
    })
}

/// An x range for the data extent: a single x (one evaluation) spans from 0 to it, or ±1 at 0.
fn x_range(e: Option<(f64, f64)>) -> (f64, f64) {
    match e {
        None => (0.0, 1.0),
        Some((a, b)) if b > a => (a, b),
        Some((0.0, _)) => (-1.0, 1.0),
        Some((a, _)) => (a.min(0.0), a.max(0.0)),
    }
}

/// A y range for the data extent, padded by 5 %; a single value gets ±10 % (±1 at 0).
fn y_range(e: Option<(f64, f64)>) -> (f64, f64) {
    match e {
        None => (0.0, 1.0),
        Some((a, b)) if b > a => (a - 0.05 * (b - a), b + 0.05 * (b - a)),
        Some((a, _)) => {
            let pad = if a == 0.0 { 1.0 } else { a.abs() * 0.1 };
            (a - pad, a + pad)
        }
    }
}

impl LineChart {
    /// A chart of `series` over vector steps with no fixed y range.
    pub fn new(title: &str, x_label: &str, y_label: &str, series: Vec<Series>) -> Self {
        LineChart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            y_range: None,
            x_range: None,
            subtitle: String::new(),
            empty_note: "no data yet".into(),
            markers: Vec::new(),
        }
    }

    fn finite_points(&self) -> impl Iterator<Item = &(f64, f64)> {
        self.series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
    }

    /// The chart as an SVG document.
    pub fn to_svg(&self) -> String {
        let empty = self.finite_points().next().is_none();
        let marks = self.markers.iter().map(|m| m.x);
        let (x0, x1) = self
            .x_range
            .unwrap_or_else(|| x_range(extent(self.finite_points().map(|p| p.0).chain(marks))));
        let (y0, y1) = self.y_range.unwrap_or_else(|| {
            let bands = self
                .series
                .iter()
                .filter_map(|s| s.band.as_ref())
                .flat_map(|b| b.bounds.iter().flat_map(|&(lo, hi)| [lo, hi]));
            y_range(extent(self.finite_points().map(|p| p.1).chain(bands)))
        });
        let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
        let sx = |x: f64| LEFT + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| TOP + ph - (y.clamp(y0, y1) - y0) / (y1 - y0) * ph;

        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="24" text-anchor="middle" font-size="15">{}</text>"#,
            W / 2.0,
            escape(&self.title)
        );
        if !self.subtitle.is_empty() {
            let _ = writeln!(
                s,
                r##"<text class="subtitle" x="{}" y="37" text-anchor="middle" font-size="10" fill="#666">{}</text>"##,
                W / 2.0,
                escape(&self.subtitle)
            );
        }
        let yt = nice_ticks(y0, y1, 6);
        for (t, label) in yt.iter().zip(tick_labels(&yt)) {
            let y = sy(*t);
            let _ = writeln!(
                s,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e0e0e0"/>"##,
                LEFT + pw
            );
            let _ = writeln!(
                s,
                r#"<text class="ytick" x="{:.1}" y="{:.1}" text-anchor="end">{label}</text>"#,
                LEFT - 6.0,
                y + 4.0,
            );
        }
        let xt = nice_ticks(x0, x1, 6);
        for (t, label) in xt.iter().zip(tick_labels(&xt)) {
            let x = sx(*t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#e0e0e0"/>"##,
                TOP + ph
            );
            let _ = writeln!(
                s,
                r#"<text class="xtick" x="{x:.1}" y="{:.1}" text-anchor="middle">{label}</text>"#,
                TOP + ph + 18.0,
            );
        }
        let _ = writeln!(
            s,
            r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            LEFT + pw / 2.0,
            H - 14.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            s,
            r#"<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">{}</text>"#,
            TOP + ph / 2.0,
            TOP + ph / 2.0,
            escape(&self.y_label)
        );
        if empty {
            let _ = writeln!(
                s,
                r##"<text class="note" x="{:.1}" y="{:.1}" text-anchor="middle" font-size="14" fill="#777">{}</text>"##,
                LEFT + pw / 2.0,
                TOP + ph / 2.0,
                escape(&self.empty_note)
            );
        }
        for m in self.markers.iter().filter(|m| m.x.is_finite()) {
            let x = sx(m.x);
            let _ = writeln!(
                s,
                r##"<line class="marker" x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#555" stroke-dasharray="4 3"/>"##,
                TOP + ph
            );
            let _ = writeln!(
                s,
                r##"<text class="marker" x="{:.1}" y="{:.1}" font-size="11" fill="#555">{}</text>"##,
                x + 3.0,
                TOP + 12.0,
                escape(&m.label)
            );
        }
        let mut legend: Vec<(String, String)> = Vec::new();
        for (k, ser) in self.series.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            if let Some(b) = &ser.band {
                band(&mut s, ser, b, color, &sx, &sy);
                legend.push((
                    format!(
                        r#"<rect x="0" y="-5" width="20" height="10" fill="{color}" fill-opacity="0.2"/>"#
                    ),
                    b.label.clone(),
                ));
            }
            let (width, opacity) = if ser.faint { (1.0, 0.35) } else { (1.5, 1.0) };
            let dash = DASHES[k % DASHES.len()];
            let mut seg: Vec<String> = Vec::new();
            for &(x, y) in &ser.points {
                if x.is_finite() && y.is_finite() {
                    seg.push(format!("{:.1},{:.1}", sx(x), sy(y)));
                } else {
                    flush(&mut seg, &mut s, color, width, opacity, dash);
                }
            }
            flush(&mut seg, &mut s, color, width, opacity, dash);
            for (i, text) in &ser.notes {
                if let Some(&(x, y)) = ser.points.get(*i).filter(|p| p.0.is_finite() && p.1.is_finite()) {
                    let _ = writeln!(
                        s,
                        r#"<text class="count" x="{:.1}" y="{:.1}" font-size="9" fill="{color}" text-anchor="middle">{}</text>"#,
                        sx(x),
                        sy(y) - 6.0,
                        escape(text)
                    );
                }
            }
            legend.push((
                format!(
                    r#"<line x1="0" y1="0" x2="20" y2="0" stroke="{color}" stroke-width="2" stroke-opacity="{opacity}" stroke-dasharray="{dash}"/>"#
                ),
                ser.name.clone(),
            ));
        }
        if legend.len() > 1 {
            // Top right unless more data points lie under the box there than at the bottom right;
            // as wide as the longest label (about 6.6 px per character at the 12 px font).
            let longest = legend.iter().map(|(_, l)| l.chars().count()).max().unwrap_or(0);
            let box_w = (30.0 + 6.6 * longest as f64).max(184.0);
            let (lx, box_h) = (LEFT + pw - box_w - 6.0, 16.0 * legend.len() as f64 + 4.0);
            let under = |top: f64| {
                self.finite_points()
                    .filter(|&&(x, y)| sx(x) >= lx - 4.0 && (top..=top + box_h).contains(&sy(y)))
                    .count()
            };
            let (top, bottom) = (TOP + 4.0, TOP + ph - 4.0 - box_h);
            let by = if under(bottom) < under(top) { bottom } else { top };
            let _ = writeln!(
                s,
                r#"<rect x="{:.1}" y="{by:.1}" width="{box_w:.1}" height="{box_h:.1}" fill="white" fill-opacity="0.85" stroke="none"/>"#,
                lx - 4.0,
            );
            for (k, (swatch, label)) in legend.iter().enumerate() {
                let ly = by + 10.0 + 16.0 * k as f64;
                let _ = writeln!(
                    s,
                    r#"<g class="legend" transform="translate({lx} {ly:.1})">{swatch}<text x="26" y="4">{}</text></g>"#,
                    escape(label)
                );
            }
        }
        s.push_str("</svg>\n");
        s
    }
}

/// Draw the points of one segment: a dot for a single point, else a polyline.
fn flush(seg: &mut Vec<String>, s: &mut String, color: &str, width: f64, opacity: f64, dash: &str) {
    if seg.len() == 1 {
        let (x, y) = seg[0].split_once(',').expect("x,y");
        let _ = writeln!(
            s,
            r#"<circle cx="{x}" cy="{y}" r="2.5" fill="{color}" fill-opacity="{opacity}"/>"#
        );
    } else if seg.len() > 1 {
        let _ = writeln!(
            s,
            r#"<polyline fill="none" stroke="{color}" stroke-width="{width}" stroke-opacity="{opacity}" stroke-dasharray="{dash}" points="{}"/>"#,
            seg.join(" ")
        );
    }
    seg.clear();
}

/// The band of `ser` as one polygon per run of points with finite bounds (upper edge forward,
/// lower edge back); a run of one point is widened by ±3 px so that it shows.
fn band(
    s: &mut String,
    ser: &Series,
    b: &Band,
    color: &str,
    sx: &dyn Fn(f64) -> f64,
    sy: &dyn Fn(f64) -> f64,
) {
    let mut run: Vec<(f64, f64, f64)> = Vec::new();
    let mut draw = |run: &mut Vec<(f64, f64, f64)>| {
        if run.len() == 1 {
            let (x, lo, hi) = run[0];
            run.splice(.., [(x - 3.0, lo, hi), (x + 3.0, lo, hi)]);
        }
        if !run.is_empty() {
            let mut pts: Vec<String> = run.iter().map(|&(x, _, hi)| format!("{x:.1},{hi:.1}")).collect();
            pts.extend(run.iter().rev().map(|&(x, lo, _)| format!("{x:.1},{lo:.1}")));
            let _ = writeln!(
                s,
                r#"<polygon class="band" fill="{color}" fill-opacity="0.2" stroke="none" points="{}"/>"#,
                pts.join(" ")
            );
        }
        run.clear();
    };
    for (&(x, _), &(lo, hi)) in ser.points.iter().zip(&b.bounds) {
        if x.is_finite() && lo.is_finite() && hi.is_finite() {
            run.push((sx(x), sy(lo), sy(hi)));
        } else {
            draw(&mut run);
        }
    }
    draw(&mut run);
}
