//! Plots written as plain SVG: training curves ([`line`](mod@line), [`curves`]) and flown trajectories
//! ([`trajectory`]).
//!
//! Written by hand rather than with a plotting crate: the charts need axes, "nice" ticks, a few
//! polylines, bands and legends, which is a few hundred lines of SVG text; `plotters` would add
//! a dependency tree and, for text in its bitmap backends, system fonts. Text is SVG `<text>`
//! rendered by the viewer with its own sans-serif font, so the output is identical on every
//! machine and needs nothing installed.

pub mod curves;
pub mod line;
pub mod robustness;
pub mod trajectory;

/// Tick positions: the 1-2-5 step nearest to `(hi − lo)/target` (in log scale), multiples of it
/// inside `[lo, hi]`; a single tick at `lo` for an empty or non-finite range.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .min_by(|a, b| (a / raw).ln().abs().total_cmp(&(b / raw).ln().abs()))
        .unwrap_or(mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .map(|k| if k == 0 { 0.0 } else { k as f64 * step })
        .collect()
}

/// One tick label with `decimals` digits after the point, in the compact form: `1.5M`, `200k`,
/// `0.25`, `-3` (trailing zeros dropped, no `-0`).
fn tick_label(v: f64, decimals: usize) -> String {
    let trim = |s: String| {
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" {
            "0".into()
        } else {
            s
        }
    };
    let a = v.abs();
    if a >= 1e6 {
        trim(format!("{:.*}", decimals + 2, v / 1e6)) + "M"
    } else if a >= 1e4 {
        trim(format!("{:.*}", decimals + 1, v / 1e3)) + "k"
    } else if a != 0.0 && a < 1e-3 {
        format!("{v:.*e}", decimals.min(6))
    } else {
        trim(format!("{v:.decimals$}"))
    }
}

/// The value a tick label stands for (`1.5M` → 1.5e6).
fn label_value(label: &str) -> f64 {
    let (num, scale) = match label.strip_suffix('M') {
        Some(n) => (n, 1e6),
        None => label.strip_suffix('k').map_or((label, 1.0), |n| (n, 1e3)),
    };
    num.parse::<f64>().map_or(f64::NAN, |v| v * scale)
}

/// Labels for `ticks`: the fewest decimals (0 to 12) with which every label stands for its tick
/// to within a millionth of the tick spacing, so labels are exact and never repeat (a narrow
/// range such as one evaluation point gets more decimals, not six equal labels).
pub fn tick_labels(ticks: &[f64]) -> Vec<String> {
    let gap = ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min);
    let tol = 1e-6
        * if gap.is_finite() {
            gap
        } else {
            ticks.first().map_or(1.0, |t| t.abs())
        };
    let mut labels = Vec::new();
    for decimals in 0..=12 {
        labels = ticks.iter().map(|&t| tick_label(t, decimals)).collect();
        if labels
            .iter()
            .zip(ticks)
            .all(|(l, &t)| (label_value(l) - t).abs() <= tol)
        {
            break;
        }
    }
    labels
}

/// `s` with the three characters that XML text cannot hold as is escaped.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_1_2_5_steps_with_distinct_labels() {
        assert_eq!(
            nice_ticks(0.0, 1.0, 5),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        // 40e6/6 = 6.7e6 per tick wanted: 5e6 (ratio 1.33) is nearer than 1e7 (1.5).
        assert_eq!(
            nice_ticks(0.0, 40e6, 6),
            (0..=8).map(|k| k as f64 * 5e6).collect::<Vec<_>>()
        );
        // 0.88/4 = 0.22: 0.2 is nearest.
        assert_eq!(nice_ticks(0.05, 0.93, 4), vec![0.2, 0.4, 0.6000000000000001, 0.8]);
        let l = |t: &[f64]| tick_labels(t);
        assert_eq!(l(&[1.5e6, 2e6]), ["1.5M", "2M"]);
        assert_eq!(l(&[150_000.0, 200_000.0]), ["150k", "200k"]);
        assert_eq!(
            l(&[0.0, 0.2, 0.4, 0.6000000000000001]),
            ["0", "0.2", "0.4", "0.6"]
        );
        // Ticks 0.05 apart near 1600 need two decimals on some labels, none on others.
        assert_eq!(
            l(&[1599.9, 1599.95, 1600.0, 1600.05, 1600.1]),
            ["1599.9", "1599.95", "1600", "1600.05", "1600.1"]
        );
        assert_eq!(l(&[20_000.0, 20_200.0]), ["20k", "20.2k"]);
        assert_eq!(l(&[-0.0, 1e-4, 2e-4]), ["0", "1e-4", "2e-4"]);
        assert_eq!(l(&[5.0]), ["5"]);
    }
}
