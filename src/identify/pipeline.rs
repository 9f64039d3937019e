//! The calibration pipeline behind `bench calibrate`: registration, rank
//! analysis, identification, verification and the report.

use crate::error::{Error, Result};
use crate::identify::checks::diagnostics::residual_diagnostics;
use crate::identify::checks::fit_warnings::{
    model_warnings, outlier_warning, plausibility_warnings, point_names, previous_move_warning,
    step_message, step_warning,
};
use crate::identify::checks::inputs::check_inputs;
use crate::identify::checks::outliers::{Outlier, OutlierMode, flag, studentized, without};
use crate::identify::checks::plausibility;
use crate::identify::checks::step::{StepTest, step_test};
use crate::identify::model_choice::approach::{self, ApproachMode, ApproachSelection};
use crate::identify::model_choice::cross_validation::Selection;
use crate::identify::model_choice::evidence_choice::{self, EvidenceScore};
use crate::identify::model_choice::map::MapSummary;
use crate::identify::model_choice::policy::choose;
use crate::identify::model_choice::significance::{Significance, sigma_hat};
use crate::identify::options::{CalibrateOptions, DataOrigin, Select};
use crate::identify::report::*;
use crate::identify::report_parts::{
    backlash_exclusions, condition, covariance, group_names, identification_report,
    parameter_reports, purely_kinematic, rank_spectrum, verification_report,
};
use crate::identify::solve::fit::{Fit, fit_free, fit_free_map};
use crate::identify::solve::gauss_newton::GnResult;
use crate::identify::solve::problem::{CalibrationProblem, Observation, residual_count};
use crate::model::KinematicModel;
use crate::model::params::{Group, GroupSet, TCP_SCALE};
use std::time::Instant;

/// A calibrated robot.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The model, with its registered measuring frame.
    pub model: KinematicModel,
    /// Parameters before identification (registration only).
    pub p_before: Vec<f64>,
    /// Identified parameters.
    pub p: Vec<f64>,
    /// The Gauss–Newton result.
    pub gn: GnResult,
    /// The report.
    pub report: Report,
    /// The identification poses (as given, rejected points included).
    pub ident: Vec<Observation>,
    /// The verification poses.
    pub verif: Vec<Observation>,
    /// The data's number of each measured point (1-based: the file's
    /// `x{k}` columns, after any `--points` selection), for the outputs;
    /// `1..=n` unless the caller knows the file's.
    pub point_numbers: Vec<usize>,
}

/// The fit on the identification poses with the outlier analysis: flagged
/// points are reported, or (`reject`) removed and the model refitted until
/// no new point is flagged (at most 5 rounds).
fn fit_with_outliers(
    first: Fit,
    model: &KinematicModel,
    ident: &[Observation],
    free: &[usize],
    sig: &Significance,
    opts: &CalibrateOptions,
    origin: &DataOrigin,
) -> Result<(Fit, Vec<Observation>, Vec<Outlier>)> {
    let mut current = ident.to_vec();
    let mut f = first;
    let mut outliers: Vec<Outlier> = Vec::new();
    if opts.outliers == OutlierMode::Off {
        return Ok((f, current, outliers));
    }
    for _round in 0..5 {
        let pb = CalibrationProblem::new(&f.model, &current);
        let t = studentized(&pb, &f.supported.gn, sig.sigma)?;
        let mut r = Vec::new();
        pb.residuals_m(f.p(), &mut r);
        let flagged = flag(&current, &t, &r, opts.outlier_threshold, &origin.source);
        if opts.outliers == OutlierMode::Report {
            outliers = flagged;
            break;
        }
        if flagged.is_empty() {
            break;
        }
        outliers.extend(flagged.into_iter().map(|mut o| {
            o.removed = true;
            o
        }));
        current = without(ident, &outliers);
        if residual_count(&current) < f.free.len() {
            return Err(Error::Identification(format!(
                "outlier rejection removed {} points: {} residuals are left for {} parameters",
                outliers.len(),
                residual_count(&current),
                f.free.len()
            )));
        }
        f = fit_free(model, &current, free, &opts.gn, sig)?;
    }
    Ok((f, current, outliers))
}

/// A calibration's fit before its report.
struct Fitted {
    /// The MAP summary and its noise (scale units), with `--select map`.
    map: Option<(MapSummary, f64)>,
    groups: GroupSet,
    sig: Significance,
    selection: Selection,
    approach: ApproachSelection,
    step: Option<StepTest>,
    fit: Fit,
    used: Vec<Observation>,
    outliers: Vec<Outlier>,
    timing: Timing,
}

/// `--groups auto`: every candidate code's log evidence from its MAP fit,
/// then the codes fitted in the evidence's order
/// ([`evidence_choice::order`]) until one is accepted (a refused fit — an
/// implausible correction — gives way to the next, and is reported).
fn fit_auto(
    model: &KinematicModel,
    ident: &[Observation],
    opts: &CalibrateOptions,
    origin: &DataOrigin,
) -> Result<Fitted> {
    // Data that make no physical sense stop here, once, before any of the
    // candidates' fits (each would say the same, after its fit): the
    // scale, and the registered nominal's miss (the registration is every
    // candidate's first step; a step inside the file, its likeliest cause,
    // named as `fit_checked` names it).
    plausibility::check_scale_in(model, ident, &origin.units)?;
    let (m_before, before) = crate::identify::solve::fit::register_before(model, ident, &opts.gn)?;
    if let Err(e) = plausibility::check_before(&m_before, ident, &before.p) {
        let step = opts
            .diagnostics
            .then(|| step_test(&CalibrationProblem::new(&m_before, ident), &before, None))
            .flatten()
            .filter(|s| s.flagged);
        return Err(match (step, e) {
            (Some(s), Error::Identification(m)) => Error::Identification(format!(
                "{m} — but first: {}",
                step_message(&s, &origin.source)
            )),
            (_, e) => e,
        });
    }
    let t0 = Instant::now();
    // The candidates' fits are independent: in parallel (each is
    // deterministic, so the result does not depend on the thread count).
    let mut scores: Vec<EvidenceScore> = {
        use rayon::prelude::*;
        opts.auto_groups
            .par_iter()
            .map(|&g| evidence_of(model, ident, g, opts))
            .collect()
    };
    let evidence_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut refused = Vec::new();
    // Whether a candidate's fit was made and refused (then the whole is a
    // refused calibration, not bad input).
    let mut any_refused = false;
    for i in evidence_choice::order(&scores) {
        let o = CalibrateOptions {
            groups: opts.auto_groups[i],
            auto_groups: Vec::new(),
            ..opts.clone()
        };
        match fit_checked(model, ident, &o, origin) {
            Ok(mut f) => {
                f.selection.reason = format!(
                    "groups {}: {}; then {}",
                    o.groups.code(),
                    evidence_choice::reason(&scores, i),
                    f.selection.reason
                );
                f.selection.evidence = scores;
                f.timing.selection_ms += evidence_ms;
                return Ok(f);
            }
            Err(Error::Identification(m)) => {
                refused.push(format!("{}: {m}", o.groups.code()));
                scores[i].failed = Some(m);
            }
            Err(Error::Refused(m)) => {
                any_refused = true;
                refused.push(format!("{}: {m}", o.groups.code()));
                scores[i].failed = Some(m);
            }
            Err(e) => return Err(e),
        }
    }
    let failed: Vec<String> = scores
        .iter()
        .filter(|s| s.log_evidence.is_none())
        .map(|s| {
            format!(
                "{}: {}",
                s.groups,
                s.failed.as_deref().unwrap_or("no evidence")
            )
        })
        .chain(refused)
        .collect();
    // The same reason for several codes is said once, naming them.
    let mut reasons: Vec<(Vec<String>, String)> = Vec::new();
    for f in failed {
        let (code, why) = f
            .split_once(": ")
            .map_or((String::new(), f.clone()), |(c, w)| {
                (c.to_string(), w.to_string())
            });
        match reasons.iter_mut().find(|r| r.1 == why) {
            Some(r) => r.0.push(code),
            None => reasons.push((vec![code], why)),
        }
    }
    let message = format!(
        "--groups auto: no candidate code gave an accepted fit ({})",
        reasons
            .iter()
            .map(|(codes, why)| format!("{}: {why}", codes.join(", ")))
            .collect::<Vec<_>>()
            .join("; ")
    );
    Err(if any_refused {
        Error::Refused(message)
    } else {
        Error::Identification(message)
    })
}

/// One candidate code's log evidence (its MAP fit, with the approach terms
/// the options choose for it); a failure is recorded, not raised.
fn evidence_of(
    model: &KinematicModel,
    ident: &[Observation],
    groups: GroupSet,
    opts: &CalibrateOptions,
) -> EvidenceScore {
    let sig = &opts.significance;
    let fit = free_parameters(model, ident, groups, sig, opts)
        .and_then(|(free, _)| fit_free_map(model, ident, &free, &opts.gn, &sig.tolerance));
    match fit {
        Ok((_, m)) => EvidenceScore {
            groups: groups.code(),
            log_evidence: Some(m.log_evidence),
            parameters: m.gn.identified.len(),
            code_parameters: model.params.selected(groups).len(),
            well_determined: m.gamma,
            failed: None,
        },
        Err(e) => EvidenceScore {
            groups: groups.code(),
            log_evidence: None,
            parameters: 0,
            code_parameters: model.params.selected(groups).len(),
            well_determined: 0.0,
            failed: Some(e.to_string()),
        },
    }
}

/// The fit with its checks, timed: the data's scale, the model selection,
/// the identification, the before-model miss and the size of the
/// corrections, then the outlier analysis.
fn fit_checked(
    model: &KinematicModel,
    ident: &[Observation],
    opts: &CalibrateOptions,
    origin: &DataOrigin,
) -> Result<Fitted> {
    // Data that make no physical sense stop here, with a hint.
    plausibility::check_scale_in(model, ident, &origin.units)?;
    let t_sel = Instant::now();
    let (groups, sig, selection) = choose(model, ident, opts)?;
    let selection_ms = if opts.select == Select::Cv {
        t_sel.elapsed().as_secs_f64() * 1e3
    } else {
        0.0
    };
    let (free, approach) = free_parameters(model, ident, groups, &sig, opts)?;
    let (f, map) = if opts.select == Select::Map {
        let (f, m) = fit_free_map(model, ident, &free, &opts.gn, &sig.tolerance)?;
        let summary = m.summary(&f.model.params.params, &sig.tolerance);
        (f, Some((summary, m.sigma)))
    } else {
        (fit_free(model, ident, &free, &opts.gn, &sig)?, None)
    };
    // Nothing of the code identifiable (a rank tolerance above every
    // pivot): the "calibrated" robot would be the nominal one.
    let own = |i: &&usize| !model.params.params[**i].registration;
    if free.iter().any(|i| own(&i)) && !f.supported.gn.identified.iter().any(|i| own(&i)) {
        return Err(Error::Identification(format!(
            "nothing to identify: no parameter of the code is identifiable on these data at --rank-tolerance {:e} (µm per scale unit, above every pivot): the calibrated robot would be the nominal one",
            opts.gn.rank_tolerance
        )));
    }
    let registration_ms = f.registration_ms;
    let rank_analysis_ms = f.supported.rank_analysis_ms;
    let iterations_ms = f.identification_ms - rank_analysis_ms;
    // A step inside the file, found before any verdict on the corrections:
    // it is their likeliest cause.
    // (With the diagnostics: not in the bench's Monte-Carlo loop.)
    let step = opts
        .diagnostics
        .then(|| {
            step_test(
                &CalibrationProblem::new(&f.model, ident),
                &f.supported.gn,
                sig.sigma,
            )
        })
        .flatten();
    let flagged = step.as_ref().filter(|s| s.flagged);
    let with_step = |e: Error| match (flagged, e) {
        (Some(s), Error::Identification(m)) => Error::Identification(format!(
            "{} — but first: {}",
            m,
            step_message(s, &origin.source)
        )),
        (Some(s), Error::Refused(m)) => Error::Refused(format!(
            "{} — but first: {}",
            m,
            step_message(s, &origin.source)
        )),
        (_, e) => e,
    };
    plausibility::check_before(&f.model, ident, f.p_before()).map_err(with_step)?;
    plausibility::check_corrections(&f.model, f.p(), &f.supported.gn.identified, &sig.tolerance)
        .map_err(with_step)?;
    let t1 = Instant::now();
    // The MAP fit's QR holds the prior rows: the leverage-based outlier
    // analysis does not apply to it.
    let (f, used, outliers) = if map.is_some() {
        (f, ident.to_vec(), Vec::new())
    } else {
        fit_with_outliers(f, model, ident, &free, &sig, opts, origin)?
    };
    let outliers_ms = t1.elapsed().as_secs_f64() * 1e3;
    Ok(Fitted {
        map,
        groups,
        sig,
        selection,
        approach,
        step,
        fit: f,
        used,
        outliers,
        timing: Timing {
            identify_ms: registration_ms + rank_analysis_ms + iterations_ms,
            registration_ms,
            rank_analysis_ms,
            iterations_ms,
            statistics_ms: 0.0,
            selection_ms,
            outliers_ms,
        },
    })
}

/// The free parameters of the final fit: those of `groups` plus the
/// approach-direction terms that `opts.approach` chooses
/// ([`crate::identify::model_choice::approach`]; every joint's when the approach group is
/// in `groups`).
fn free_parameters(
    model: &KinematicModel,
    ident: &[Observation],
    groups: GroupSet,
    sig: &Significance,
    opts: &CalibrateOptions,
) -> Result<(Vec<usize>, ApproachSelection)> {
    let mut free = model.params.selected(groups);
    let name = |j: usize| model.chain.joints[j].name.clone();
    let dof = model.chain.dof();
    let (joints, mut sel) = if groups.contains(Group::Approach) {
        let sel = ApproachSelection {
            mode: "group".into(),
            chosen: (0..dof).map(name).collect(),
            reason: "the approach group is in the code: every joint".into(),
            ..Default::default()
        };
        (Vec::new(), sel)
    } else {
        match &opts.approach {
            // Code 00000 is the registration alone: no model term.
            ApproachMode::Auto if groups == GroupSet(0) => (
                Vec::new(),
                ApproachSelection {
                    mode: "auto".into(),
                    reason: "code 00000 fits the registration only".into(),
                    ..Default::default()
                },
            ),
            ApproachMode::Auto => approach::select(model, ident, &free, &opts.gn, sig)?,
            ApproachMode::Off => (
                Vec::new(),
                ApproachSelection {
                    mode: "off".into(),
                    reason: "--approach off".into(),
                    ..Default::default()
                },
            ),
            ApproachMode::Joints(v) => (
                v.clone(),
                ApproachSelection {
                    mode: "joints".into(),
                    chosen: v.iter().map(|&j| name(j)).collect(),
                    reason: "the joints given with --approach".into(),
                    ..Default::default()
                },
            ),
        }
    };
    if sel.tests.is_empty() {
        let names: Vec<String> = (0..dof).map(name).collect();
        sel.tests = approach::untested(&names, ident);
    }
    free.extend(joints.iter().map(|&j| approach::parameter(model, j)));
    Ok((free, sel))
}

/// Calibrates `model` on the identification poses and verifies it on
/// `verif`, the data named as [`DataOrigin::default`] (`data`, SI units).
pub fn calibrate(
    model: KinematicModel,
    ident: &[Observation],
    verif: &[Observation],
    opts: &CalibrateOptions,
) -> Result<Calibration> {
    calibrate_from(model, ident, verif, opts, &DataOrigin::default())
}

/// [`calibrate`] of data from `origin` (the report and its messages name
/// its files, and quote joint values in its units).
pub fn calibrate_from(
    model: KinematicModel,
    ident: &[Observation],
    verif: &[Observation],
    opts: &CalibrateOptions,
    origin: &DataOrigin,
) -> Result<Calibration> {
    check_inputs(&model, ident, verif, opts.groups)?;
    let Fitted {
        map,
        groups,
        sig,
        selection,
        approach,
        step,
        fit: f,
        used,
        outliers,
        mut timing,
    } = if opts.auto_groups.is_empty() {
        fit_checked(&model, ident, opts, origin)?
    } else {
        fit_auto(&model, ident, opts, origin)?
    };
    let t_stats = Instant::now();
    // The fit is consumed here: its model and results move into the report.
    let (model, p_before) = (f.model, f.before.p);
    let (gn, not_significant) = (f.supported.gn, f.supported.not_significant);
    let p = gn.p.clone();
    let pi = CalibrationProblem::new(&model, &used);
    // µm per coordinate (the MAP fit's residuals include its prior rows: its
    // own noise estimate); the noise used is the known one, if given.
    let sigma_fit = map.as_ref().map_or_else(|| sigma_hat(&gn), |m| m.1);
    let sigma = sig.sigma.unwrap_or(sigma_fit);
    // Covariance of the identified parameters in scaled units.
    let (std, correlations) = covariance(&model, &gn, sigma, opts.correlation_threshold);
    let (verification, verif_norms) = verification_report(&model, verif, &p_before, &p);
    let parameters = parameter_reports(&model, &p, &std, &gn, &not_significant);
    let mut warnings = model_warnings(&model, &p, groups, &pi);
    warnings.extend(plausibility_warnings(
        &model,
        &p,
        &gn,
        &parameters,
        &sig,
        &used,
        verif,
        &verif_norms,
        origin,
    ));
    warnings.extend(outlier_warning(
        &outliers,
        ident,
        opts.outlier_threshold,
        &point_names(&model),
    ));
    warnings.extend(step_warning(step.as_ref(), &origin.source));
    let diagnostics = residual_diagnostics(opts.diagnostics, &model, &p, &used, verif);
    warnings.extend(previous_move_warning(&diagnostics));
    timing.statistics_ms = t_stats.elapsed().as_secs_f64() * 1e3;
    let report = Report {
        version: env!("CARGO_PKG_VERSION").to_string(),
        robot: model.polygon.name.clone(),
        data: origin.source.clone(),
        code: groups.code(),
        groups: group_names(groups),
        parameters,
        rank: gn.rank,
        unidentifiable: model.params.names_of(&gn.unidentifiable),
        condition_number: condition(&gn)?,
        rank_tolerance: opts.gn.rank_tolerance,
        rank_spectrum: rank_spectrum(&model, &gn),
        termination: gn.termination,
        converged: gn.termination.converged(),
        iterations: gn.iterations,
        correlations,
        identification: identification_report(&pi, &p_before, &p, sigma_fit),
        verification,
        base_frame: BaseFrame::of(&model.robot_frame(&p)),
        timing,
        warnings,
        sigma_hat_mm: sigma * TCP_SCALE * 1e3,
        sigma_estimated: sig.sigma.is_none(),
        significance: sig.k,
        selection,
        approach,
        step,
        map: map.map(|m| m.0),
        outliers,
        outlier_threshold: opts.outlier_threshold,
        diagnostics,
        model_notes: model.notes.clone(),
        backlash_excluded: backlash_exclusions(&model, &pi, groups),
        purely_kinematic: purely_kinematic(&model, &p),
        joint_ranges: crate::identify::report::joint_ranges(
            &model
                .polygon
                .joints
                .iter()
                .map(|j| j.name.clone())
                .collect::<Vec<_>>(),
            &[ident, verif],
        ),
    };
    Ok(Calibration {
        p_before,
        p,
        gn,
        report,
        point_numbers: (1..=model.chain.tools.len()).collect(),
        model,
        ident: ident.to_vec(),
        verif: verif.to_vec(),
    })
}
