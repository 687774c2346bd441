//! The SVG plots: read back as text (tick labels, notes, bands, legends, label boxes) and the
//! attitude columns of the trajectory CSV.

use flyonic::env::config::EnvConfig;
use flyonic::env::flight::{fly, Trajectory};
use flyonic::env::{env_rng, make_env, HoverController, RandomController};
use flyonic::plot::curves::{render, wilson_interval};
use flyonic::plot::line::{LineChart, Series};
use flyonic::plot::trajectory::{actions_svg, attitude_svg, svg};
use std::path::PathBuf;

/// The text of every `<text class="CLASS" …>…</text>` element.
fn texts(svg: &str, class: &str) -> Vec<String> {
    let key = format!(r#"<text class="{class}""#);
    svg.match_indices(&key)
        .map(|(i, _)| {
            let rest = &svg[i..];
            let start = rest.find('>').unwrap() + 1;
            let end = rest.find("</text>").unwrap();
            rest[start..end].to_string()
        })
        .collect()
}

/// The value of attribute `name` in the element starting at `elem`.
fn attr(elem: &str, name: &str) -> f64 {
    let key = format!(r#" {name}=""#);
    let i = elem.find(&key).unwrap() + key.len();
    elem[i..i + elem[i..].find('"').unwrap()].parse().unwrap()
}

/// Legend labels (`<g class="legend" …><swatch/><text …>LABEL</text></g>`).
fn legend(svg: &str) -> Vec<String> {
    svg.match_indices(r#"<g class="legend""#)
        .map(|(i, _)| {
            let g = &svg[i..i + svg[i..].find("</g>").unwrap()];
            let t = g.rfind("<text").unwrap();
            let start = t + g[t..].find('>').unwrap() + 1;
            g[start..g.rfind("</text>").unwrap()].to_string()
        })
        .collect()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-plots-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn assert_distinct(labels: &[String]) {
    let mut sorted = labels.to_vec();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), labels.len(), "repeated tick labels: {labels:?}");
    assert!(labels.len() >= 2, "{labels:?}");
}

#[test]
fn one_evaluation_point_has_distinct_ticks() {
    for x in [0.0, 1600.0, 64_000.0, 2.5e6] {
        let c = LineChart::new("t", "vector steps", "y", vec![Series::new("a", vec![(x, 0.75)])]);
        let s = c.to_svg();
        assert_distinct(&texts(&s, "xtick"));
        assert_distinct(&texts(&s, "ytick"));
        assert_eq!(s.matches("<circle").count(), 1, "the point is drawn");
    }
    // A constant series over a narrow range of steps.
    let c = LineChart::new(
        "t",
        "s",
        "y",
        vec![Series::new("a", vec![(100_000.0, 1.0), (100_010.0, 1.0)])],
    );
    let s = c.to_svg();
    assert_distinct(&texts(&s, "xtick"));
    assert_distinct(&texts(&s, "ytick"));
}

#[test]
fn nan_splits_lines_and_an_empty_chart_has_its_note() {
    let c = LineChart::new(
        "a < b",
        "steps",
        "s",
        vec![
            Series::new(
                "avg",
                vec![(0.0, 1.0), (1.0, 2.0), (2.0, f64::NAN), (3.0, 1.5), (4.0, 1.0)],
            ),
            Series::new("best", vec![(0.0, 0.5)]),
        ],
    );
    let s = c.to_svg();
    assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
    assert_eq!(
        s.matches("<polyline").count(),
        2,
        "NaN splits the first series in two"
    );
    assert_eq!(s.matches("<circle").count(), 1);
    assert!(s.contains("a &lt; b"));
    assert_eq!(legend(&s), ["avg", "best"]);
    assert!(texts(&s, "note").is_empty());
    let mut empty = LineChart::new("v", "steps", "m/s", vec![Series::new("v", vec![(0.0, f64::NAN)])]);
    empty.empty_note = "no successful flight yet".into();
    assert_eq!(texts(&empty.to_svg(), "note"), ["no successful flight yet"]);
}

#[test]
fn wilson_intervals_match_textbook_values() {
    // 50 of 100: the familiar [0.404, 0.596]; 0 of 10: upper bound z²/(n + z²) = 0.2776.
    let z = 1.959_963_984_540_054;
    let (lo, hi) = wilson_interval(0.5, 100.0, z);
    assert!(
        (lo - 0.403_832).abs() < 1e-6 && (hi - 0.596_168).abs() < 1e-6,
        "{lo} {hi}"
    );
    let (lo, hi) = wilson_interval(0.0, 10.0, z);
    assert_eq!(lo, 0.0);
    assert!((hi - z * z / (10.0 + z * z)).abs() < 1e-12, "{hi}");
    let (lo, hi) = wilson_interval(1.0, 10.0, z);
    assert!(
        (lo - 10.0 / (10.0 + z * z)).abs() < 1e-12 && (hi - 1.0).abs() < 1e-12,
        "{lo} {hi}"
    );
    assert!(wilson_interval(0.5, 0.0, z).0.is_nan());
    for (p, n) in [(0.1, 3.0), (0.37, 41.0), (0.95, 1000.0)] {
        let (lo, hi) = wilson_interval(p, n, z);
        assert!(0.0 <= lo && lo < p && p < hi && hi <= 1.0);
    }
}

#[test]
fn run_plots_from_csv_files() {
    let d = tmp("run");
    // A young run: one evaluation without a success, three PPO updates.
    std::fs::write(
        d.join("eval.csv"),
        "step,transitions,episodes,success_rate,avg_velocity,avg_completion_time,best_completion_time,\
         mean_return,mean_length\n1600,102400,40,0,NaN,NaN,NaN,-12.5,100\n",
    )
    .unwrap();
    let train = "step,transitions,update,episodes,episode_return,episode_length,episode_success_rate,\
                 loss,policy_loss,value_loss,entropy,approx_kl,clip_frac,explained_variance,grad_norm,lr,\
                 value_mean,advantage_mean\n";
    let rows: String = (1..=3)
        .map(|k| {
            format!(
                "{},{},{k},5,-{k}.5,80,0,0.1,0.01,0.2,{}.0,1.5e-3,0.1{k},0.{k},1,3e-4,0,0\n",
                64 * k,
                64 * 64 * k,
                6 - k
            )
        })
        .collect();
    std::fs::write(d.join("train.csv"), format!("{train}{rows}")).unwrap();
    render(&d).unwrap();
    let read = |f: &str| std::fs::read_to_string(d.join("plots").join(f)).unwrap();
    for f in ["avg_velocity.svg", "completion_time.svg"] {
        assert_eq!(texts(&read(f), "note"), ["no successful flight yet"], "{f}");
    }
    let rate = read("success_rate.svg");
    assert_distinct(&texts(&rate, "xtick"));
    // The band of 0 of 40: from 0 to z²/(40 + z²) = 0.0876, drawn as one polygon.
    assert_eq!(rate.matches(r#"<polygon class="band""#).count(), 1);
    assert_eq!(legend(&rate), ["95 % Wilson interval", "success rate"]);
    for f in [
        "train_return.svg",
        "train_entropy.svg",
        "train_approx_kl.svg",
        "train_clip_frac.svg",
        "train_explained_variance.svg",
    ] {
        let s = read(f);
        assert_eq!(
            s.matches("<polyline").count(),
            2,
            "{f}: the raw line of three points and its trailing mean"
        );
        assert!(
            s.contains(r#"stroke-opacity="0.35""#),
            "{f}: the raw line is faint"
        );
        assert!(
            s.contains(r#"stroke-dasharray="7 3""#),
            "{f}: the second line is dashed"
        );
        assert!(texts(&s, "note").is_empty(), "{f}");
        assert_distinct(&texts(&s, "xtick"));
        assert_eq!(legend(&s)[1], "mean of the last 20 updates", "{f}");
        // Every chart of the run names it and spans the same steps.
        assert!(texts(&s, "subtitle")[0].starts_with("run "), "{f}");
        assert_eq!(
            texts(&s, "xtick"),
            texts(&rate, "xtick"),
            "{f}: the x range of the evaluation charts"
        );
    }
    // The trailing mean of the returns −1.5, −2.5, −3.5: −1.5, −2, −2.5 (hand derivation).
    let smooth = flyonic::plot::line::Series::new("r", vec![(64.0, -1.5), (128.0, -2.5), (192.0, -3.5)])
        .trailing_mean("m", 20);
    assert_eq!(smooth.points, [(64.0, -1.5), (128.0, -2.0), (192.0, -2.5)]);
    // Two evaluations: the band is a polygon over both (4 corners).
    std::fs::write(
        d.join("eval.csv"),
        "step,transitions,episodes,success_rate,avg_velocity,avg_completion_time,best_completion_time,\
         mean_return,mean_length\n1600,1,40,0.25,1,2,1.5,-3,100\n3200,2,40,0.125,1.2,2.5,2,-1,90\n",
    )
    .unwrap();
    render(&d).unwrap();
    let rate = read("success_rate.svg");
    let i = rate.find(r#"<polygon class="band""#).unwrap();
    let poly = &rate[i..i + rate[i..].find("/>").unwrap()];
    let pts = poly.split("points=\"").nth(1).unwrap().trim_end_matches('"');
    assert_eq!(pts.split_whitespace().count(), 4, "{pts}");
    assert!(texts(&read("avg_velocity.svg"), "note").is_empty());
    // 10 successes at the first evaluation, 5 at the second: only the second point is labelled.
    for f in ["avg_velocity.svg", "completion_time.svg"] {
        assert_eq!(texts(&read(f), "count"), ["n = 5"], "{f}");
    }
}

fn office_hover(steps: usize) -> Trajectory {
    let cfg = EnvConfig::office();
    let mut env = make_env(&cfg).unwrap();
    let mut c = HoverController::for_config(&cfg).unwrap();
    fly(env.as_mut(), &mut c, &mut env_rng(3, 0), 3, steps).unwrap()
}

#[test]
fn trajectory_svg_has_a_legend_a_stretched_flat_side_view_and_separate_labels() {
    let t = office_hover(60);
    let s = svg(&t);
    let l = legend(&s);
    for entry in [
        "flown path",
        "course",
        "waypoint reached (r_tol)",
        "waypoint not reached",
        "dummy point",
    ] {
        assert!(l.iter().any(|e| e == entry), "{entry} missing from {l:?}");
    }
    // The office track is flat (z = 0.4 m): the side view stretches z, and says so.
    assert!(s.contains("(side view, z ×"), "side-view title");
    assert!(s.contains("(top view)"));
    // Waypoint labels: 1..9 and "dummy", in both spatial panels, with disjoint boxes.
    let labels = texts(&s, "waypoint");
    assert_eq!(labels.len(), 20, "{labels:?}");
    let boxes: Vec<(f64, f64, f64, f64)> = s
        .match_indices(r#"<text class="waypoint""#)
        .map(|(i, _)| {
            let e = &s[i..i + s[i..].find('>').unwrap()];
            let (x, y) = (attr(e, "x"), attr(e, "y"));
            let text = &s[i + s[i..].find('>').unwrap() + 1..i + s[i..].find("</text>").unwrap()];
            // 10 px font: ≈ 6 px per character, baseline 2 px above the box bottom.
            (x, y - 8.0, x + 6.0 * text.len() as f64, y + 2.0)
        })
        .collect();
    for (k, a) in boxes.iter().enumerate() {
        for b in &boxes[k + 1..] {
            let overlap = a.0 < b.2 - 0.05 && b.0 < a.2 - 0.05 && a.1 < b.3 - 0.05 && b.1 < a.3 - 0.05;
            assert!(!overlap, "labels overlap: {a:?} {b:?}");
        }
    }
}

#[test]
fn attitude_and_action_plots_and_csv_columns() {
    let t = office_hover(30);
    let a = attitude_svg(&t);
    assert_eq!(legend(&a), ["roll", "pitch", "yaw"]);
    let r = actions_svg(&t);
    assert_eq!(legend(&r).len(), 4);
    assert_eq!(legend(&r), t.action_names);
    // Hover from rest at the identity attitude: every angle stays 0 and q = (1, 0, 0, 0).
    let csv = t.to_csv();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for line in csv.lines().skip(1) {
        let f: Vec<f64> = line.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect();
        assert_eq!(f[col("q0")], 1.0, "{line}");
        for c in ["q1", "q2", "q3", "roll", "pitch", "yaw"] {
            assert!(f[col(c)].abs() < 1e-9, "{c}: {line}");
        }
    }
    // The 2D tailsitter: one tilt angle (its thrust axis starts on world +z: 0°).
    let cfg = EnvConfig::vtol2d();
    let mut env = make_env(&cfg).unwrap();
    let spec = env.spec();
    let mut c = RandomController::with_rng(spec.action_space.clone(), env_rng(5, 1));
    let t = fly(env.as_mut(), &mut c, &mut env_rng(5, 0), 5, 40).unwrap();
    let a = attitude_svg(&t);
    assert_eq!(legend(&a), Vec::<String>::new(), "one series: no legend");
    assert!(a.contains("<polyline"));
    assert_eq!(legend(&actions_svg(&t)).len(), 2);
}

/// R = R_z(yaw)·R_y(pitch)·R_x(roll) built from the elementary rotations; the angles come back
/// and the quaternion equals q_z·q_y·q_x with q_axis = (cos a/2, sin a/2 · axis).
#[test]
fn roll_pitch_yaw_and_quaternion_of_a_known_rotation() {
    let (roll, pitch, yaw) = (0.3_f64, -0.7_f64, 2.1_f64);
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    };
    let (cr, sr, cp, sp, cy, sy) = (
        roll.cos(),
        roll.sin(),
        pitch.cos(),
        pitch.sin(),
        yaw.cos(),
        yaw.sin(),
    );
    let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
    let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
    let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
    let r = mul(rz, mul(ry, rx));
    let [a, b, c] = Trajectory::roll_pitch_yaw(&r);
    assert!((a - roll).abs() < 1e-12 && (b - pitch).abs() < 1e-12 && (c - yaw).abs() < 1e-12);
    let ham = |p: [f64; 4], q: [f64; 4]| {
        [
            p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3],
            p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2],
            p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1],
            p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0],
        ]
    };
    let h = |x: f64| (x / 2.0).sin();
    let qx = [(roll / 2.0).cos(), h(roll), 0.0, 0.0];
    let qy = [(pitch / 2.0).cos(), 0.0, h(pitch), 0.0];
    let qz = [(yaw / 2.0).cos(), 0.0, 0.0, h(yaw)];
    let mut expect = ham(qz, ham(qy, qx));
    if expect[0] < 0.0 {
        expect = expect.map(|v| -v);
    }
    let q = Trajectory::quaternion(&r);
    for k in 0..4 {
        assert!((q[k] - expect[k]).abs() < 1e-12, "{q:?} vs {expect:?}");
    }
}

/// vtol3d flights get wing.svg: the trimmed hover has no airflow, so no lift and 0 % wing-borne;
/// a flight with sideways tilt and thrust gets airspeed, and the chart's numbers are the model's:
/// at every point lift/weight = (kl1 sin α cos²α + kl2 sin³α)·ν²/(m g) (kl3 = 0 for the ETH
/// parameters), recomputed here from the recorded body velocity.
#[test]
fn vtol3d_flights_show_how_the_wing_carries_them() {
    use flyonic::plot::trajectory::{wing_svg, write_flight_files};
    let cfg = EnvConfig::vtol3d();
    let mut env = make_env(&cfg).unwrap();
    let mut hover = HoverController::for_config(&cfg).unwrap();
    let t = fly(env.as_mut(), &mut hover, &mut env_rng(3, 0), 3, 40).unwrap();
    let s = wing_svg(&t);
    assert!(s.contains("0 % of the flight"), "{s}");
    let d = tmp("wing");
    let files = write_flight_files(&t, &d).unwrap();
    assert!(files.iter().any(|f| f.ends_with("wing.svg")));
    let t2 = office_hover(5);
    let files = write_flight_files(&t2, &tmp("no-wing")).unwrap();
    assert!(
        !files.iter().any(|f| f.ends_with("wing.svg")),
        "only vtol3d flights"
    );
    // A random flight: the chart's lift series is the model's lift of each state.
    let mut random = RandomController::new(env.spec().effective_action_space.clone(), 5);
    let t = fly(env.as_mut(), &mut random, &mut env_rng(5, 0), 5, 30).unwrap();
    let p = flyonic::sim::params::VtolParams::eth_vtol();
    let s = wing_svg(&t);
    let lifts: Vec<f64> = t
        .points
        .iter()
        .map(|q| {
            let (vx, vz) = (q.v_b[0], q.v_b[2]);
            let (a, nu2) = (vz.atan2(vx), vx * vx + vz * vz);
            (p.kl1 * a.sin() * a.cos().powi(2) + p.kl2 * a.sin().powi(3)) * nu2 / (p.body.mass() * 9.81)
        })
        .collect();
    let borne = lifts.iter().filter(|&&l| l > 0.5).count();
    let share = format!("{:.0} % of the flight", 100.0 * borne as f64 / lifts.len() as f64);
    assert!(s.contains(&share), "{share}");
    assert!(lifts.iter().any(|&l| l != 0.0), "the random flight has airflow");
}
