//! The two evaluations of Rodrigues' coefficients `a = sin n / n`, `b = (1 − cos n)/n²` in
//! `rigid_body_simple` (`RotationCoefficients`): the default series against 50-digit values, the
//! quotient against the original's expression bit for bit, and the two against each other through
//! whole integrator steps.

use flyonic::sim::integrate::{
    rigid_body_simple, rodrigues_coefficients, RigidBodyState, RotationCoefficients, SimpleOptions,
};
use flyonic::sim::model::Wrench;
use flyonic::sim::params::CrazyflieParams;
use flyonic::sim::rotation::{rot_x, rot_y, rot_z};
use flyonic::Vec3;
use rand::{Rng, SeedableRng};
use std::f64::consts::FRAC_PI_4;

use RotationCoefficients::{Quotient, Series};

/// Distance from `got` to `want` in units of the last place of `want` (the smaller spacing
/// where `want` is a power of two).
fn ulps(got: f64, want: f64) -> f64 {
    let w = want.abs();
    let up = f64::from_bits(w.to_bits() + 1) - w;
    let down = w - f64::from_bits(w.to_bits() - 1);
    (got - want).abs() / up.min(down)
}

/// `(z, sin √z / √z, (1 − cos √z)/z)`: the exact f64 `z` and the two functions to 25 digits,
/// computed with mpmath 1.3.0 at 50 significant digits (`mp.sin(n)/n`, `(1 − mp.cos(n))/z`,
/// `n = mp.sqrt(z)`); the last `z` is `(π/4)²` in f64, the series' upper end. The digits are kept
/// as mpmath printed them; the compiler rounds each to the nearest f64.
#[allow(clippy::excessive_precision)]
const MPMATH: [(f64, f64, f64); 23] = [
    (1e-20, 0.9999999999999999999983333, 0.4999999999999999999995833),
    (1e-16, 0.9999999999999999833333333, 0.4999999999999999958333333),
    (3.7e-13, 0.9999999999999383333333333, 0.4999999999999845833333333),
    (1e-10, 0.9999999999833333333334167, 0.4999999999958333333333472),
    (2.5e-08, 0.9999999958333333385416669, 0.4999999989583333342013889),
    (1e-06, 0.9999998333333416666664758, 0.4999999583333347222221993),
    (6.25e-06, 0.9999989583336588541181762, 0.499999739583387586799488),
    (0.0001, 0.9999833334166664682534451, 0.4999958333472221974204628),
    (0.00033, 0.9999450009074928696758385, 0.4999862501512491087087004),
    (0.001, 0.9998333416664682567204917, 0.4999583347221974209096244),
    (0.004, 0.9993334666539689593961012, 0.4998333555539683245093849),
    (0.01, 0.9983341664682815230334822, 0.4995834721974233904351334),
    (0.0256, 0.9957387913390372704927016, 0.4989342431395723030367627),
    (0.05, 0.9916874752156281961921633, 0.4979201357904121563072493),
    (0.1, 0.9834164685292910847222863, 0.4958471974481713743381277),
    (0.15, 0.9751868317503315772075982, 0.4937811664339933836472416),
    (0.2, 0.966998417099577365760351, 0.4917220242497735939438588),
    (0.3, 0.9507446651178117103606549, 0.4876243325842210145221409),
    (0.4, 0.9346540385448284013150121, 0.4835539752873110812215541),
    (0.5, 0.9187253698655684377842315, 0.4795108058487396974929056),
    (0.55, 0.9108214066642626272362974, 0.477499370970051676571422),
    (0.6, 0.9029574980594192028986586, 0.4754946784096247537578083),
    (
        0.6168502750680849,
        0.900316316157106075687739,
        0.4748206017758918189358727,
    ),
];

#[test]
fn series_is_within_one_ulp_of_50_digit_values() {
    assert_eq!(MPMATH[22].0, FRAC_PI_4 * FRAC_PI_4);
    for (z, a_ref, b_ref) in MPMATH {
        let (a, b) = rodrigues_coefficients(z, Series);
        // The reference is the f64 nearest to the exact value, and the series is within 0.65 ulp
        // of the exact value, so at most one ulp from the reference.
        assert!(ulps(a, a_ref) <= 1.0, "z = {z:e}: a = {a:e}, want {a_ref:e}");
        assert!(ulps(b, b_ref) <= 1.0, "z = {z:e}: b = {b:e}, want {b_ref:e}");
    }
}

#[test]
fn quotient_is_the_original_expression_bit_for_bit() {
    // `n = ‖Ω‖`, `sin n / n` and `(1 − cos n)/(n·n)` with msun's sin and cos, as written in the
    // original and as builds before the series computed every step.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for _ in 0..100_000 {
        let n: f64 = 10f64.powf(rng.random_range(-10.0..0.5));
        let z = n * n;
        let root = z.sqrt();
        let (s, c) = libm::sincos(root);
        let want = (s / root, (1.0 - c) / (root * root));
        let got = rodrigues_coefficients(z, Quotient);
        assert_eq!(
            (got.0.to_bits(), got.1.to_bits()),
            (want.0.to_bits(), want.1.to_bits()),
            "z = {z:e}"
        );
    }
}

#[test]
fn quotient_loses_the_second_order_term_at_tiny_angles_and_series_keeps_it() {
    // n = 1e-9 < 2⁻²⁷·√2: cos n rounds to 1, so the original's (1 − cos n)/n² is exactly 0; the
    // series gives the limit 1/2. Both give sin n / n = 1 (the exact value is 1 − n²/6).
    let z = 1e-18;
    assert_eq!(rodrigues_coefficients(z, Quotient), (1.0, 0.0));
    assert_eq!(rodrigues_coefficients(z, Series), (1.0, 0.5));
    // At n = 0.01 the quotient's b is off by 2.9e-13 relative, ~2 600 ulp (cancellation); the
    // series' by < 1 ulp.
    let (_, b_q) = rodrigues_coefficients(1e-4, Quotient);
    let (_, b_s) = rodrigues_coefficients(1e-4, Series);
    let b_ref = MPMATH[7].2; // z = 1e-4
    assert!(ulps(b_s, b_ref) <= 1.0);
    assert!(ulps(b_q, b_ref) > 1000.0, "quotient b = {b_q:e}");
}

#[test]
fn series_hands_over_to_the_quotient_above_pi_over_4() {
    let edge = FRAC_PI_4 * FRAC_PI_4;
    let above = f64::from_bits(edge.to_bits() + 1);
    // Above the edge both evaluations are the quotient; at the edge they agree to a few ulp.
    assert_eq!(
        rodrigues_coefficients(above, Series),
        rodrigues_coefficients(above, Quotient)
    );
    let (a_s, b_s) = rodrigues_coefficients(edge, Series);
    let (a_q, b_q) = rodrigues_coefficients(edge, Quotient);
    assert!(
        ulps(a_s, a_q) <= 2.0 && ulps(b_s, b_q) <= 4.0,
        "{a_s} {a_q} {b_s} {b_q}"
    );
    // Large angles (a full turn in one step) stay finite and exact to round-off: n = 2π.
    let n = 2.0 * std::f64::consts::PI;
    let (a, b) = rodrigues_coefficients(n * n, Series);
    assert!(a.abs() < 1e-15 && b.abs() < 1e-15, "a = {a:e}, b = {b:e}");
}

/// Whole `rigid_body_simple` steps from random states with body rates up to 40 rad/s (so both
/// sides of the series' range are hit): position, rates and time are identical, the attitude and
/// the body velocity (formed with the new attitude) agree to a few ulp.
#[test]
fn a_step_with_either_evaluation_agrees_to_round_off() {
    let p = CrazyflieParams::crazyflie();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let mut sym = |r: f64| rng.random_range(-r..r);
    let (mut max_r, mut max_v) = (0.0f64, 0.0f64);
    for _ in 0..20_000 {
        let r_w = rot_z(sym(3.2)) * rot_y(sym(1.6)) * rot_x(sym(3.2));
        let s = RigidBodyState {
            x_w: Vec3::new(sym(5.0), sym(5.0), sym(5.0)),
            v_b: Vec3::new(sym(10.0), sym(10.0), sym(10.0)),
            r_w,
            omega_b: Vec3::new(sym(40.0), sym(40.0), sym(40.0)),
            t: 0.0,
        };
        let w = Wrench {
            torque_b: Vec3::new(sym(1e-4), sym(1e-4), sym(1e-5)),
            force_b: Vec3::new(0.0, 0.0, sym(0.6).abs()),
        };
        let step = |how| {
            let opt = SimpleOptions {
                rotation_coefficients: how,
                ..SimpleOptions::default()
            };
            rigid_body_simple(&w, &s, 0.025, &p.body, &opt)
        };
        let (a, b) = (step(Series), step(Quotient));
        assert_eq!((a.x_w, a.omega_b, a.t), (b.x_w, b.omega_b, b.t));
        max_r = max_r.max((a.r_w - b.r_w).amax());
        max_v = max_v.max((a.v_b - b.v_b).amax());
    }
    // Measured: 3.3e-16 and 3.6e-15, 1.5 ulp of 1 and 1 ulp of the largest v_B (~17 m/s).
    assert!(max_r > 0.0 && max_r <= 5e-16, "max |ΔR1| = {max_r:e}");
    assert!(max_v <= 1e-14, "max |Δv_B1| = {max_v:e}");
}
