//! The study (`bench study`): which parameters a scenario can identify, how
//! many poses and how good a measuring system it needs, and what the spread
//! of identified parameters says about the robot (the seed paper's §5.2).

pub mod absorption;
pub(crate) mod data;
pub(crate) mod identifiability;
pub(crate) mod plan_sensitivity;
pub mod run;
pub mod spread;
pub(crate) mod sweeps;
