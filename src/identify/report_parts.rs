//! The parts of a calibration's report computed from its fit: parameter
//! reports, covariance and correlations, the rank spectrum and condition,
//! identification and verification errors, backlash exclusions.

use crate::error::{Error, Result};
use crate::identify::report::*;
use crate::identify::solve::gauss_newton::GnResult;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::identify::stats::ErrorStats;
use crate::model::KinematicModel;
use crate::model::params::{Group, GroupSet, TCP_SCALE};

/// The names of the groups of a code.
pub(crate) fn group_names(groups: GroupSet) -> Vec<String> {
    groups
        .groups()
        .iter()
        .map(|g| g.name().to_string())
        .collect()
}

/// The verification errors of `model` on `verif` before and after (`None`
/// without verification poses) and the after-norms they come from (m).
pub(crate) fn verification_report(
    model: &KinematicModel,
    verif: &[Observation],
    p_before: &[f64],
    p: &[f64],
) -> (Option<VerificationReport>, Vec<f64>) {
    let pv = CalibrationProblem::new(model, verif);
    let n = verif.len();
    let norms = pv.norms(p);
    if n == 0 {
        return (None, norms);
    }
    let report = VerificationReport {
        before: ErrorStats::from_norms_m(&pv.norms(p_before), n),
        after: ErrorStats::from_norms_m(&norms, n),
    };
    (Some(report), norms)
}

/// The residuals on the identification poses of `pi` before and after, with
/// the estimated measuring error `sigma_fit` (µm per coordinate).
pub(crate) fn identification_report(
    pi: &CalibrationProblem,
    p_before: &[f64],
    p: &[f64],
    sigma_fit: f64,
) -> ResidualReport {
    let n = pi.obs.len();
    let before = ErrorStats::from_norms_m(&pi.norms(p_before), n);
    let after = ErrorStats::from_norms_m(&pi.norms(p), n);
    ResidualReport::new(n, &after, sigma_fit * TCP_SCALE * 1e3, before)
}

/// The R diagonal of the rank analysis by parameter name, in pivot order.
pub(crate) fn rank_spectrum(model: &KinematicModel, gn: &GnResult) -> Vec<RankEntry> {
    gn.rank_spectrum
        .iter()
        .map(|&(i, d)| RankEntry {
            name: model.params.params[i].name.clone(),
            r_diag: d,
        })
        .collect()
}

/// Standard deviations (SI) of the identified parameters, `σ √diag((J_sᵀJ_s)⁻¹)`
/// times their scales, and the correlations above `threshold`.
pub(crate) fn covariance(
    model: &KinematicModel,
    gn: &GnResult,
    sigma: f64,
    threshold: f64,
) -> (Vec<Option<f64>>, Vec<Correlation>) {
    let (cov_cols, inv) = gn.scaled_covariance_factor();
    let mut std = vec![None; model.params.len()];
    for (a, &pi) in cov_cols.iter().enumerate() {
        std[pi] = Some(sigma * inv[(a, a)].sqrt() * model.params.params[pi].scale);
    }
    let mut correlations = Vec::new();
    for a in 0..cov_cols.len() {
        for b in a + 1..cov_cols.len() {
            let r = inv[(a, b)] / (inv[(a, a)] * inv[(b, b)]).sqrt();
            if r.abs() > threshold {
                correlations.push(Correlation {
                    a: model.params.params[cov_cols[a]].name.clone(),
                    b: model.params.params[cov_cols[b]].name.clone(),
                    r,
                });
            }
        }
    }
    (std, correlations)
}

/// Per joint, the identification poses whose load is too small to inform
/// its backlash (empty unless backlash is identified).
pub(crate) fn backlash_exclusions(
    model: &KinematicModel,
    pi: &CalibrationProblem,
    groups: GroupSet,
) -> Vec<BacklashExclusion> {
    if !groups.contains(Group::Backlash) {
        return Vec::new();
    }
    model
        .chain
        .joints
        .iter()
        .enumerate()
        .map(|(j, jt)| BacklashExclusion {
            joint: jt.name.clone(),
            poses: pi.loads().iter().filter(|l| l.sign[j] == 0.0).count(),
        })
        .collect()
}

/// Purely kinematic: every non-kinematic parameter at its neutral value.
pub(crate) fn purely_kinematic(model: &KinematicModel, p: &[f64]) -> bool {
    model
        .params
        .params
        .iter()
        .enumerate()
        .all(|(i, q)| match q.group {
            Group::Kinematic | Group::Structural => true,
            Group::Transmission => {
                let is_ratio = q.name.ends_with(".ratio");
                p[i] == if is_ratio { 1.0 } else { 0.0 }
            }
            _ => p[i] == 0.0,
        })
}

/// The `parameters` of the report: value, std, `t`, why dropped.
pub(crate) fn parameter_reports(
    model: &KinematicModel,
    p: &[f64],
    std: &[Option<f64>],
    gn: &GnResult,
    not_significant: &[usize],
) -> Vec<ParamReport> {
    model
        .params
        .params
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let dropped = if not_significant.contains(&i) {
                Some("not_significant")
            } else if gn.unidentifiable.contains(&i) {
                Some("numerical")
            } else {
                None
            };
            ParamReport {
                name: q.name.clone(),
                group: q.group.name().to_string(),
                nominal: q.nominal,
                value: p[i],
                std: std[i],
                identified: gn.identified.contains(&i),
                scale: q.scale,
                t: std[i].filter(|s| *s > 0.0).map(|s| (p[i] - q.nominal) / s),
                dropped,
            }
        })
        .collect()
}

/// Condition number `σ_max / σ_min` of the scaled Jacobian of the identified
/// parameters: the singular values of `R11` are those of the Jacobian's
/// identified columns, since `Q` is orthogonal.
pub(crate) fn condition(gn: &GnResult) -> Result<f64> {
    if gn.final_qr.rank == 0 {
        return Ok(1.0);
    }
    let sv = gn
        .final_qr
        .r11
        .singular_values()
        .map_err(|e| Error::Numerics(format!("SVD of the scaled Jacobian: {e:?}")))?;
    let max = sv.iter().cloned().fold(0.0, f64::max);
    let min = sv.iter().cloned().fold(f64::INFINITY, f64::min);
    Ok(if min > 0.0 { max / min } else { f64::INFINITY })
}
