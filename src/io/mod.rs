//! Files and text at the crate's edge: atomic writes ([`atomic`]), config files read with a
//! bound ([`config_text`]), numbers as text ([`number_text`]) and f64 values that survive JSON bit
//! for bit (`json_f64`).

pub mod atomic;
pub mod config_text;
pub(crate) mod json_f64;
pub mod number_text;

pub use atomic::{write_all_atomic, write_atomic};
pub use config_text::{read_config_text, MAX_CONFIG_BYTES};
