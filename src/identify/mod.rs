//! Identification (docs/DESIGN.md §3): HFTI, line-search Gauss–Newton, registration,
//! and the identification report.

pub mod approach;
pub mod diagnostics;
pub mod evidence_choice;
pub mod fit;
pub mod gauss_newton;
pub mod hfti;
pub mod map;
pub mod observability;
pub mod outliers;
pub mod pipeline;
pub mod plausibility;
pub mod population;
pub mod problem;
pub mod registration;
pub mod report;
pub mod select;
pub mod sessions;
pub mod significance;
pub mod stats;
pub mod step;
pub mod verify;
pub mod warnings;
