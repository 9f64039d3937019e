//! Pose planning (DESIGN §3): choosing the identification poses.

pub mod candidates;
pub mod select;
