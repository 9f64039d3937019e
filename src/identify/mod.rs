//! Identification (docs/DESIGN.md §3): HFTI, line-search Gauss–Newton, registration,
//! and the identification report.

pub mod approach;
pub mod dependent_offsets;
pub(crate) mod diagnostics;
pub(crate) mod evidence_choice;
pub mod fit;
pub mod gauss_newton;
pub mod hfti;
pub(crate) mod map;
pub(crate) mod observability;
pub mod outliers;
pub mod pipeline;
pub(crate) mod plausibility;
pub(crate) mod population;
pub mod problem;
pub mod registration;
pub mod report;
pub mod select;
pub mod sessions;
pub mod significance;
pub(crate) mod stats;
pub(crate) mod step;
pub mod verify;
pub(crate) mod warnings;
