//! Plots written as plain SVG.

pub mod line;
pub mod trajectory;
