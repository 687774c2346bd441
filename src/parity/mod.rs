//! Parity with the original Julia Flyonic: the JSON case format and its replay ([`cases`]) and the
//! jlrs bridge that evaluates the same cases in Julia (`julia`, feature `julia`).

pub mod cases;
#[cfg(feature = "julia")]
pub mod julia;
