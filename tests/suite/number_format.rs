//! `flyonic::io::number_text`: CSV numbers round-trip bit for bit and use an exponent only for very small
//! and very large magnitudes; console numbers show `–` for NaN.

use flyonic::io::number_text::{console, num, rate};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The decimal exponent `e` of `x = d.ddd·10^e` of the shortest round-trip digits, from the
/// standard library's `{:e}` (the positional/exponent switch is what is tested here).
fn decimal_exponent(x: f64) -> i32 {
    let sci = format!("{x:e}");
    sci.split_once('e').unwrap().1.parse().unwrap()
}

#[test]
fn expected_forms() {
    for (x, s) in [
        (-1.239e-18, "-1.239e-18"),
        (0.5, "0.5"),
        (123456.789, "123456.789"),
        (0.1 + 0.2, "0.30000000000000004"),
        (1.0, "1"),
        (-3.0, "-3"),
        (1e-5, "0.00001"),
        (9.99e-6, "9.99e-6"),
        (1e15, "1000000000000000"),
        (9999999999999998.0, "9999999999999998"),
        (1e16, "1e16"),
        (2.5e300, "2.5e300"),
        (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
        (5e-324, "5e-324"),
        (f64::MAX, "1.7976931348623157e308"),
        (0.0, "0"),
        (-0.0, "-0"),
        (f64::INFINITY, "inf"),
        (f64::NEG_INFINITY, "-inf"),
        (f64::NAN, "NaN"),
    ] {
        assert_eq!(num(x), s, "{x:?}");
    }
}

#[test]
fn random_values_round_trip_bitwise_in_the_expected_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let mut exponent_forms = 0;
    for k in 0..200_000 {
        // Half of the draws: uniformly random bit patterns (every magnitude); half: values of
        // typical metric sizes (1e-8 … 1e8) with random digits.
        let x = if k % 2 == 0 {
            f64::from_bits(rng.random::<u64>())
        } else {
            let m: f64 = rng.random_range(-1.0..1.0);
            m * 10f64.powi(rng.random_range(-8..=8))
        };
        let s = num(x);
        let back: f64 = s.parse().unwrap_or_else(|e| panic!("{s}: {e}"));
        if x.is_nan() {
            assert!(back.is_nan() && s == "NaN");
            continue;
        }
        assert_eq!(back.to_bits(), x.to_bits(), "{x:?} → {s}");
        if x == 0.0 || x.is_infinite() {
            continue;
        }
        let e = decimal_exponent(x);
        if (-5..16).contains(&e) {
            // Positional: exactly Rust's shortest round-trip `{}`.
            assert!(!s.contains('e'), "{x:?} → {s}");
            assert_eq!(s, format!("{x}"));
        } else {
            exponent_forms += 1;
            // Exponent: the same shortest digits as Rust's `{:e}`, exponent e.
            let (mantissa, exp) = s.split_once('e').unwrap();
            assert_eq!(exp.parse::<i32>().unwrap(), e, "{s}");
            let m: f64 = mantissa.parse().unwrap();
            assert!((1.0..10.0).contains(&m.abs()), "{s}");
            assert_eq!(s, format!("{x:e}"));
        }
        // Never more significant digits than needed: 17 at most.
        let sig = s
            .split('e')
            .next()
            .unwrap()
            .chars()
            .filter(char::is_ascii_digit)
            .collect::<String>();
        assert!(
            sig.trim_start_matches('0').trim_end_matches('0').len() <= 17,
            "{s}"
        );
    }
    assert!(exponent_forms > 50_000, "{exponent_forms}");
}

#[test]
fn console_numbers() {
    assert_eq!(console(f64::NAN, 2), "–");
    assert_eq!(console(1.23456, 2), "1.23");
    assert_eq!(rate(f64::NAN), "–");
    assert_eq!(rate(0.523), "0.52");
    assert_eq!(rate(8.345), "8.35");
    assert_eq!(rate(41.26), "41.3");
    assert_eq!(rate(412.6), "413");
    assert_eq!(rate(12_345.0), "12.3k");
    assert_eq!(rate(4_560_000.0), "4.56M");
}
