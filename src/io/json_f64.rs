//! f64 values that survive JSON bit for bit, non-finite ones included (checkpoint metadata: the
//! saved episodes of `env::waypoint_env` and the run bookkeeping of `trainer::run`; the `expected`
//! values of case files, docs/cases.md).

use serde::{Deserialize, Serialize};

/// The JSON string that stands for a non-finite f64: `"NaN"`, `"inf"` or `"-inf"`; `None` for a
/// finite value, which is written as a plain number.
pub(crate) fn non_finite_name(x: f64) -> Option<&'static str> {
    match x {
        v if v.is_finite() => None,
        v if v.is_nan() => Some("NaN"),
        v if v > 0.0 => Some("inf"),
        _ => Some("-inf"),
    }
}

/// The non-finite f64 that `s` names (the inverse of [`non_finite_name`], exact spelling), if any.
pub(crate) fn non_finite_from_name(s: &str) -> Option<f64> {
    match s {
        "NaN" => Some(f64::NAN),
        "inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        _ => None,
    }
}

/// An f64 that goes through JSON bit for bit: a finite value is a plain number (serde_json's
/// `float_roundtrip` parses it back exactly, `-0.0` included), NaN and ±∞, which JSON cannot
/// hold, are the strings `"NaN"`, `"inf"`, `"-inf"` (a NaN's payload is not kept; nothing reads it).
/// `null`, which is what serde_json writes for a plain non-finite f64, reads back as NaN.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Num(pub(crate) f64);

impl Serialize for Num {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match non_finite_name(self.0) {
            None => s.serialize_f64(self.0),
            Some(name) => s.serialize_str(name),
        }
    }
}

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Visit;
        impl serde::de::Visitor<'_> for Visit {
            type Value = Num;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number, null or one of \"NaN\", \"inf\", \"-inf\"")
            }
            fn visit_unit<E: serde::de::Error>(self) -> std::result::Result<Num, E> {
                Ok(Num(f64::NAN))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<Num, E> {
                Ok(Num(v))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<Num, E> {
                non_finite_from_name(v)
                    .map(Num)
                    .ok_or_else(|| E::invalid_value(serde::de::Unexpected::Str(v), &self))
            }
        }
        d.deserialize_any(Visit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_survive_json_bit_for_bit_nan_and_infinities_included() {
        let v = [
            0.1,
            -0.0,
            1.0 / 3.0,
            5e-324,
            f64::MAX,
            -2.5e-310,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let nums: Vec<Num> = v.iter().map(|&x| Num(x)).collect();
        let text = serde_json::to_string(&nums).unwrap();
        let back: Vec<Num> = serde_json::from_str(&text).unwrap();
        for (a, b) in v.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.0.to_bits(), "{a} through {text}");
        }
        let nan: Num = serde_json::from_str(&serde_json::to_string(&Num(f64::NAN)).unwrap()).unwrap();
        assert!(nan.0.is_nan());
        assert!(serde_json::from_str::<Num>("\"nan\"").is_err());
        assert_eq!(serde_json::from_str::<Num>("3").unwrap().0, 3.0);
        assert!(serde_json::from_str::<Num>("null").unwrap().0.is_nan());
    }
}
