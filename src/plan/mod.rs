//! Pose planning (docs/DESIGN.md §3): candidate configurations, D-optimal selection,
//! the pose sets of a scenario, and the cache of selections.

pub mod cache;
pub(crate) mod candidates;
pub mod clearance;
pub(crate) mod d_optimal;
pub mod measurement;
pub mod preflight;
pub mod route;
pub mod sets;
pub mod spec;
