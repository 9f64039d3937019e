//! How much model the data support (docs/DESIGN.md §3.1–3.3): the
//! statistically supported rank, prior-informed identification and its
//! evidence, the evidence's choice among group codes, cross-validation, and
//! the choice of approach-direction (lost-motion) terms.

pub mod approach;
pub mod cross_validation;
pub(crate) mod evidence_choice;
pub(crate) mod map;
pub(crate) mod policy;
pub mod significance;
