//! The selection policy applied: which groups and significance factor a
//! fit uses under `rank`, `significance`, `cv` or `map`, and why
//! (the report's `selection`).

use crate::error::Result;
use crate::identify::model_choice::cross_validation::{CvOptions, Selection, cross_validate};
use crate::identify::model_choice::significance::Significance;
use crate::identify::options::{CalibrateOptions, Select};
use crate::identify::solve::problem::Observation;
use crate::model::KinematicModel;
use crate::model::params::GroupSet;

/// The final model: which groups, which significance factor, and why.
pub(crate) fn choose(
    model: &KinematicModel,
    ident: &[Observation],
    opts: &CalibrateOptions,
) -> Result<(GroupSet, Significance, Selection)> {
    let sig = opts.significance;
    Ok(match opts.select {
        Select::Rank => (
            opts.groups,
            opts.supported_significance(),
            Selection {
                method: "rank".into(),
                chosen: format!("{} k=0", opts.groups.code()),
                reason: format!(
                    "numerical rank: every selected parameter whose |R_jj| exceeds {} µm per scale unit",
                    opts.gn.rank_tolerance
                ),
                candidates: Vec::new(),
                evidence: Vec::new(),
            },
        ),
        Select::Significance => (
            opts.groups,
            sig,
            Selection {
                method: "significance".into(),
                chosen: format!("{} k={}", opts.groups.code(), sig.k),
                reason: format!(
                    "statistically supported rank: a parameter is kept if a tolerance-sized error of it (angle {:.3}°, length {:.1} mm) moves the residuals by at least k = {} times the noise, |R_jj| δ ≥ k σ",
                    sig.tolerance.angle.to_degrees(),
                    sig.tolerance.length * 1e3,
                    sig.k
                ),
                candidates: Vec::new(),
                evidence: Vec::new(),
            },
        ),
        Select::Map => (
            opts.groups,
            Significance { k: 0.0, ..sig },
            Selection {
                method: "map".into(),
                chosen: format!("{} map", opts.groups.code()),
                reason: "prior-informed identification: every identifiable parameter has a prior of standard deviation δ/√α on its correction (δ its plausible size), registration flat; α and the noise from the evidence of the identification data".into(),
                candidates: Vec::new(),
                evidence: Vec::new(),
            },
        ),
        Select::Cv => {
            let cv = CvOptions {
                folds: opts.folds,
                seed: opts.cv_seed,
                groups: if opts.cv_groups.is_empty() {
                    vec![opts.groups]
                } else {
                    opts.cv_groups.clone()
                },
                k_grid: opts.k_grid.clone(),
            };
            let (c, s) = cross_validate(model, ident, &opts.gn, &sig, &cv)?;
            (c.groups, Significance { k: c.k, ..sig }, s)
        }
    })
}
