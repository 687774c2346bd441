//! The robustness report's chart (`flyonic eval --robustness`, [`crate::eval::robustness`]).

use crate::eval::protocol::EvalMetrics;
use crate::eval::robustness::{SweepRow, Swept};
use crate::plot::line::{LineChart, Series};

/// Three line charts stacked in one SVG: success rate, average completion time and average
/// velocity over the swept value.
pub fn sweep_svg(parameter: Swept, rows: &[SweepRow]) -> String {
    let x = parameter.axis_label();
    let series = |name: &str, f: fn(&EvalMetrics) -> f64| {
        vec![Series::new(
            name,
            rows.iter().map(|r| (r.value, f(&r.metrics))).collect(),
        )]
    };
    let mut rate = LineChart::new(
        &format!("Success rate over {x}"),
        &x,
        "success rate",
        series("success rate", |m| m.success_rate),
    );
    rate.y_range = Some((0.0, 1.0));
    let of_successes = |what: &str, y: &str, f: fn(&EvalMetrics) -> f64| {
        let mut c = LineChart::new(
            &format!("Average {what} of the successes"),
            &x,
            y,
            series(&format!("avg {what}"), f),
        );
        c.empty_note = "no successful flight".into();
        c
    };
    let time = of_successes("completion time", "t [s]", |m| m.avg_completion_time);
    let velocity = of_successes("velocity", "v [m/s]", |m| m.avg_velocity);
    let charts = [rate, time, velocity].map(|c| c.to_svg());
    const CHART_HEIGHT: usize = 400;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"640\" height=\"{h}\" viewBox=\"0 0 640 {h}\">\n",
        h = CHART_HEIGHT * charts.len()
    );
    for (i, c) in charts.iter().enumerate() {
        s.push_str(&c.replacen(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" ",
            &format!("<svg y=\"{}\" ", i * CHART_HEIGHT),
            1,
        ));
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_charts_stacked_with_the_parameter_named() {
        let rows = crate::eval::robustness::tests::two_mass_rows();
        let svg = sweep_svg(Swept::Scale("mass"), &rows);
        assert_eq!(svg.matches("<svg").count(), 4);
        assert!(svg.contains("<svg y=\"800\" ") && svg.contains("mass scale"));
    }
}
