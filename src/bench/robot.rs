//! One Monte-Carlo robot of a bench run: draw the truth, simulate and measure
//! the planned poses, identify every code, measure the prediction error at the
//! verification poses, and compensate the verification targets off-line on
//! the simulated robot (DESIGN §1, §6). The truth is read only to build the
//! simulator and to measure the positioning error; the calibration sees the
//! measurements alone.

use crate::bench::poses::PoseSets;
use crate::bench::scenario::Scenario;
use crate::calibrate::{Calibration, calibrate};
use crate::compensate::{compensate, controller_motors};
use crate::error::Result;
use crate::identify::problem::{CalibrationProblem, Observation};
use crate::model::params::GroupSet;
use crate::seeds;
use crate::simulate::{Campaign, quantise};
use crate::truth::controller::forward;
use crate::truth::sampler::sample;
use crate::truth::sim::SimRobot;
use nalgebra::Point3;

/// The result of one code on one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct CodeResult {
    /// The code.
    pub code: GroupSet,
    /// Prediction error norms at every measured verification point (mm).
    pub norms_mm: Vec<f64>,
    /// Pseudo-rank.
    pub rank: usize,
    /// Unidentifiable parameters.
    pub unidentifiable: usize,
    /// Whether the identification converged.
    pub converged: bool,
    /// Why the identification failed (then `norms_mm` is empty).
    pub error: Option<String>,
}

/// Off-line compensation of the verification targets on one robot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CompensationResult {
    /// Positioning error of the first point without compensation (mm).
    pub before_mm: Vec<f64>,
    /// Positioning error after compensation (mm).
    pub after_mm: Vec<f64>,
    /// Prediction error of the same code at the same points (mm).
    pub predicted_mm: Vec<f64>,
    /// Targets that could not be compensated or reached, with the reason.
    pub failed: Vec<String>,
}

/// One robot's results.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotResult {
    /// Monte-Carlo index.
    pub index: u64,
    /// Identification poses measured (of those planned).
    pub identification: usize,
    /// Verification poses measured.
    pub verification: usize,
    /// Poses dropped, with the reason.
    pub dropped: Vec<String>,
    /// Verification error norms of the uncalibrated robot (base and points
    /// fitted), mm.
    pub uncalibrated_mm: Vec<f64>,
    /// One entry per scenario code.
    pub rows: Vec<CodeResult>,
    /// Compensation.
    pub compensation: CompensationResult,
    /// Simulated poses (moves + settles).
    pub simulated_poses: usize,
}

fn norms_mm(cal: &Calibration, p: &[f64]) -> Vec<f64> {
    CalibrationProblem::new(&cal.model, &cal.verif)
        .norms(p)
        .iter()
        .map(|v| v * 1e3)
        .collect()
}

/// Simulates, identifies and compensates Monte-Carlo robot `index`.
pub fn run_robot(sc: &Scenario, poses: &PoseSets, index: u64) -> Result<RobotResult> {
    let l = &sc.loaded;
    let truth = sample(&l.nominal, &l.tolerances, &l.settings, l.seed, index);
    let mut sim = SimRobot::new(truth.spec)?;
    let campaign = Campaign::new(l, index);
    let mut noise = seeds::rng(l.seed, index, "measure.noise");
    let mut dropped = Vec::new();
    let mut simulated = 0;
    let mut measure = |sim: &mut SimRobot, h: &[f64], what: &str, k: usize| {
        let mut h = h.to_vec();
        quantise(l, &mut h);
        simulated += 1;
        match sim.move_and_settle(&h, l.move_time) {
            Ok(s) => {
                let points = campaign.measure(sim, &s.tools, &mut noise);
                if points.iter().all(|x| x.is_none()) {
                    dropped.push(format!("{what} pose {k}: no point measured"));
                    None
                } else {
                    Some(Observation {
                        q: h,
                        points,
                        line: k,
                    })
                }
            }
            Err(e) => {
                dropped.push(format!("{what} pose {k}: {e}"));
                None
            }
        }
    };
    let ident: Vec<Observation> = poses
        .identification
        .iter()
        .enumerate()
        .filter_map(|(k, h)| measure(&mut sim, h, "identification", k + 1))
        .collect();
    let mut verif_h = Vec::new();
    let mut verif_true = Vec::new();
    let mut verif = Vec::new();
    for (k, h) in poses.verification.iter().enumerate() {
        if let Some(o) = measure(&mut sim, h, "verification", k + 1) {
            // The truth, for the positioning error (never shown to the model).
            verif_true.push(campaign.base.transform_point(&sim.tool_positions()[0]));
            verif_h.push(o.q.clone());
            verif.push(o);
        }
    }
    let opts = |groups| sc.calibrate_options(groups);
    // The uncalibrated robot: base frame and points fitted (code 00000).
    let cal0 = calibrate(sc.model.clone(), &ident, &verif, &opts(GroupSet(0)))?;
    let uncalibrated_mm = norms_mm(&cal0, &cal0.p);
    let mut rows = Vec::new();
    let mut final_cal = None;
    for &code in &sc.codes {
        let r = if code == GroupSet(0) {
            Ok(cal0.clone())
        } else {
            calibrate(sc.model.clone(), &ident, &verif, &opts(code))
        };
        match r {
            Ok(cal) => {
                rows.push(CodeResult {
                    code,
                    norms_mm: norms_mm(&cal, &cal.p),
                    rank: cal.report.rank,
                    unidentifiable: cal.report.unidentifiable.len(),
                    converged: cal.report.converged,
                    error: None,
                });
                if code == sc.compensation {
                    final_cal = Some(cal);
                }
            }
            Err(e) => rows.push(CodeResult {
                code,
                norms_mm: Vec::new(),
                rank: 0,
                unidentifiable: 0,
                converged: false,
                error: Some(e.to_string()),
            }),
        }
    }
    // Off-line compensation of the verification targets: the target of a pose
    // is where the controller's model (nominal, base and points fitted) puts
    // its first point; the uncompensated robot is the verification pose itself.
    let mut comp = CompensationResult::default();
    if let Some(cal) = &final_cal {
        let nominal = (&cal0.model, cal0.p.as_slice());
        let calibrated = (&cal.model, cal.p.as_slice());
        let pv = CalibrationProblem::new(&cal.model, &cal.verif);
        let mut res = Vec::new();
        pv.residuals_m(&cal.p, &mut res);
        let mut row = 0;
        for (v, o) in verif.iter().enumerate() {
            let first_measured = o.points[0].is_some();
            // Prediction error of the first point (the residual rows of the
            // measured points, in order).
            let pred = first_measured.then(|| {
                let r = &res[row..row + 3];
                (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt() * 1e3
            });
            row += 3 * o.measured();
            let target = forward(&cal0.model, &cal0.p, &verif_h[v], 0);
            let before = (verif_true[v] - target).norm() * 1e3;
            // The target is programmed with the verification pose's
            // configuration (the controller's status and turn bits), so both
            // inverses start from it and keep its branch.
            let h0 = &verif_h[v];
            let cmd = compensate(nominal, calibrated, &target, 0, h0)
                .and_then(|c| controller_motors(nominal, &c.program, h0));
            let mut h = match cmd {
                Ok(h) => h,
                Err(e) => {
                    comp.failed.push(format!("target {}: {e}", v + 1));
                    continue;
                }
            };
            quantise(l, &mut h);
            simulated += 1;
            match sim.move_and_settle(&h, l.move_time) {
                Ok(s) => {
                    let x: Point3<f64> = campaign.base.transform_point(&s.tools[0]);
                    comp.before_mm.push(before);
                    comp.after_mm.push((x - target).norm() * 1e3);
                    if let Some(p) = pred {
                        comp.predicted_mm.push(p);
                    }
                }
                Err(e) => comp.failed.push(format!("target {}: {e}", v + 1)),
            }
        }
    }
    Ok(RobotResult {
        index,
        identification: ident.len(),
        verification: verif.len(),
        dropped,
        uncalibrated_mm,
        rows,
        compensation: comp,
        simulated_poses: simulated,
    })
}
