//! Identification (docs/DESIGN.md §3), by concept:
//!
//! - [`solve`]: the least-squares machinery — the calibration problem and
//!   its Jacobian, HFTI, the line-search Gauss–Newton, registration of the
//!   measuring frame, one fit, observability and the structurally dependent
//!   offsets;
//! - [`model_choice`]: how much model the data support — statistically
//!   supported rank (significance), prior-informed identification and the
//!   evidence (MAP), the evidence's choice of groups, cross-validation, the
//!   approach-direction terms;
//! - [`checks`]: what stops or qualifies a fit — plausibility of the
//!   corrections, warnings and their builders, gross errors, steps in the
//!   data, residual diagnostics, the noise population;
//! - the procedures over them: [`pipeline`] (one calibration), [`sessions`]
//!   (one robot, several measuring sessions), [`verify`] (another day's
//!   check), and what they report ([`report`], `stats`).

pub mod checks;
pub mod model_choice;
pub mod options;
pub mod pipeline;
pub mod report;
pub(crate) mod report_parts;
pub mod sessions;
pub mod solve;
pub(crate) mod stats;
pub mod verify;
