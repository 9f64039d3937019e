//! What stops or qualifies a fit (docs/DESIGN.md §3.4): the plausibility of
//! the corrections and of the data's scale, the report's warnings and their
//! builders, gross errors, steps in the data, residual diagnostics and the
//! noise population.

pub(crate) mod diagnostics;
pub(crate) mod fit_warnings;
pub(crate) mod inputs;
pub mod outliers;
pub(crate) mod plausibility;
pub(crate) mod population;
pub(crate) mod step;
pub(crate) mod warnings;
