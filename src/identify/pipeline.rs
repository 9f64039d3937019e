//! The calibration pipeline behind `bench calibrate`: registration, rank
//! analysis, identification, verification and the report.

use crate::error::{Error, Result};
use crate::identify::checks::diagnostics::{Diagnostics, diagnose};
use crate::identify::checks::outliers::{Outlier, OutlierMode, flag, studentized, without};
use crate::identify::checks::plausibility;
use crate::identify::checks::step::{StepTest, step_test};
use crate::identify::checks::warnings::{self, WEAK_T, Warning};
use crate::identify::model_choice::approach::{self, ApproachMode, ApproachSelection};
use crate::identify::model_choice::cross_validation::{
    CvOptions, DEFAULT_K_GRID, Selection, cross_validate,
};
use crate::identify::model_choice::evidence_choice::{self, EvidenceScore};
use crate::identify::model_choice::map::MapSummary;
use crate::identify::model_choice::significance::{Significance, sigma_hat};
use crate::identify::report::*;
use crate::identify::solve::fit::{Fit, fit_free, fit_free_map};
use crate::identify::solve::gauss_newton::{GnOptions, GnResult};
use crate::identify::solve::problem::{CalibrationProblem, Observation, residual_count};
use crate::identify::stats::ErrorStats;
use crate::model::KinematicModel;
use crate::model::chain::JointForm;
use crate::model::params::{Group, GroupSet, TCP_SCALE};
use serde_json::json;
use std::time::Instant;

/// How much model the data support (README, "Model selection").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Select {
    /// Every numerically identifiable parameter (`--rank-tolerance` only).
    Rank,
    /// The statistically supported rank (the default).
    Significance,
    /// Cross-validated choice among group codes and significance factors.
    Cv,
    /// Prior-informed identification, the prior's weight from the evidence
    /// (`crate::identify::model_choice::map`).
    Map,
}

impl Select {
    /// Parses `rank`, `significance` or `cv`.
    pub fn parse(s: &str) -> Result<Select> {
        match s {
            "rank" => Ok(Select::Rank),
            "significance" => Ok(Select::Significance),
            "cv" => Ok(Select::Cv),
            "map" => Ok(Select::Map),
            _ => Err(Error::Option(format!(
                "selection '{s}': expected rank, significance, cv or map"
            ))),
        }
    }
    /// The name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Select::Rank => "rank",
            Select::Significance => "significance",
            Select::Cv => "cv",
            Select::Map => "map",
        }
    }
}

/// Options of a calibration.
#[derive(Debug, Clone)]
pub struct CalibrateOptions {
    /// Groups to identify (the base frame and tool points are always fitted).
    pub groups: GroupSet,
    /// Gauss–Newton options.
    pub gn: GnOptions,
    /// Correlations above this absolute value are reported.
    pub correlation_threshold: f64,
    /// Model selection policy.
    pub select: Select,
    /// Significance rule (its `k` is the factor of `Select::Significance`).
    pub significance: Significance,
    /// Codes among which `Select::Cv` chooses (empty: `groups` only).
    pub cv_groups: Vec<GroupSet>,
    /// `--groups auto`: the codes among which the evidence chooses
    /// (`crate::identify::model_choice::evidence_choice`); empty: `groups` is used.
    pub auto_groups: Vec<GroupSet>,
    /// Significance factors among which `Select::Cv` chooses.
    pub k_grid: Vec<f64>,
    /// Cross-validation folds.
    pub folds: usize,
    /// Seed of the fold assignment.
    pub cv_seed: u64,
    /// Outlier analysis.
    pub outliers: OutlierMode,
    /// Studentized-residual threshold of the outlier analysis.
    pub outlier_threshold: f64,
    /// Name of the identification data (outlier listings).
    pub source: String,
    /// Where the verification observations came from, in order: runs of
    /// (count, file name); observations beyond them are from `source`.
    pub verify_files: Vec<(usize, String)>,
    /// Units of the data files: warnings quote joint values in them.
    pub units: crate::units::Units,
    /// Whether to compute the residual diagnostics.
    pub diagnostics: bool,
    /// Which joints get an approach-direction (lost-motion) term, unless the
    /// approach group is in `groups` (then every joint).
    pub approach: ApproachMode,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            groups: GroupSet::KINEMATIC,
            gn: GnOptions::default(),
            correlation_threshold: 0.95,
            select: Select::Significance,
            significance: Significance::default(),
            cv_groups: Vec::new(),
            auto_groups: Vec::new(),
            k_grid: DEFAULT_K_GRID.to_vec(),
            folds: 5,
            cv_seed: 0,
            outliers: OutlierMode::Report,
            outlier_threshold: crate::identify::checks::outliers::OUTLIER_THRESHOLD,
            source: "data".into(),
            verify_files: Vec::new(),
            units: crate::units::Units::default(),
            diagnostics: true,
            approach: ApproachMode::Auto,
        }
    }
}

impl CalibrateOptions {
    /// The significance rule of a fixed code: `k = 0` with `Select::Rank`
    /// (every numerically identifiable parameter), else `significance`.
    pub fn supported_significance(&self) -> Significance {
        match self.select {
            Select::Rank => Significance {
                k: 0.0,
                ..self.significance
            },
            _ => self.significance,
        }
    }
}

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

/// Checks that every observation has the model's joint and point counts.
fn check_obs(model: &KinematicModel, obs: &[Observation], what: &str) -> Result<()> {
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
fn check_inputs(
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

/// The final model: which groups, which significance factor, and why.
fn choose(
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
                    sig.plausible.angle.to_degrees(),
                    sig.plausible.length * 1e3,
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
        let flagged = flag(&current, &t, &r, opts.outlier_threshold, &opts.source);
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

/// The pose visited before every pose of `eval`: the observations of one file
/// are visited in line order. When identification and verification lines
/// are all distinct they are taken as one file (a `split` column); otherwise
/// each set is its own sequence.
fn previous_poses(
    ident: &[Observation],
    verif: &[Observation],
    eval: &[Observation],
) -> Vec<Option<Vec<f64>>> {
    let mut lines: Vec<usize> = ident.iter().chain(verif).map(|o| o.line).collect();
    lines.sort_unstable();
    let distinct = lines.windows(2).all(|w| w[0] != w[1]);
    let mut seq: Vec<&Observation> = if distinct {
        ident.iter().chain(verif).collect()
    } else if std::ptr::eq(eval.as_ptr(), verif.as_ptr()) {
        verif.iter().collect()
    } else {
        ident.iter().collect()
    };
    seq.sort_by_key(|o| o.line);
    eval.iter()
        .map(|o| {
            let i = seq.partition_point(|s| s.line < o.line);
            (i > 0).then(|| seq[i - 1].q.clone())
        })
        .collect()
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
) -> Result<Fitted> {
    // Data that make no physical sense stop here, once, before any of the
    // candidates' fits (each would say the same, after its fit): the
    // scale, and the registered nominal's miss (the registration is every
    // candidate's first step; a step inside the file, its likeliest cause,
    // named as `fit_checked` names it).
    plausibility::check_scale_in(model, ident, &opts.units)?;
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
                step_message(&s, &opts.source)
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
        match fit_checked(model, ident, &o) {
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
        .and_then(|(free, _)| fit_free_map(model, ident, &free, &opts.gn, &sig.plausible));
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
) -> Result<Fitted> {
    // Data that make no physical sense stop here, with a hint.
    plausibility::check_scale_in(model, ident, &opts.units)?;
    let t_sel = Instant::now();
    let (groups, sig, selection) = choose(model, ident, opts)?;
    let selection_ms = if opts.select == Select::Cv {
        t_sel.elapsed().as_secs_f64() * 1e3
    } else {
        0.0
    };
    let (free, approach) = free_parameters(model, ident, groups, &sig, opts)?;
    let (f, map) = if opts.select == Select::Map {
        let (f, m) = fit_free_map(model, ident, &free, &opts.gn, &sig.plausible)?;
        let summary = m.summary(&f.model.params.params, &sig.plausible);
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
            step_message(s, &opts.source)
        )),
        (Some(s), Error::Refused(m)) => Error::Refused(format!(
            "{} — but first: {}",
            m,
            step_message(s, &opts.source)
        )),
        (_, e) => e,
    };
    plausibility::check_before(&f.model, ident, f.p_before()).map_err(with_step)?;
    plausibility::check_corrections(&f.model, f.p(), &f.supported.gn.identified, &sig.plausible)
        .map_err(with_step)?;
    let t1 = Instant::now();
    // The MAP fit's QR holds the prior rows: the leverage-based outlier
    // analysis does not apply to it.
    let (f, used, outliers) = if map.is_some() {
        (f, ident.to_vec(), Vec::new())
    } else {
        fit_with_outliers(f, model, ident, &free, &sig, opts)?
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

/// The residual diagnostics on the verification poses, else on the
/// identification poses `used`; empty unless `wanted`.
fn residual_diagnostics(
    wanted: bool,
    model: &KinematicModel,
    p: &[f64],
    used: &[Observation],
    verif: &[Observation],
) -> Diagnostics {
    if !wanted {
        return Diagnostics::default();
    }
    let (eval, what) = if verif.is_empty() {
        (used, "identification")
    } else {
        (verif, "verification")
    };
    let prev = previous_poses(used, verif, eval);
    diagnose(model, p, eval, &prev, what)
}

/// Calibrates `model` on the identification poses and verifies it on `verif`.
pub fn calibrate(
    model: KinematicModel,
    ident: &[Observation],
    verif: &[Observation],
    opts: &CalibrateOptions,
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
        fit_checked(&model, ident, opts)?
    } else {
        fit_auto(&model, ident, opts)?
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
        opts,
    ));
    warnings.extend(outlier_warning(
        &outliers,
        ident,
        opts.outlier_threshold,
        &point_names(&model),
    ));
    warnings.extend(step_warning(step.as_ref(), &opts.source));
    let diagnostics = residual_diagnostics(opts.diagnostics, &model, &p, &used, verif);
    warnings.extend(previous_move_warning(&diagnostics));
    timing.statistics_ms = t_stats.elapsed().as_secs_f64() * 1e3;
    let report = Report {
        version: env!("CARGO_PKG_VERSION").to_string(),
        robot: model.polygon.name.clone(),
        data: opts.source.clone(),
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

/// The warnings on the model and the fit as a whole: the model's form, no
/// masses for the groups that need them, residuals that are not one
/// population.
fn model_warnings(
    model: &KinematicModel,
    p: &[f64],
    groups: GroupSet,
    pi: &CalibrationProblem,
) -> Vec<Warning> {
    let mut w = model_form_warnings(model, p);
    w.extend(no_mass_warning(model, groups));
    w.extend(mixed_residuals_warning(pi, p));
    w
}

/// The warning of a step in the data (a bumped robot, a moved instrument),
/// when the step test flags one.
fn step_warning(
    step: Option<&crate::identify::checks::step::StepTest>,
    source: &str,
) -> Option<Warning> {
    step.filter(|s| s.flagged).map(|s| {
        Warning::new(
            "step",
            step_message(s, source),
            json!({"line": s.line, "translation_mm": s.translation_mm, "rotation_deg": s.rotation_deg}),
        )
    })
}

/// The names of the groups of a code.
fn group_names(groups: GroupSet) -> Vec<String> {
    groups
        .groups()
        .iter()
        .map(|g| g.name().to_string())
        .collect()
}

/// The verification errors of `model` on `verif` before and after (`None`
/// without verification poses) and the after-norms they come from (m).
fn verification_report(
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
fn identification_report(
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

/// The model-form warnings of `p` (axis moves and link lengths out of
/// proportion, docs/DESIGN.md §2.1 forms (a)/(b)), as report warnings.
fn model_form_warnings(model: &KinematicModel, p: &[f64]) -> Vec<Warning> {
    form_warnings(model, p)
        .into_iter()
        .map(|m| Warning::new("model_form", m, json!({})))
        .collect()
}

/// Identification residuals that are not one noise population
/// ([`crate::identify::checks::population`]): named, with the ratio and what to look at.
fn mixed_residuals_warning(pi: &CalibrationProblem, p: &[f64]) -> Option<Warning> {
    use crate::identify::checks::population::{MIXED_RATIO, scale_ratio};
    let mut r = Vec::new();
    pi.residuals_m(p, &mut r);
    let (rms, robust, ratio) = scale_ratio(&r)?;
    (ratio > MIXED_RATIO).then(|| {
        Warning::new(
            "mixed_residuals",
            format!(
                "the identification residuals are not one noise population: their RMS ({:.4} mm per coordinate) is {ratio:.2} times a robust scale (1.4826 · median |r| = {:.4} mm), where noise gives about 1 (0.97–1.21 on the bundled datasets): part of the data may be measured in another frame or with another tool, or hold gross errors the outlier analysis did not separate — look at residuals.csv before trusting this calibration",
                rms * 1e3,
                robust * 1e3
            ),
            json!({"rms_mm": rms * 1e3, "robust_mm": robust * 1e3, "ratio": ratio}),
        )
    })
}

/// Groups that act through the gravity load (joint and link elasticity,
/// backlash) on a description without masses: their parameters have no
/// effect and are unidentifiable, which the rank analysis alone reports
/// without saying why.
fn no_mass_warning(model: &KinematicModel, groups: GroupSet) -> Option<Warning> {
    let loaded = [
        Group::JointElasticity,
        Group::LinkElasticity,
        Group::Backlash,
    ];
    let asked: Vec<&str> = loaded
        .iter()
        .filter(|&&g| groups.contains(g))
        .map(|g| g.name())
        .collect();
    if asked.is_empty() || !model.statics.masses.is_empty() {
        return None;
    }
    Some(Warning::new(
        "no_masses",
        format!(
            "{} act through the gravity load, and the robot description has no link masses (no <inertial> in the URDF, no body mass in the TOML) nor a payload: their parameters cannot be identified. Add masses: `bench describe --robot FILE --out robot.toml` writes the description as a TOML, then give each joint's link `body = {{ mass, cog }}` (kg, m; README, \"Robot description, TOML\") or a [payload]",
            asked.join(", ")
        ),
        json!({ "groups": asked }),
    ))
}

/// The R diagonal of the rank analysis by parameter name, in pivot order.
fn rank_spectrum(model: &KinematicModel, gn: &GnResult) -> Vec<RankEntry> {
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
fn covariance(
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
fn backlash_exclusions(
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
fn purely_kinematic(model: &KinematicModel, p: &[f64]) -> bool {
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
fn parameter_reports(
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

/// Large corrections, weak parameters, extrapolating verification poses and
/// the worst verification points.
#[allow(clippy::too_many_arguments)]
fn plausibility_warnings(
    model: &KinematicModel,
    p: &[f64],
    gn: &GnResult,
    parameters: &[ParamReport],
    sig: &Significance,
    used: &[Observation],
    verif: &[Observation],
    verif_norms: &[f64],
    opts: &CalibrateOptions,
) -> Vec<Warning> {
    let mut w = Vec::new();
    w.extend(warnings::large_corrections(
        &model.params.params,
        p,
        &gn.identified,
        &sig.plausible,
    ));
    let weak: Vec<(String, f64)> = parameters
        .iter()
        .zip(&model.params.params)
        .filter(|(r, q)| !q.registration && r.identified)
        .filter_map(|(r, _)| {
            r.t.filter(|t| t.abs() < WEAK_T)
                .map(|t| (r.name.clone(), t))
        })
        .collect();
    w.extend(warnings::weak_parameters(&weak));
    let joints: Vec<warnings::JointUnit> = model
        .chain
        .joints
        .iter()
        .map(|j| warnings::JointUnit {
            name: j.name.clone(),
            prismatic: j.kind == crate::model::polygon::JointKind::Prismatic,
        })
        .collect();
    let files = verification_files(verif.len(), opts);
    let points = point_names(model);
    let at = warnings::Origin {
        files: &files,
        units: opts.units,
        joints: &joints,
        points: &points,
    };
    w.extend(warnings::extrapolation(&at, used, verif));
    w.extend(warnings::worst_points(&at, verif, verif_norms));
    w
}

/// The file of each of `n` verification observations: the runs of
/// `opts.verify_files` in order, then `opts.source`.
fn verification_files(n: usize, opts: &CalibrateOptions) -> Vec<&str> {
    let mut files: Vec<&str> = opts
        .verify_files
        .iter()
        .flat_map(|(count, f)| std::iter::repeat_n(f.as_str(), *count))
        .take(n)
        .collect();
    files.resize(n, opts.source.as_str());
    files
}

/// What a flagged step says: where, how large, what to do.
fn step_message(s: &StepTest, source: &str) -> String {
    let t = s.translation_mm;
    let w = s.rotation_deg;
    format!(
        "the identification poses from {source}:{} on ({} of {}) look measured in another frame than those before: a step of ({:.3}, {:.3}, {:.3}) mm and ({:.4}, {:.4}, {:.4})° explains {:.0} % of the residuals (p = {:.1e}) — the robot bumped, the instrument or a marker moved, or a joint re-homed there: calibrate with --split-at {} (two sessions, each its own frame), or on one part (bench verify checks the other)",
        s.line,
        s.after,
        s.before + s.after,
        t[0],
        t[1],
        t[2],
        w[0],
        w[1],
        w[2],
        100.0 * s.share,
        s.p_value,
        s.line
    )
}

/// The measured points' names, in order.
fn point_names(model: &KinematicModel) -> Vec<String> {
    model.polygon.tools.iter().map(|t| t.name.clone()).collect()
}

/// The `outliers` warning (loud when more than 5 % of the points were
/// removed), each point by its name.
fn outlier_warning(
    outliers: &[Outlier],
    ident: &[Observation],
    threshold: f64,
    points: &[String],
) -> Option<Warning> {
    if outliers.is_empty() {
        return None;
    }
    let removed = outliers.iter().filter(|o| o.removed).count();
    let total = ident.iter().map(|o| o.measured()).sum::<usize>();
    let loud = removed * 20 > total;
    Some(Warning::new(
        "outliers",
        format!(
            "{}{} measured point(s) with a studentized residual above {}{}: {}",
            if loud {
                "MORE THAN 5 % OF THE POINTS REJECTED — check the measuring system: "
            } else {
                ""
            },
            outliers.len(),
            threshold,
            if removed > 0 {
                format!(", {removed} removed before the final fit")
            } else {
                String::new()
            },
            outliers
                .iter()
                .take(8)
                .map(|o| format!(
                    "{}:{} {} (t = {:.1}, {:.3} mm)",
                    o.file,
                    o.line,
                    points.get(o.point - 1).map_or("?", String::as_str),
                    o.studentized,
                    o.residual_mm
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        json!({"points": outliers.len(), "removed": removed, "fraction_removed": removed as f64 / total.max(1) as f64}),
    ))
}

/// The `previous_move` warning of the flagged joints.
fn previous_move_warning(d: &Diagnostics) -> Option<Warning> {
    let lagging: Vec<String> = d
        .previous_move
        .iter()
        .filter(|m| m.flagged)
        .map(|m| {
            format!(
                "{} ({:.4} mm, noise {:.4} mm)",
                m.joint, m.effect_mm, m.noise_mm
            )
        })
        .collect();
    if lagging.is_empty() {
        return None;
    }
    Some(Warning::new(
        "previous_move",
        format!(
            "the {} residuals depend on the direction of the previous move of {}: a lag or hysteresis (backlash, friction, joint values read before the arm settled) that no static parameter explains",
            d.evaluated,
            lagging.join(", ")
        ),
        json!({"joints": lagging}),
    ))
}

/// Condition number `σ_max / σ_min` of the scaled Jacobian of the identified
/// parameters: the singular values of `R11` are those of the Jacobian's
/// identified columns, since `Q` is orthogonal.
fn condition(gn: &GnResult) -> Result<f64> {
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

/// Re-checks forms (a)/(b) at the identified values (docs/DESIGN.md §2.1).
fn form_warnings(model: &KinematicModel, p: &[f64]) -> Vec<String> {
    let th = model.polygon.parallel_threshold;
    let mut w = Vec::new();
    for (i, j) in model.chain.joints.iter().enumerate() {
        let val = |s: &str| {
            model
                .params
                .index_of(&format!("j{}.{s}", i + 1))
                .map(|k| p[k])
        };
        match j.form {
            JointForm::A => {
                if let Some(a) = val("alpha") {
                    let s = a.sin().abs();
                    if s < th.sin() {
                        w.push(format!(
                            "joint '{}': identified alpha {:.3}° makes the next axis near parallel; form (b) would suit",
                            j.name,
                            a.to_degrees()
                        ));
                    }
                }
            }
            JointForm::B => {
                let a = val("alpha").unwrap_or(0.0);
                let b = val("beta").unwrap_or(0.0);
                if (a.cos() * b.cos()).abs() < th.cos() {
                    w.push(format!(
                        "joint '{}': identified alpha {:.3}°, beta {:.3}° leave the next axis far from parallel; form (a) would suit",
                        j.name,
                        a.to_degrees(),
                        b.to_degrees()
                    ));
                }
            }
            _ => {}
        }
    }
    w
}
