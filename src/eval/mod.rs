//! Evaluating a controller: the paper's protocol on a seeded test set ([`protocol`]), a trained
//! policy as a controller ([`policy_controller`]), the robustness report ([`robustness`]) and
//! split times against a reference lap ([`splits`]), held-out course sets ([`course_sets`]).

pub mod course_sets;
pub mod policy_controller;
pub mod protocol;
pub mod robustness;
pub mod splits;

pub use policy_controller::PolicyController;
