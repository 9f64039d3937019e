//! The warnings of one calibration's report, built from its fit: the
//! model's form, missing masses, residuals that are not one population,
//! implausible corrections and weak parameters, extrapolation and the worst
//! verification points, gross errors, a step in the data, the previous
//! move's effect ([`crate::identify::checks::warnings`] holds the kinds).

use crate::identify::checks::diagnostics::Diagnostics;
use crate::identify::checks::outliers::Outlier;
use crate::identify::checks::step::StepTest;
use crate::identify::checks::warnings::{self, WEAK_T, Warning};
use crate::identify::model_choice::significance::Significance;
use crate::identify::options::DataOrigin;
use crate::identify::report::*;
use crate::identify::solve::gauss_newton::GnResult;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::KinematicModel;
use crate::model::chain::JointForm;
use crate::model::params::{Group, GroupSet};
use serde_json::json;

/// The warnings on the model and the fit as a whole: the model's form, no
/// masses for the groups that need them, residuals that are not one
/// population.
pub(crate) fn model_warnings(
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
pub(crate) fn step_warning(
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

/// The model-form warnings of `p` (axis moves and link lengths out of
/// proportion, docs/DESIGN.md §2.1 forms (a)/(b)), as report warnings.
pub(crate) fn model_form_warnings(model: &KinematicModel, p: &[f64]) -> Vec<Warning> {
    form_warnings(model, p)
        .into_iter()
        .map(|m| Warning::new("model_form", m, json!({})))
        .collect()
}

/// Identification residuals that are not one noise population
/// ([`crate::identify::checks::population`]): named, with the ratio and what to look at.
pub(crate) fn mixed_residuals_warning(pi: &CalibrationProblem, p: &[f64]) -> Option<Warning> {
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
pub(crate) fn no_mass_warning(model: &KinematicModel, groups: GroupSet) -> Option<Warning> {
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
            "{} act through the gravity load, and the robot description has no link masses (no <inertial> in the URDF, no body mass in the TOML) nor a payload: their parameters cannot be identified. Add masses: `bench describe --robot FILE --out robot.toml` writes the description as a TOML, then give each joint's link `body = {{ mass, cog }}` (kg, m; docs/reference/file-formats.md, \"Robot description, TOML\") or a [payload]",
            asked.join(", ")
        ),
        json!({ "groups": asked }),
    ))
}

/// Large corrections, weak parameters, extrapolating verification poses and
/// the worst verification points.
#[allow(clippy::too_many_arguments)]
pub(crate) fn plausibility_warnings(
    model: &KinematicModel,
    p: &[f64],
    gn: &GnResult,
    parameters: &[ParamReport],
    sig: &Significance,
    used: &[Observation],
    verif: &[Observation],
    verif_norms: &[f64],
    origin: &DataOrigin,
) -> Vec<Warning> {
    let mut w = Vec::new();
    w.extend(warnings::large_corrections(
        &model.params.params,
        p,
        &gn.identified,
        &sig.tolerance,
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
    let files = verification_files(verif.len(), origin);
    let points = point_names(model);
    let at = warnings::Origin {
        files: &files,
        units: origin.units,
        joints: &joints,
        points: &points,
    };
    w.extend(warnings::extrapolation(&at, used, verif));
    w.extend(warnings::worst_points(&at, verif, verif_norms));
    w
}

/// The file of each of `n` verification observations: the runs of
/// `origin.verify_files` in order, then `origin.source`.
pub(crate) fn verification_files(n: usize, origin: &DataOrigin) -> Vec<&str> {
    let mut files: Vec<&str> = origin
        .verify_files
        .iter()
        .flat_map(|(count, f)| std::iter::repeat_n(f.as_str(), *count))
        .take(n)
        .collect();
    files.resize(n, origin.source.as_str());
    files
}

/// What a flagged step says: where, how large, what to do.
pub(crate) fn step_message(s: &StepTest, source: &str) -> String {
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
pub(crate) fn point_names(model: &KinematicModel) -> Vec<String> {
    model.polygon.tools.iter().map(|t| t.name.clone()).collect()
}

/// The `outliers` warning (loud when more than 5 % of the points were
/// removed), each point by its name.
pub(crate) fn outlier_warning(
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
pub(crate) fn previous_move_warning(d: &Diagnostics) -> Option<Warning> {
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

/// Re-checks forms (a)/(b) at the identified values (docs/DESIGN.md §2.1).
pub(crate) fn form_warnings(model: &KinematicModel, p: &[f64]) -> Vec<String> {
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
