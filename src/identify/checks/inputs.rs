//! The checks of a calibration's input before any fit: finite joint values
//! and points, enough poses and residuals for the parameters.

use crate::error::{Error, Result};
use crate::identify::solve::problem::{Observation, residual_count};
use crate::model::KinematicModel;
use crate::model::params::GroupSet;

/// Checks that every observation has the model's joint and point counts.
pub(crate) fn check_obs(model: &KinematicModel, obs: &[Observation], what: &str) -> Result<()> {
    for o in obs {
        if o.q.len() != model.chain.dof() || o.points.len() != model.chain.tools.len() {
            return Err(Error::Identification(format!(
                "{what} pose at line {}: {} joints and {} points, the model has {} and {}",
                o.line,
                o.q.len(),
                o.points.len(),
                model.chain.dof(),
                model.chain.tools.len()
            )));
        }
        if o.q.iter().any(|v| !v.is_finite())
            || o.points
                .iter()
                .flatten()
                .any(|p| !p.coords.iter().all(|v| v.is_finite()))
        {
            return Err(Error::Identification(format!(
                "{what} pose at line {}: values are not finite",
                o.line
            )));
        }
    }
    Ok(())
}

/// Poses of the model's shape, finite, and at least as many residuals as
/// parameters.
pub(crate) fn check_inputs(
    model: &KinematicModel,
    ident: &[Observation],
    verif: &[Observation],
    groups: GroupSet,
) -> Result<()> {
    check_obs(model, ident, "identification")?;
    check_obs(model, verif, "verification")?;
    if ident.is_empty() {
        return Err(Error::Identification("no identification poses".into()));
    }
    let free = model.params.selected(groups);
    let rows = residual_count(ident);
    if rows < free.len() {
        return Err(Error::Identification(format!(
            "{rows} residuals ({}) for {} parameters: at least as many residuals as parameters are needed",
            match rows / 3 {
                1 => "1 measured point".to_string(),
                n => format!("{n} measured points"),
            },
            free.len()
        )));
    }
    Ok(())
}
