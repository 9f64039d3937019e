//! The calibration pipeline behind `bench calibrate`: registration, rank
//! analysis, identification, verification and the report.

use crate::error::{Error, Result};
use crate::identify::gauss_newton::{GnOptions, GnResult, identify};
use crate::identify::problem::{CalibrationProblem, Observation, residual_count};
use crate::identify::registration::register;
use crate::identify::report::*;
use crate::identify::stats::ErrorStats;
use crate::model::KinematicModel;
use crate::model::chain::JointForm;
use crate::model::params::{Group, GroupSet, TCP_SCALE};
use std::time::Instant;

/// Options of a calibration.
#[derive(Debug, Clone, Copy)]
pub struct CalibrateOptions {
    /// Groups to identify (the base frame and tool points are always fitted).
    pub groups: GroupSet,
    /// Gauss–Newton options.
    pub gn: GnOptions,
    /// Correlations above this absolute value are reported.
    pub correlation_threshold: f64,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            groups: GroupSet::KINEMATIC,
            gn: GnOptions::default(),
            correlation_threshold: 0.95,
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
    /// The identification poses.
    pub ident: Vec<Observation>,
    /// The verification poses.
    pub verif: Vec<Observation>,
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

/// Calibrates `model` on the identification poses and verifies it on `verif`.
pub fn calibrate(
    mut model: KinematicModel,
    ident: &[Observation],
    verif: &[Observation],
    opts: &CalibrateOptions,
) -> Result<Calibration> {
    check_obs(&model, ident, "identification")?;
    check_obs(&model, verif, "verification")?;
    if ident.is_empty() {
        return Err(Error::Identification("no identification poses".into()));
    }
    let free = model.params.selected(opts.groups);
    let rows = residual_count(ident);
    if rows < free.len() {
        return Err(Error::Identification(format!(
            "{rows} residuals ({} measured points) for {} parameters: at least as many residuals as parameters are needed",
            rows / 3,
            free.len()
        )));
    }
    let t0 = Instant::now();
    let mut p = model.params.nominal();
    register(&mut model, &mut p, ident)?;
    let reg = model.params.registration();
    let pi = CalibrationProblem::new(&model, ident);
    let pv = CalibrationProblem::new(&model, verif);
    let before = identify(&pi, &p, &reg, &opts.gn)?;
    let p_before = before.p.clone();
    let gn = identify(&pi, &p_before, &free, &opts.gn)?;
    let identify_ms = t0.elapsed().as_secs_f64() * 1e3;
    let p = gn.p.clone();

    // Covariance of the identified parameters in scaled units.
    let k = gn.final_qr.rank;
    let m = gn.final_residuals.len();
    let dof = m.saturating_sub(k).max(1);
    let rss: f64 = gn.final_residuals.iter().map(|v| v * v).sum();
    let sigma = (rss / dof as f64).sqrt(); // µm per coordinate
    let (cov_cols, inv) = gn.scaled_covariance_factor();
    let mut std = vec![None; model.params.len()];
    for (a, &pi) in cov_cols.iter().enumerate() {
        std[pi] = Some(sigma * inv[(a, a)].sqrt() * model.params.params[pi].scale);
    }
    let mut correlations = Vec::new();
    for a in 0..cov_cols.len() {
        for b in a + 1..cov_cols.len() {
            let r = inv[(a, b)] / (inv[(a, a)] * inv[(b, b)]).sqrt();
            if r.abs() > opts.correlation_threshold {
                correlations.push(Correlation {
                    a: model.params.params[cov_cols[a]].name.clone(),
                    b: model.params.params[cov_cols[b]].name.clone(),
                    r,
                });
            }
        }
    }
    let condition_number = condition(&gn)?;

    let warnings = form_warnings(&model, &p);
    let backlash_excluded = if opts.groups.contains(Group::Backlash) {
        model
            .chain
            .joints
            .iter()
            .enumerate()
            .map(|(j, jt)| BacklashExclusion {
                joint: jt.name.clone(),
                poses: pi.loads.iter().filter(|l| l.sign[j] == 0.0).count(),
            })
            .collect()
    } else {
        Vec::new()
    };
    // Purely kinematic: every non-kinematic parameter at its neutral value.
    let purely_kinematic = model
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
        });
    let stats_ident_before = ErrorStats::from_norms_m(&pi.norms(&p_before), ident.len());
    let si = ErrorStats::from_norms_m(&pi.norms(&p), ident.len());
    let verification = if verif.is_empty() {
        None
    } else {
        Some(VerificationReport {
            before: ErrorStats::from_norms_m(&pv.norms(&p_before), verif.len()),
            after: ErrorStats::from_norms_m(&pv.norms(&p), verif.len()),
        })
    };
    let name = |i: usize| model.params.params[i].name.clone();
    let parameters = model
        .params
        .params
        .iter()
        .enumerate()
        .map(|(i, q)| ParamReport {
            name: q.name.clone(),
            group: q.group.name().to_string(),
            nominal: q.nominal,
            value: p[i],
            std: std[i],
            identified: gn.identified.contains(&i),
            scale: q.scale,
        })
        .collect();
    let robot = model.robot_frame(&p);
    let report = Report {
        version: env!("CARGO_PKG_VERSION").to_string(),
        robot: model.polygon.name.clone(),
        code: opts.groups.code(),
        groups: opts
            .groups
            .groups()
            .iter()
            .map(|g| g.name().to_string())
            .collect(),
        parameters,
        rank: gn.rank,
        unidentifiable: gn.unidentifiable.iter().map(|&i| name(i)).collect(),
        condition_number,
        rank_tolerance: opts.gn.rank_tolerance,
        rank_spectrum: gn
            .rank_spectrum
            .iter()
            .map(|&(i, d)| RankEntry {
                name: name(i),
                r_diag: d,
            })
            .collect(),
        termination: gn.termination,
        converged: gn.termination.converged(),
        iterations: gn.iterations,
        correlations,
        identification: ResidualReport {
            poses: ident.len(),
            points: si.points,
            rms_mm: si.rms_mm,
            mean_mm: si.mean_mm,
            max_mm: si.max_mm,
            std_mm: si.std_mm,
            p95_mm: si.p95_mm,
            sigma_mm: sigma * TCP_SCALE * 1e3,
            before: stats_ident_before,
        },
        verification,
        base_frame: BaseFrame {
            xyz: robot.origin.coords.into(),
            rpy: robot.rpy(),
        },
        timing: Timing { identify_ms },
        warnings,
        model_notes: model.notes.clone(),
        backlash_excluded,
        purely_kinematic,
    };
    Ok(Calibration {
        model,
        p_before,
        p,
        gn,
        report,
        ident: ident.to_vec(),
        verif: verif.to_vec(),
    })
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

/// Re-checks forms (a)/(b) at the identified values (DESIGN §2.1).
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
