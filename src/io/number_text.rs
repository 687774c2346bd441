//! Numbers as text: the exact form of CSV cells and a short form for the console.
//!
//! Rust's `{}` for f64 writes the shortest digits that parse back to the same value, but never
//! an exponent, so `-1.239e-18` comes out as `-0.000000000000000001239`. [`num`] keeps the
//! shortest round-trip digits and switches to exponent notation for very small and very large
//! magnitudes, the rule of Python's `repr`: positional when the decimal exponent `e` of the
//! value (`x = d.ddd·10^e`) is in `-5 ≤ e < 16`, else `d.ddde±X` (Rust's `{:e}` form, e.g.
//! `1.5e-7`, `2e16`). Every output parses back bit for bit with Rust's `str::parse::<f64>`,
//! Python's `float` and pandas.

/// A CSV number: shortest round-trip digits, an exponent outside `1e-5 ≤ |x| < 1e16`; `NaN`,
/// `inf`, `-inf` for non-finite values and `-0` for negative zero (so `parse(num(x))` has the
/// bits of `x` for every non-NaN `x`).
///
/// ```
/// use flyonic::io::number_text::num;
/// assert_eq!(num(-1.239e-18), "-1.239e-18");
/// assert_eq!(num(0.5), "0.5");
/// assert_eq!(num(123456.789), "123456.789");
/// assert_eq!(num(1e16), "1e16");
/// assert_eq!(num(f64::NAN), "NaN");
/// ```
pub fn num(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x == 0.0 || x.is_infinite() {
        // "0", "-0", "inf", "-inf".
        return format!("{x}");
    }
    let sci = format!("{x:e}");
    let exp: i32 = sci
        .rsplit_once('e')
        .and_then(|(_, e)| e.parse().ok())
        .unwrap_or(0);
    if (-5..16).contains(&exp) {
        format!("{x}")
    } else {
        sci
    }
}

/// A console number with `decimals` digits after the point, or `–` (en dash) when `x` is NaN
/// (an evaluation without a successful flight has no velocity or completion time).
pub fn console(x: f64, decimals: usize) -> String {
    if x.is_nan() {
        "–".into()
    } else {
        format!("{x:.decimals$}")
    }
}

/// A rate for the console with about three significant digits and a k/M suffix: `0.52`, `8.3`,
/// `412`, `12.3k`, `4.56M` (steps/s, transitions/s); `–` for NaN.
pub fn rate(x: f64) -> String {
    let a = x.abs();
    if x.is_nan() {
        "–".into()
    } else if a >= 1e6 {
        format!("{:.2}M", x / 1e6)
    } else if a >= 1e4 {
        format!("{:.1}k", x / 1e3)
    } else if a >= 100.0 {
        format!("{x:.0}")
    } else if a >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.2}")
    }
}
