//! Pose planning (DESIGN §3): candidate configurations, D-optimal selection,
//! and the pose sets of a scenario.

pub mod candidates;
pub mod select;
pub mod sets;
