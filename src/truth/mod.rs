//! The "real robot" of the bench (docs/DESIGN.md §4): a rapier3d-f64 multibody that
//! settles under gravity with compliant gears, backlash and stick-slip. It
//! never calls the calibration model to decide where it is.

pub(crate) mod equilibrium;
pub mod sampler;
pub mod sim;
