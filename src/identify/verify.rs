//! Verification on another day (`bench verify`): a calibrated robot (its
//! full model, `calibrated.toml`, every group included) measured anew. The
//! instrument and the markers were set up again, so the base frame and the
//! measured points are re-registered on the new data; nothing else is
//! fitted. The result says how well the calibration still predicts, against
//! the nominal robot registered the same way, and which joint offsets would
//! have had to move (the drift test).
//!
//! **Drift test.** For every joint `j`, its zero offset (`jN.theta`, or
//! `jN.d` for a prismatic joint) is identified together with the
//! registration, alone, on the new data: `Δ_j` with `σ(Δ_j) = σ̂ √[(J_sᵀJ_s)⁻¹]_jj`.
//! The joint of largest `|t_j| = |Δ_j| / σ(Δ_j)` is flagged when it exceeds
//! the two-sided Student-t quantile at a family-wise [`DRIFT_ALPHA`] over the
//! testable joints (Bonferroni; `ν` the residual degrees of freedom of that
//! fit), and the others are tested again beside it (forward selection), so
//! one drifted joint does not make its neighbours look drifted. A flagged
//! joint's zero has moved since the calibration (re-homing, a slipped encoder, a
//! collision) — "re-master joint 3 by +0.05°". An offset the registration
//! absorbs exactly — decided from the chain's structure
//! ([`crate::identify::solve::dependent_offsets`]: the first joint, and any joint
//! whose proximal joints all commute with it or stay, into the base frame;
//! the last, and any whose distal joints do, into the measured points) —
//! is not testable and is said so, with what absorbs it.

use crate::error::{Error, Result};
use crate::identify::checks::outliers::{OUTLIER_THRESHOLD, Outlier, flag, studentized, without};
use crate::identify::model_choice::significance::sigma_hat;
use crate::identify::report::BaseFrame;
use crate::identify::solve::dependent_offsets::{AbsorbedBy, absorbed_offset};
use crate::identify::solve::fit::register_before;
use crate::identify::solve::gauss_newton::{GnOptions, identify};
use crate::identify::solve::problem::{CalibrationProblem, Observation, residual_count};
use crate::identify::stats::ErrorStats;
use crate::model::KinematicModel;
use crate::model::params::TCP_SCALE;
use crate::model::polygon::JointKind;
use crate::student_t;
use serde::Serialize;

/// Family-wise false-alarm level of the drift test.
pub const DRIFT_ALPHA: f64 = 0.05;

/// One joint's drift test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Drift {
    /// Joint name.
    pub joint: String,
    /// The zero-offset parameter tested (`jN.theta` or `jN.d`).
    pub parameter: String,
    /// Whether the offset is identifiable beside the registration.
    pub testable: bool,
    /// What the re-registration absorbs it into exactly, by the chain's
    /// structure ([`crate::identify::solve::dependent_offsets`]): `base.*` (the
    /// base frame) or `tool.*` (the measured points); then not testable.
    pub absorbed_by: Option<String>,
    /// Change of the offset the new data ask for (rad or m).
    pub change: Option<f64>,
    /// Its standard deviation.
    pub std: Option<f64>,
    /// `change / std`.
    pub t: Option<f64>,
    /// Whether `|t|` exceeds the threshold.
    pub flagged: bool,
}

/// The result of a verification (`report.json` of `bench verify`).
#[derive(Debug, Clone, Serialize)]
pub struct VerifyReport {
    /// calbench version.
    pub version: String,
    /// Robot name.
    pub robot: String,
    /// The verification data (file).
    pub data: String,
    /// The calibrated model with base frame and points re-registered (mm).
    pub calibrated: ErrorStats,
    /// The nominal model registered the same way, when given (mm).
    pub nominal: Option<ErrorStats>,
    /// The re-registered measuring frame (robot frame in the measuring frame).
    pub base_frame: BaseFrame,
    /// Noise per coordinate of the re-registered calibrated model (mm).
    pub sigma_hat_mm: f64,
    /// Measured points that look like gross errors (studentized residual of
    /// the registration above `outlier_threshold`).
    pub outliers: Vec<Outlier>,
    /// The threshold of the outlier analysis.
    pub outlier_threshold: f64,
    /// The calibrated model re-registered without the outliers (mm), when
    /// there are any.
    pub without_outliers: Option<ErrorStats>,
    /// Per joint, the drift test.
    pub drift: Vec<Drift>,
    /// The |t| threshold of the drift test.
    pub drift_threshold: Option<f64>,
    /// The family-wise level of the drift test.
    pub drift_alpha: f64,
    /// What the user should know, in words.
    pub warnings: Vec<String>,
}

/// A verification with its residuals.
#[derive(Debug, Clone)]
pub struct Verification {
    /// The report.
    pub report: VerifyReport,
    /// Per measured point in pose order: (file line, point number, error
    /// vector of the calibrated model in m, error norm of the nominal model
    /// in m if given).
    pub residuals: Vec<(usize, usize, [f64; 3], Option<f64>)>,
}

/// The zero-offset parameter of joint `j`.
fn offset_parameter(model: &KinematicModel, j: usize) -> Option<usize> {
    model.offset_parameter(j)
}

/// Registration only: the stats and the registered model and parameters.
fn registered(
    model: &KinematicModel,
    obs: &[Observation],
    gn: &GnOptions,
) -> Result<(KinematicModel, Vec<f64>, f64, ErrorStats)> {
    let (m, before) = register_before(model, obs, gn)?;
    let sigma = sigma_hat(&before);
    let norms = CalibrationProblem::new(&m, obs).norms(&before.p);
    let stats = ErrorStats::from_norms_m(&norms, obs.len());
    Ok((m, before.p, sigma, stats))
}

/// The measured points of `obs` that look like gross errors against the
/// registered `calibrated` model: externally studentized residuals of the
/// registration fit above [`OUTLIER_THRESHOLD`], as `calibrate` flags them
/// ([`crate::identify::checks::outliers`]).
fn gross_errors(
    calibrated: &KinematicModel,
    obs: &[Observation],
    data: &str,
    gn: &GnOptions,
) -> Result<Vec<Outlier>> {
    let (m, before) = register_before(calibrated, obs, gn)?;
    let pb = CalibrationProblem::new(&m, obs);
    let t = studentized(&pb, &before, None)?;
    let mut r = Vec::new();
    pb.residuals_m(&before.p, &mut r);
    Ok(flag(obs, &t, &r, OUTLIER_THRESHOLD, data))
}

/// Per zero offset of a fit, (change, std); `None` where not identifiable.
type OffsetEstimates = Vec<Option<(f64, f64)>>;

/// One fit of the registration plus the zero offsets `offsets`: per offset
/// (change, std), `None` where not identifiable, and the residual degrees
/// of freedom.
fn offsets_fit(
    pb: &CalibrationProblem,
    model: &KinematicModel,
    p: &[f64],
    offsets: &[usize],
    gn: &GnOptions,
) -> Result<(OffsetEstimates, f64)> {
    let mut free = model.params.registration();
    free.extend_from_slice(offsets);
    let f = identify(pb, p, &free, gn)?;
    let sigma = sigma_hat(&f);
    let est = offsets
        .iter()
        .map(|&i| {
            f.std_of(i, sigma, model.params.params[i].scale)
                .map(|sd| (f.p[i] - p[i], sd))
        })
        .collect();
    let nu = f.final_residuals.len().saturating_sub(f.rank).max(1) as f64;
    Ok((est, nu))
}

/// The drift test (module docs) of the registered `model` at `p`, by
/// forward selection: the offset of largest |t| (each tested beside the
/// registration and the offsets already flagged) is flagged while it
/// passes the threshold, so that one drifted joint does not make the others
/// look drifted through the misfit it leaves.
fn drift_tests(
    model: &KinematicModel,
    p: &[f64],
    obs: &[Observation],
    gn: &GnOptions,
) -> Result<(Vec<Drift>, Option<f64>)> {
    let pb = CalibrationProblem::new(model, obs);
    let mut out: Vec<(Drift, usize)> = Vec::new();
    for (j, joint) in model.chain.joints.iter().enumerate() {
        let Some(i) = offset_parameter(model, j) else {
            continue;
        };
        let parameter = model.params.params[i].name.clone();
        if let Some(by) = absorbed_offset(model, obs, j) {
            let d = Drift {
                joint: joint.name.clone(),
                parameter,
                testable: false,
                absorbed_by: Some(
                    match by {
                        AbsorbedBy::Base => "base.*",
                        AbsorbedBy::Points => "tool.*",
                    }
                    .into(),
                ),
                change: None,
                std: None,
                t: None,
                flagged: false,
            };
            out.push((d, i));
            continue;
        }
        let (est, _) = offsets_fit(&pb, model, p, &[i], gn)?;
        let d = Drift {
            joint: joint.name.clone(),
            parameter,
            absorbed_by: None,
            testable: est[0].is_some(),
            change: est[0].map(|e| e.0),
            std: est[0].map(|e| e.1),
            t: est[0].map(|e| e.0 / e.1),
            flagged: false,
        };
        out.push((d, i));
    }
    let m = out.iter().filter(|d| d.0.testable).count();
    if m == 0 {
        return Ok((out.into_iter().map(|d| d.0).collect(), None));
    }
    let mut chosen: Vec<usize> = Vec::new(); // indices into `out`
    let mut threshold = None;
    loop {
        let mut best: Option<(usize, f64, f64)> = None;
        for k in 0..out.len() {
            if !out[k].0.testable || chosen.contains(&k) {
                continue;
            }
            let mut offs: Vec<usize> = chosen.iter().map(|&c| out[c].1).collect();
            offs.push(out[k].1);
            let (est, nu) = offsets_fit(&pb, model, p, &offs, gn)?;
            if let Some(&Some((c, sd))) = est.last() {
                let d = &mut out[k].0;
                (d.change, d.std, d.t) = (Some(c), Some(sd), Some(c / sd));
                if best.is_none_or(|b| (c / sd).abs() > b.1.abs()) {
                    best = Some((k, c / sd, nu));
                }
            }
        }
        let Some((k, t, nu)) = best else { break };
        let crit = student_t::quantile(1.0 - DRIFT_ALPHA / (2.0 * m as f64), nu);
        threshold = Some(crit);
        if t.abs() <= crit {
            break;
        }
        chosen.push(k);
        out[k].0.flagged = true;
    }
    // The flagged offsets' changes from one fit of all of them.
    if chosen.len() > 1 {
        let offs: Vec<usize> = chosen.iter().map(|&c| out[c].1).collect();
        let (est, _) = offsets_fit(&pb, model, p, &offs, gn)?;
        for (&k, e) in chosen.iter().zip(est) {
            let d = &mut out[k].0;
            (d.change, d.std, d.t) = (e.map(|e| e.0), e.map(|e| e.1), e.map(|e| e.0 / e.1));
        }
    }
    Ok((out.into_iter().map(|d| d.0).collect(), threshold))
}

/// Verifies the `calibrated` model on `obs` (module docs); `nominal`, if
/// given, is registered the same way for comparison. `data` names the file.
pub fn verify(
    calibrated: &KinematicModel,
    nominal: Option<&KinematicModel>,
    obs: &[Observation],
    data: &str,
    gn: &GnOptions,
) -> Result<Verification> {
    let reg_count = calibrated.params.registration().len();
    if residual_count(obs) <= reg_count + 1 {
        return Err(Error::Identification(format!(
            "{data}: {} measured coordinates cannot re-register {reg_count} base-frame and point parameters and test a joint offset",
            residual_count(obs)
        )));
    }
    let (model, p, sigma, stats) = registered(calibrated, obs, gn)?;
    let nominal_fit = nominal.map(|n| registered(n, obs, gn)).transpose()?;
    // Gross errors in the new data: flagged, and the figure without them
    // beside the figure with them (the drift test reads every point).
    let outliers = gross_errors(calibrated, obs, data, gn)?;
    let clean = without(obs, &outliers);
    let cleaned = if outliers.is_empty() || residual_count(&clean) <= reg_count + 1 {
        None
    } else {
        Some(registered(calibrated, &clean, gn)?)
    };
    let (drift, drift_threshold) = drift_tests(&model, &p, obs, gn)?;
    let mut r = Vec::new();
    CalibrationProblem::new(&model, obs).residuals_m(&p, &mut r);
    let nominal_norms = nominal_fit
        .as_ref()
        .map(|(m, pn, _, _)| CalibrationProblem::new(m, obs).norms(pn));
    let mut residuals = Vec::with_capacity(r.len() / 3);
    for o in obs {
        for (k, pt) in o.points.iter().enumerate() {
            if pt.is_some() {
                let row = residuals.len();
                let e = [r[3 * row], r[3 * row + 1], r[3 * row + 2]];
                let nn = nominal_norms.as_ref().map(|v| v[row]);
                residuals.push((o.line, k + 1, e, nn));
            }
        }
    }
    let mut warnings = Vec::new();
    if let Some(worst) = outliers
        .iter()
        .max_by(|a, b| a.studentized.abs().total_cmp(&b.studentized.abs()))
    {
        let one = outliers.len() == 1;
        let them = if one { "it" } else { "them" };
        warnings.push(format!(
            "{} measured point{} of these data look{} like {} (studentized |t| > {OUTLIER_THRESHOLD}; the largest {data}:{} point {}, {:.3} mm, t = {:.1}): {}",
            outliers.len(),
            if one { "" } else { "s" },
            if one { "s" } else { "" },
            if one { "a gross error" } else { "gross errors" },
            worst.line,
            worst.point,
            worst.residual_mm,
            worst.studentized,
            match &cleaned {
                Some((_, _, _, c)) => format!(
                    "without {them} the calibrated robot verifies at {:.4} mm RMS (with {them} {:.4} mm)",
                    c.rms_mm, stats.rms_mm
                ),
                None => format!("too few points are left without {them} to verify"),
            }
        ));
    }
    for d in drift.iter().filter(|d| d.flagged) {
        let (c, t) = (d.change.unwrap_or(0.0), d.t.unwrap_or(0.0));
        let kind = model.chain.joints.iter().find(|j| j.name == d.joint);
        let size = match kind.map(|j| j.kind) {
            Some(JointKind::Prismatic) => format!("{:+.3} mm", c * 1e3),
            _ => format!("{:+.4}°", c.to_degrees()),
        };
        warnings.push(format!(
            "joint {} drifted: its zero offset ({}) moves by {size} on these data (t = {t:.1}): re-master the joint, or recalibrate",
            d.joint, d.parameter
        ));
    }
    if let Some((_, _, _, n)) = &nominal_fit
        && n.rms_mm < stats.rms_mm
    {
        warnings.push(format!(
            "the nominal robot ({:.4} mm RMS) predicts these data better than the calibrated one ({:.4} mm): the calibration no longer holds, or belongs to another robot",
            n.rms_mm, stats.rms_mm
        ));
    }
    let report = VerifyReport {
        version: env!("CARGO_PKG_VERSION").to_string(),
        robot: model.polygon.name.clone(),
        data: data.to_string(),
        calibrated: stats,
        nominal: nominal_fit.map(|f| f.3),
        base_frame: BaseFrame::of(&model.robot_frame(&p)),
        sigma_hat_mm: sigma * TCP_SCALE * 1e3,
        without_outliers: cleaned.map(|c| c.3),
        outliers,
        outlier_threshold: OUTLIER_THRESHOLD,
        drift,
        drift_threshold,
        drift_alpha: DRIFT_ALPHA,
        warnings,
    };
    Ok(Verification { report, residuals })
}
