//! One fit of a model to identification poses: registration of the measuring
//! frame and the measured points (the *before* model), then identification of
//! the selected groups with the statistically supported rank
//! ([`crate::identify::model_choice::significance`]). Shared by `calibrate`, the
//! cross-validation and the outlier refits.

use crate::error::Result;
use crate::identify::model_choice::map::{MapFit, fit_map};
use crate::identify::model_choice::significance::{
    Significance, SupportedFit, ToleranceSize, fit_supported,
};
use crate::identify::solve::gauss_newton::{GnOptions, GnResult, identify};
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::identify::solve::registration::register;
use crate::model::KinematicModel;
use crate::model::params::GroupSet;

/// A registered and identified model.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The model with its registered measuring frame.
    pub model: KinematicModel,
    /// Registration only (nominal geometry, base frame and points fitted).
    pub before: GnResult,
    /// The identification of the selected groups.
    pub supported: SupportedFit,
    /// The selected (free) parameters.
    pub free: Vec<usize>,
    /// Wall time of the registration ([`register_before`]), ms.
    pub registration_ms: f64,
    /// Wall time of the identification (rank analysis, iterations,
    /// significance refits), ms.
    pub identification_ms: f64,
}

impl Fit {
    /// Identified parameter vector.
    pub fn p(&self) -> &[f64] {
        &self.supported.gn.p
    }
    /// Parameter vector of the before model.
    pub fn p_before(&self) -> &[f64] {
        &self.before.p
    }
}

/// The before model of `ident`: `model` with its registered measuring frame,
/// and the registration fit (base frame and measured points only).
pub fn register_before(
    model: &KinematicModel,
    ident: &[Observation],
    gn: &GnOptions,
) -> Result<(KinematicModel, GnResult)> {
    let mut model = model.clone();
    let mut p = model.params.nominal();
    register(&mut model, &mut p, ident)?;
    let reg = model.params.registration();
    let before = identify(&CalibrationProblem::new(&model, ident), &p, &reg, gn)?;
    Ok((model, before))
}

/// Registers `model` on `ident` and identifies `groups` on it.
pub fn fit(
    model: &KinematicModel,
    ident: &[Observation],
    groups: GroupSet,
    gn: &GnOptions,
    sig: &Significance,
) -> Result<Fit> {
    fit_free(model, ident, &model.params.selected(groups), gn, sig)
}

/// [`fit_free`] with the prior-informed identification
/// (`crate::identify::model_choice::map`) in place of the significance rule.
pub fn fit_free_map(
    model: &KinematicModel,
    ident: &[Observation],
    free: &[usize],
    gn: &GnOptions,
    plausible: &ToleranceSize,
) -> Result<(Fit, MapFit)> {
    let t0 = std::time::Instant::now();
    let (model, before) = register_before(model, ident, gn)?;
    let t1 = std::time::Instant::now();
    let pi = CalibrationProblem::new(&model, ident);
    let map = fit_map(&pi, &before.p, free, &model.params.params, gn, plausible)?;
    let supported = SupportedFit {
        rank_analysis_ms: map.gn.rank_analysis_ms,
        gn: map.gn.clone(),
        sigma: map.sigma,
        sigma_estimated: true,
        not_significant: Vec::new(),
        free: free.to_vec(),
        fits: map.iterations,
    };
    Ok((
        Fit {
            model,
            before,
            supported,
            free: free.to_vec(),
            registration_ms: (t1 - t0).as_secs_f64() * 1e3,
            identification_ms: t1.elapsed().as_secs_f64() * 1e3,
        },
        map,
    ))
}

/// Registers `model` on `ident` and identifies the parameters `free` (which
/// include the registration parameters) on it.
pub fn fit_free(
    model: &KinematicModel,
    ident: &[Observation],
    free: &[usize],
    gn: &GnOptions,
    sig: &Significance,
) -> Result<Fit> {
    let t0 = std::time::Instant::now();
    let (model, before) = register_before(model, ident, gn)?;
    let t1 = std::time::Instant::now();
    let free = free.to_vec();
    let pi = CalibrationProblem::new(&model, ident);
    let supported = fit_supported(&pi, &before.p, &free, &model.params.params, gn, sig)?;
    Ok(Fit {
        model,
        before,
        supported,
        free,
        registration_ms: (t1 - t0).as_secs_f64() * 1e3,
        identification_ms: t1.elapsed().as_secs_f64() * 1e3,
    })
}
