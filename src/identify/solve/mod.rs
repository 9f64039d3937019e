//! The least-squares machinery of identification (docs/DESIGN.md §3): the
//! calibration problem and its Jacobian, HFTI, the line-search
//! Gauss–Newton, registration, one fit, observability indices and the
//! structurally dependent joint offsets.

pub mod dependent_offsets;
pub mod fit;
pub mod gauss_newton;
pub mod hfti;
pub(crate) mod observability;
pub mod problem;
pub mod registration;
