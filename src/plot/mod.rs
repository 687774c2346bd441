//! Plots written as plain SVG.

pub mod trajectory;
