//! The flight viewer: one self-contained HTML page that draws flights in 3D in the browser
//! (`flyonic view`, `flyonic fly --html`; docs/viewer.md).
//!
//! The Rust side only reads flight files ([`load`]) and serialises what the page shows into it;
//! drawing, playback and the telemetry panel are plain JavaScript on a Canvas 2D (`viewer.js`,
//! `viewer.css`, `viewer.html`), embedded in the binary with `include_str!`. The page needs no
//! network and no server.

pub mod load;

use crate::env::quadrotor3d::PWM_PER_ACTION;
use crate::error::{Error, Result};
use crate::sim::params::{Coefficients, CrazyflieParams, VtolParams};
use serde::Serialize;

const TEMPLATE: &str = include_str!("viewer.html");
const CSS: &str = include_str!("viewer.css");
const JS: &str = include_str!("viewer.js");

/// A course as the page draws it: the start, the targets with their `r_tol` spheres (circles in
/// the x–z plane for a planar env) and the dummy point after the last target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Course {
    /// The env is planar (x–z plane): waypoints are drawn as circles, not spheres.
    pub planar: bool,
    /// Waypoint radius \[m\].
    pub r_tol: f64,
    /// N, targets including the start point (`waypoints[0]`).
    pub n_targets: usize,
    /// The N + 1 course points in W \[m\]; the last one is the dummy, never a target.
    pub waypoints: Vec<[f64; 3]>,
    /// Length of the polyline through the N targets \[m\].
    pub path_length: f64,
}

/// What the vehicle looks like, in its body frame B \[m\].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Vehicle {
    /// `crazyflie` (X-frame, thrust along +z_B) or `tailsitter` (flying wing, thrust along +x_B).
    pub kind: &'static str,
    /// Rotor hub positions in B, in the order of the rotor commands.
    pub rotors_b: Vec<[f64; 3]>,
    /// Rotor (propeller disc) radius.
    pub rotor_radius: f64,
    /// Thrust direction in B (the rotor disc normal).
    pub thrust_axis_b: [f64; 3],
}

impl Vehicle {
    /// The Crazyflie with the moment arm `arm` of its model: rotor i at `(±arm, ±arm, 0)` as the
    /// torques `τ_x = arm·(T3 + T4 − T1 − T2)`, `τ_y = arm·(T2 + T3 − T1 − T4)` place them
    /// (1 front right, 2 rear right, 3 rear left, 4 front left, x_B forward, y_B left).
    pub fn crazyflie(arm: f64) -> Self {
        Vehicle {
            kind: "crazyflie",
            rotors_b: vec![
                [arm, -arm, 0.0],
                [-arm, -arm, 0.0],
                [-arm, arm, 0.0],
                [arm, arm, 0.0],
            ],
            rotor_radius: 0.023,
            thrust_axis_b: [0.0, 0.0, 1.0],
        }
    }

    /// The tailsitter: right rotor at `+l·y_B`, left at `−l·y_B` (yaw torque `l·(f_l − f_r)`),
    /// thrust along the nose `x_B`.
    pub fn tailsitter(prop_distance: f64) -> Self {
        Vehicle {
            kind: "tailsitter",
            rotors_b: vec![[0.05, prop_distance, 0.0], [0.05, -prop_distance, 0.0]],
            rotor_radius: 0.06,
            thrust_axis_b: [1.0, 0.0, 0.0],
        }
    }
}

/// The rotor commands of a flight, one row per recorded instant: the command applied from that
/// instant on (the last instant repeats the last command).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rotors {
    /// Name and unit of the command: `PWM` (Crazyflie) or `f [N]` (tailsitter).
    pub command_name: &'static str,
    /// Full scale of the command bars.
    pub command_max: f64,
    /// Full scale of the thrust bars \[N\].
    pub thrust_max: f64,
    /// Commands, one row of one value per rotor.
    pub command: Vec<Vec<f64>>,
    /// Thrust of each rotor \[N\] after the model's limits.
    pub thrust: Vec<Vec<f64>>,
}

impl Rotors {
    /// From the recorded actions of a Crazyflie: `pwm = 22000·a`,
    /// `T = a·p² + b·p + c` with `p = clamp(pwm, 0, pwm_max)` (see `crazyflie_model`).
    pub fn crazyflie(actions: &[Vec<f64>], coefficients: Coefficients) -> Self {
        let k = CrazyflieParams::with_coefficients(coefficients).thrust;
        let thrust = |pwm: f64| {
            let p = pwm.clamp(0.0, k.pwm_max);
            k.a * (p * p) + k.b * p + k.c
        };
        let command: Vec<Vec<f64>> = actions
            .iter()
            .map(|a| a.iter().map(|&a| a * PWM_PER_ACTION).collect())
            .collect();
        Rotors {
            command_name: "PWM",
            command_max: k.pwm_max,
            thrust_max: thrust(k.pwm_max),
            thrust: command
                .iter()
                .map(|row| row.iter().map(|&p| thrust(p)).collect())
                .collect(),
            command,
        }
    }

    /// From the recorded actions `[f_r, f_l]` of the tailsitter: thrust `clamp(f, f_min, f_max)`.
    pub fn tailsitter(actions: &[Vec<f64>], params: &VtolParams) -> Self {
        Rotors {
            command_name: "f [N]",
            command_max: params.f_max,
            thrust_max: params.f_max,
            // The two rotor thrusts (vtol3d's flap angles follow them in its actions).
            thrust: actions
                .iter()
                .map(|a| {
                    a.iter()
                        .take(2)
                        .map(|&f| f.clamp(params.f_min, params.f_max))
                        .collect()
                })
                .collect(),
            command: actions
                .iter()
                .map(|a| a.iter().take(2).copied().collect())
                .collect(),
        }
    }
}

/// One flight, as parallel arrays over its recorded instants.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Flight {
    /// Name in the legend.
    pub label: String,
    /// One line about where it comes from (controller, seed, env or file).
    pub description: String,
    /// A reference trajectory (drawn dashed).
    pub reference: bool,
    /// Index of its course in [`Scene::courses`].
    pub course: Option<usize>,
    /// How to draw it; without one the flight is a marker (no attitude) or takes the first
    /// flight's vehicle.
    pub vehicle: Option<Vehicle>,
    /// Why it ended (`success`, `crashed`, …), if known.
    pub end: Option<String>,
    /// t at which every target was reached \[s\].
    pub completion_time: Option<f64>,
    /// Time \[s\], strictly increasing.
    pub t: Vec<f64>,
    /// Position in W \[m\].
    pub x_w: Vec<[f64; 3]>,
    /// Attitude, `R_W` row by row (its columns are the body axes in W).
    pub r_w: Option<Vec<[f64; 9]>>,
    /// Speed \[m/s\].
    pub speed: Vec<f64>,
    /// Body rate in B \[rad/s\].
    pub omega_b: Option<Vec<[f64; 3]>>,
    /// Rotor commands and thrusts.
    pub rotors: Option<Rotors>,
    /// The tailsitter's flap angles `[δ_r, δ_l]` \[rad\] applied from each instant, clamped to
    /// the model's range (vtol3d; vtol2d's flaps stay at 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flaps: Option<Vec<[f64; 2]>>,
    /// Progress along the path \[m\].
    pub progress: Option<Vec<f64>>,
    /// Targets reached so far (start included).
    pub reached: Option<Vec<usize>>,
    /// Sum of the rewards up to each instant.
    pub return_so_far: Option<Vec<f64>>,
}

/// Everything one page shows: courses (identical ones once) and flights.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Scene {
    /// The distinct courses of the flights.
    pub courses: Vec<Course>,
    /// The flights, in legend order.
    pub flights: Vec<Flight>,
}

impl Scene {
    /// Add a flight flown on `course` (the course is stored once if another flight shares it);
    /// a flight without its own vehicle takes the first one in the scene, if any.
    pub fn add(&mut self, mut flight: Flight, course: Option<Course>) {
        if let Some(c) = course {
            let i = match self.courses.iter().position(|d| *d == c) {
                Some(i) => i,
                None => {
                    self.courses.push(c);
                    self.courses.len() - 1
                }
            };
            flight.course = Some(i);
        }
        if flight.vehicle.is_none() && flight.r_w.is_some() {
            flight.vehicle = self.flights.iter().find_map(|f| f.vehicle.clone());
        }
        self.flights.push(flight);
    }

    /// The page: `viewer.html` with the style, the scene as JSON and the script filled in.
    /// Errors if the scene holds no flight.
    pub fn to_html(&self, title: &str) -> Result<String> {
        if self.flights.is_empty() {
            return Err(Error::invalid(
                "flights",
                0,
                "the viewer needs at least one flight",
            ));
        }
        let data = serde_json::to_string(self)
            .map_err(|e| Error::Other(format!("cannot serialise the scene: {e}")))?
            // Inside <script> only "</" (which could close it) and "<!--" need care; "<\/" is
            // the same string in JSON.
            .replace("</", "<\\/")
            .replace("<!--", "<\\u0021--");
        let title = html_escape(title);
        let mut out = String::with_capacity(TEMPLATE.len() + CSS.len() + JS.len() + data.len());
        let mut rest = TEMPLATE;
        for (marker, value) in [
            ("{{title}}", title.as_str()),
            ("{{css}}", CSS),
            ("{{data}}", data.as_str()),
            ("{{js}}", JS),
        ] {
            let (head, tail) = rest
                .split_once(marker)
                .ok_or_else(|| Error::Other(format!("viewer template lacks {marker}")))?;
            out.push_str(head);
            out.push_str(value);
            rest = tail;
        }
        out.push_str(rest);
        Ok(out)
    }
}

/// `&`, `<`, `>`, `"` as entities, for text and attribute values.
fn html_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// `x` to 6 significant digits (sub-millimetre on a course of tens of metres), which keeps a
/// page of ten 1 000-step flights at a few megabytes.
pub(crate) fn round6(x: f64) -> f64 {
    round_significant(x, 6)
}

/// `x` to `digits` significant digits (1 to 17; 17 gives `x` back).
pub(crate) fn round_significant(x: f64, digits: usize) -> f64 {
    format!("{x:.*e}", digits - 1).parse().unwrap_or(x)
}

/// Round a flight's times (strictly increasing, as read) for the page: to 6 significant digits
/// like every other number, or to the fewest digits beyond 6 that move no time by more than a
/// twentieth of the flight's shortest step, which keeps them strictly increasing and the steps
/// (and the speeds computed from them) within a tenth. A long flight needs more: from 1 000 s on,
/// 6 digits are 10 ms apart, from 10 000 s on 0.1 s, against a 25 ms step. At 17 digits every
/// time is kept exactly.
pub(crate) fn round_times(t: &mut [f64]) {
    let step = t.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
    let fits = |digits: usize| {
        t.iter()
            .all(|&x| (round_significant(x, digits) - x).abs() <= step / 20.0)
    };
    let digits = (6..17).find(|&d| fits(d)).unwrap_or(17);
    t.iter_mut().for_each(|x| *x = round_significant(*x, digits));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round6_keeps_six_significant_digits() {
        assert_eq!(round6(10.963225105931746), 10.9632);
        assert_eq!(round6(0.1 + 0.2), 0.3); // 0.30000000000000004
        assert_eq!(round6(-0.00012345678), -0.000123457);
        assert_eq!(round6(0.0), 0.0);
    }

    #[test]
    fn html_escape_escapes_markup() {
        assert_eq!(html_escape(r#"a<b>&"c""#), "a&lt;b&gt;&amp;&quot;c&quot;");
    }

    #[test]
    fn crazyflie_thrust_follows_the_motor_polynomial() {
        // Corrected set: a = 2.130295e-11, b = 1.032633e-6, c = 5.48456e-4.
        // a = 1 → pwm 22000 → T = 2.130295e-11·22000² + 1.032633e-6·22000 + 5.48456e-4
        //                      = 0.0103106278 + 0.022717926 + 0.000548456 = 0.0335770098 N.
        // a = −1 → pwm clamps to 0 → the floor c; a = 4 → pwm clamps to 65535.
        let r = Rotors::crazyflie(&[vec![1.0, -1.0, 4.0, 0.0]], Coefficients::Corrected);
        assert_eq!(r.command[0], vec![22000.0, -22000.0, 88000.0, 0.0]);
        approx::assert_relative_eq!(r.thrust[0][0], 0.0335770098, max_relative = 1e-9);
        assert_eq!(r.thrust[0][1], 5.48456e-4);
        assert_eq!(r.thrust[0][2], r.thrust_max);
        // 65535² · 2.130295e-11 + 65535 · 1.032633e-6 + 5.48456e-4 = 0.1597149 N (the README's
        // per-rotor 0.159715 N at PWM 65535).
        approx::assert_relative_eq!(r.thrust_max, 0.159715, max_relative = 1e-5);
    }
}
