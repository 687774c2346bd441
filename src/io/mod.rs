//! Files and text at the crate's edge: atomic writes ([`atomic`]), numbers as text
//! ([`number_text`]) and f64 values that survive JSON bit for bit (`json_f64`).

pub mod atomic;
pub(crate) mod json_f64;
pub mod number_text;

pub use atomic::{write_all_atomic, write_atomic};
