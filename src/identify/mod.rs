//! Identification (DESIGN §3): HFTI, line-search Gauss–Newton, registration,
//! and the identification report.

pub mod gauss_newton;
pub mod hfti;
pub mod observability;
pub mod problem;
pub mod registration;
pub mod report;
pub mod stats;
