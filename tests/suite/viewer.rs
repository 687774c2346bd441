//! The flight viewer page (`flyonic view`, `flyonic fly --html`): what it embeds, and that a
//! malformed or empty flight file gives a clear error and no page. The page itself is tested in a
//! real browser by tests/browser/viewer_test.py.

use flyonic::sim::params::Coefficients;
use flyonic::view::{load, Scene};
use std::path::{Path, PathBuf};

const POLICY: &str = "results/office_fast_min_time_stage6/fly_final/trajectory.json";
const LAP: &str = "tests/data/office_min_time_lap.csv";

/// `flyonic ARGS…`: success, stdout, stderr.
fn flyonic(args: &[&str]) -> (bool, String, String) {
    let (code, out, err) = crate::run_flyonic(args);
    (code == Some(0), out, err)
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flyonic-viewer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn read_json(path: &str) -> serde_json::Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The scene the page embeds (the JSON in `<script id="scene">`).
fn embedded_scene(html: &str) -> serde_json::Value {
    let open = r#"<script id="scene" type="application/json">"#;
    let start = html.find(open).expect("scene script") + open.len();
    let len = html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..start + len]).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    // The page keeps 6 significant digits.
    (a - b).abs() <= 5e-6 * b.abs().max(1e-3)
}

#[test]
fn view_embeds_the_flight_the_course_and_the_reference() {
    let out = tmp("office.html");
    let out_s = out.to_str().unwrap();
    let (ok, stdout, stderr) = flyonic(&[
        "view",
        POLICY,
        "--label",
        "policy",
        "--reference",
        LAP,
        "--out",
        out_s,
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains(&format!("wrote {out_s}")), "{stdout}");
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    // Self-contained: nothing is fetched, no template marker is left.
    for absent in ["http://", "https://", "<script src", "<link", "{{"] {
        assert!(!html.contains(absent), "the page contains {absent}");
    }
    let scene = embedded_scene(&html);
    let input = read_json(POLICY);
    let points = input["points"].as_array().unwrap();

    // The course once, as flown: start first, dummy last.
    let courses = scene["courses"].as_array().unwrap();
    assert_eq!(courses.len(), 1);
    assert_eq!(courses[0]["waypoints"], input["waypoints"]);
    assert_eq!(courses[0]["n_targets"], 9);
    assert_eq!(courses[0]["r_tol"], 0.5);
    assert_eq!(courses[0]["planar"], false);

    let flights = scene["flights"].as_array().unwrap();
    assert_eq!(flights.len(), 2);
    let f = &flights[0];
    assert_eq!(f["label"], "policy");
    assert_eq!(f["course"], 0);
    assert_eq!(f["end"], "success");
    assert_eq!(f["vehicle"]["kind"], "crazyflie");
    assert_eq!(f["vehicle"]["rotors_b"].as_array().unwrap().len(), 4);
    assert_eq!(f["t"].as_array().unwrap().len(), points.len());
    for k in [0, 1, 64, points.len() - 1] {
        for i in 0..3 {
            assert!(close(
                f["x_w"][k][i].as_f64().unwrap(),
                points[k]["x_w"][i].as_f64().unwrap()
            ));
            assert!(close(
                f["r_w"][k][3 * i + 2].as_f64().unwrap(),
                points[k]["r_w"][i][2].as_f64().unwrap()
            ));
        }
    }
    // The command shown at instant k is the action applied from k on (recorded at k + 1), as
    // PWM = 22000·a; thrust T = a·p² + b·p + c of the corrected set, p clamped to [0, 65535].
    let (a, b, c) = (2.130295e-11, 1.032633e-6, 5.48456e-4);
    for k in [0, 10, points.len() - 2] {
        for i in 0..4 {
            let pwm = 22000.0 * points[k + 1]["action"][i].as_f64().unwrap();
            assert!(close(f["rotors"]["command"][k][i].as_f64().unwrap(), pwm));
            let p = pwm.clamp(0.0, 65535.0);
            assert!((f["rotors"]["thrust"][k][i].as_f64().unwrap() - (a * p * p + b * p + c)).abs() < 1e-12);
        }
    }
    // The reward so far ends at the episode return; reached and progress follow the file.
    let last = points.len() - 1;
    assert!(close(
        f["return_so_far"][last].as_f64().unwrap(),
        input["episode_return"].as_f64().unwrap()
    ));
    assert_eq!(f["reached"][last], 9);
    assert!(close(
        f["progress"][last].as_f64().unwrap(),
        points[last]["progress"].as_f64().unwrap()
    ));

    // The reference lap: dashed, no course, no attitude (the file has none), reached from the file.
    let r = &flights[1];
    assert_eq!(r["label"], "office_min_time_lap");
    assert_eq!(r["reference"], true);
    assert!(r["course"].is_null() && r["r_w"].is_null() && r["rotors"].is_null());
    assert_eq!(r["t"].as_array().unwrap().len(), 108);
    assert_eq!(r["t"][107], 2.675);
    assert_eq!(r["reached"][107], 9);
    assert_eq!(r["omega_b"][1][0], 15.2954);
}

#[test]
fn fly_html_writes_the_page_beside_the_flight() {
    let dir = tmp("vtol");
    let (ok, stdout, stderr) = flyonic(&[
        "fly",
        "--env",
        "vtol2d",
        "--controller",
        "hover",
        "--out",
        dir.to_str().unwrap(),
        "--html",
    ]);
    assert!(ok, "{stderr}");
    let page = dir.join("trajectory.html");
    assert!(stdout.contains(&format!("wrote {}", page.display())), "{stdout}");
    let scene = embedded_scene(&std::fs::read_to_string(page).unwrap());
    let f = &scene["flights"][0];
    assert_eq!(scene["courses"][0]["planar"], true);
    assert_eq!(f["vehicle"]["kind"], "tailsitter");
    // Hover thrust m·g/2 = 0.15·9.81/2 = 0.73575 N per rotor, within [f_min, f_max] = [0.1, 1.2].
    assert_eq!(f["rotors"]["command"][0], serde_json::json!([0.73575, 0.73575]));
    assert_eq!(f["rotors"]["thrust"][0], serde_json::json!([0.73575, 0.73575]));
    assert_eq!(f["rotors"]["thrust_max"], 1.2);
}

#[test]
fn malformed_or_empty_flight_files_give_a_clear_error_and_no_page() {
    let cases: [(&str, &str, &str); 9] = [
        ("empty.json", "", "empty file"),
        ("blank.csv", "\n\n", "empty file"),
        (
            "broken.json",
            "{\"env\": \"office\", \"points\": [",
            "not a flight written by `flyonic fly`",
        ),
        ("other.json", "{\"hello\": 1}", "missing field"),
        ("nopoints.json", &no_points_json(), "no recorded point"),
        ("nocolumns.csv", "time,px,py,pz\n0,1,2,3\n", "no `t` column"),
        ("header_only.csv", "t,x,y,z\n", "no data rows"),
        (
            "text.csv",
            "t,x,y,z\n0,1,2,3\n0.1,1,abc,3\n",
            "line 3: column `y` = \"abc\"",
        ),
        (
            "backwards.csv",
            "t,x,y,z\n0.1,1,2,3\n0.1,1,2,3\n",
            "line 3: t = 0.1 does not follow",
        ),
    ];
    for (name, text, message) in cases {
        let input = tmp(name);
        std::fs::write(&input, text).unwrap();
        let out = tmp(&format!("{name}.html"));
        let (ok, _, stderr) = flyonic(&["view", input.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(!ok, "{name} was accepted");
        assert!(
            stderr.contains(name) && stderr.contains(message),
            "{name}: {stderr}"
        );
        assert!(!out.exists(), "{name}: a page was written");
    }
    // A good flight with a bad one: still no page.
    let bad = tmp("empty.json");
    let out = tmp("mixed.html");
    let (ok, _, stderr) = flyonic(&[
        "view",
        POLICY,
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && stderr.contains("empty file"), "{stderr}");
    assert!(!out.exists());
    let (ok, _, stderr) = flyonic(&["view", "Cargo.toml"]);
    assert!(
        !ok && stderr.contains("must end in .json") && stderr.contains("Cargo.toml"),
        "{stderr}"
    );
    let (ok, _, stderr) = flyonic(&["view", "no/such/flight.json"]);
    assert!(!ok && stderr.contains("no/such/flight.json"), "{stderr}");
}

/// The policy flight with its points removed.
fn no_points_json() -> String {
    let mut v = read_json(POLICY);
    v["points"] = serde_json::json!([]);
    v.to_string()
}

#[test]
fn csv_attitude_as_quaternion_or_matrix() {
    // 90° about z: q = (cos 45°, 0, 0, sin 45°); R_W = [[0, −1, 0], [1, 0, 0], [0, 0, 1]].
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let q = format!("t,x,y,z,qw,qx,qy,qz,extra\n0,1,2,3,{h},0,0,{h},x\n0.5,2,2,3,{h},0,0,{h},y\n");
    let f = load::from_csv(&q, "q", "quaternion").unwrap();
    let want = [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    for (got, want) in f.r_w.as_ref().unwrap()[1].iter().zip(want) {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
    // No speed column: 1 m in 0.5 s = 2 m/s, also taken for the first instant.
    assert_eq!(f.speed, vec![2.0, 2.0]);
    assert!(f.omega_b.is_none() && f.reached.is_none());
    let m = "t,x,y,z,r_w_00,r_w_01,r_w_02,r_w_10,r_w_11,r_w_12,r_w_20,r_w_21,r_w_22\n0,0,0,0,0,-1,0,1,0,0,0,0,1\n";
    let f = load::from_csv(m, "m", "matrix").unwrap();
    assert_eq!(f.r_w.unwrap()[0], want);
    let zero = load::from_csv("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,0,0,0,0\n", "z", "zero");
    assert!(zero.unwrap_err().contains("quaternion"));
}

#[test]
fn shared_courses_are_stored_once_and_markup_in_names_is_escaped() {
    let mut scene = Scene::default();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(POLICY);
    for label in ["a</script><script>alert(1)</script>", "b"] {
        let (f, c) = load::flight_file(&path, label, Coefficients::Corrected).unwrap();
        scene.add(f, c);
    }
    let (lap, none) = load::flight_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join(LAP),
        "lap",
        Coefficients::Corrected,
    )
    .unwrap();
    assert!(none.is_none());
    scene.add(lap, none);
    assert_eq!(scene.courses.len(), 1);
    assert_eq!(scene.flights[1].course, Some(0));
    let html = scene.to_html("<b>title</b>").unwrap();
    assert!(html.contains("<title>&lt;b&gt;title&lt;/b&gt;</title>"));
    // The label reaches the page only inside the JSON, where "</" cannot close the script.
    assert_eq!(html.matches("</script>").count(), 2);
    assert_eq!(
        embedded_scene(&html)["flights"][0]["label"],
        "a</script><script>alert(1)</script>"
    );
    assert!(Scene::default().to_html("x").is_err());
}

/// The times of a flight of `steps` steps of 25 ms, summed as the integrators do (`t + dt`).
fn flight_times(steps: usize) -> Vec<f64> {
    let mut t = vec![0.0];
    for _ in 0..steps {
        t.push(t[t.len() - 1] + 0.025);
    }
    t
}

/// `page` holds `raw` (25 ms steps) strictly increasing, each to within a twentieth of a step.
fn assert_times(page: &[f64], raw: &[f64]) {
    assert_eq!(page.len(), raw.len());
    assert!(page.windows(2).all(|w| w[0] < w[1]), "strictly increasing");
    for (a, b) in page.iter().zip(raw) {
        assert!((a - b).abs() <= 0.025 / 20.0, "{a} for {b}");
    }
}

/// A 12 000 s flight (480 000 steps): past 10 000 s six significant digits are 0.1 s apart, and
/// the sum `t + dt` gives 10000.099999924603 after 10000.075000000016; both pages keep the times
/// apart and close to the recorded ones. A short flight's times keep their 6 digits.
#[test]
fn a_12000_s_flight_keeps_its_times_apart() {
    let t = flight_times(480_000);
    assert_eq!(t[400_004], 10000.099999924603);
    // JSON of `flyonic fly`: the points from 9 999.75 s to 10 000.25 s, each a copy of a real one.
    let mut v = read_json(POLICY);
    let point = v["points"][1].clone();
    let tail = &t[399_990..=400_010];
    v["points"] = tail
        .iter()
        .map(|&t| {
            let mut p = point.clone();
            p["t"] = t.into();
            p
        })
        .collect();
    let (f, _) = load::from_json(&v.to_string(), "long", Coefficients::Corrected).unwrap();
    assert_times(&f.t, tail);
    // A trajectory CSV of the whole flight, at 1 m/s round a circle of 1 m. Without a speed
    // column the page divides the distance by the step from the previous instant as rounded.
    let mut csv = String::from("t,x,y,z\n");
    for &t in &t {
        csv.push_str(&format!("{t},{},{},1\n", t.cos(), t.sin()));
    }
    let f = load::from_csv(&csv, "long", "12 000 s").unwrap();
    assert_times(&f.t, &t);
    let worst = f.speed.iter().map(|s| (s - 1.0).abs()).fold(0.0, f64::max);
    let at = f.speed.iter().position(|s| (s - 1.0).abs() == worst).unwrap();
    assert!(
        worst < 1e-3,
        "1 m/s throughout: {} at t = {}",
        f.speed[at],
        f.t[at]
    );
    // The shipped flight (a few seconds): 6 significant digits, as every number on the page.
    let raw: Vec<f64> = read_json(POLICY)["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["t"].as_f64().unwrap())
        .collect();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(POLICY);
    let (f, _) = load::flight_file(&path, "short", Coefficients::Corrected).unwrap();
    let six: Vec<f64> = raw.iter().map(|t| format!("{t:.5e}").parse().unwrap()).collect();
    assert_eq!(f.t, six[..f.t.len()]);
}
