//! One Monte-Carlo robot of a bench run: draw the truth, simulate and measure
//! the planned poses, identify every code, measure the prediction error at the
//! verification poses, and compensate the verification targets off-line on
//! the simulated robot (docs/DESIGN.md §1, §6). The truth is read only to build the
//! simulator and to measure the positioning error; the calibration sees the
//! measurements alone.

use crate::cell::Cell;
use crate::error::Result;
use crate::identify::pipeline::{Calibration, calibrate};
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::compensate::{compensate, controller_motors};
use crate::model::params::GroupSet;
use crate::plan::sets::PoseSets;
use crate::scenario::Scenario;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// The result of one code on one robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CodeResult {
    /// The code.
    #[serde(with = "code_string")]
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
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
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

/// One robot's results: everything the tables, histograms, compensation
/// line and `robots.csv` are computed from (the raw rows of a shard; JSON
/// numbers round-trip exactly).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// Hash of the drawn truth and campaign ([`crate::cell::Cell::truth_hash`];
    /// empty in raw results written before it existed).
    #[serde(default)]
    pub truth_hash: String,
    /// Hash of the pose plan the robot visited ([`PoseSets::hash`]).
    #[serde(default)]
    pub plan_hash: String,
}

/// A code as its bit string (`"00101"`) in JSON.
mod code_string {
    use crate::model::params::GroupSet;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(g: &GroupSet, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&g.code())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<GroupSet, D::Error> {
        let s = String::deserialize(d)?;
        GroupSet::parse(&s).map_err(serde::de::Error::custom)
    }
}

fn norms_mm(cal: &Calibration, p: &[f64]) -> Vec<f64> {
    CalibrationProblem::new(&cal.model, &cal.verif)
        .norms(p)
        .iter()
        .map(|v| v * 1e3)
        .collect()
}

/// The measured identification and verification poses of one robot, with
/// the true position of every verification pose's first point.
struct Measured {
    ident: Vec<Observation>,
    verif: Vec<Observation>,
    verif_true: Vec<Point3<f64>>,
    dropped: Vec<String>,
}

/// Visits the planned poses in order in `cell` and measures them.
fn measure_poses(cell: &mut Cell<'_>, poses: &PoseSets) -> Measured {
    let mut m = Measured {
        ident: Vec::new(),
        verif: Vec::new(),
        verif_true: Vec::new(),
        dropped: Vec::new(),
    };
    let sets = [
        ("identification", &poses.identification),
        ("verification", &poses.verification),
    ];
    for (what, set) in sets {
        for (k, h) in set.iter().enumerate() {
            let pose = match cell.visit(h) {
                Ok(p) => p,
                Err(e) => {
                    m.dropped.push(format!("{what} pose {}: {e}", k + 1));
                    continue;
                }
            };
            let Some(o) = cell.observe(&pose, k + 1) else {
                m.dropped
                    .push(format!("{what} pose {}: no point measured", k + 1));
                continue;
            };
            if what == "identification" {
                m.ident.push(o);
            } else {
                // The truth, for the positioning error (never shown to the model).
                m.verif_true.push(cell.true_point(&pose, 0));
                m.verif.push(o);
            }
        }
    }
    m
}

/// One row of the table for `code` on one robot.
fn code_row(code: GroupSet, r: &Result<Calibration>) -> CodeResult {
    match r {
        Ok(cal) => CodeResult {
            code,
            norms_mm: norms_mm(cal, &cal.p),
            rank: cal.report.rank,
            unidentifiable: cal.report.unidentifiable.len(),
            converged: cal.report.converged,
            error: None,
        },
        Err(e) => CodeResult {
            code,
            norms_mm: Vec::new(),
            rank: 0,
            unidentifiable: 0,
            converged: false,
            error: Some(e.to_string()),
        },
    }
}

/// Off-line compensation of the verification targets with `cal` on the
/// cell's robot: the target of a pose is where the controller's model
/// (nominal, base and points fitted: `cal0`) puts its first point; the
/// uncompensated robot is the verification pose itself.
fn compensate_targets(
    cell: &mut Cell<'_>,
    cal0: &Calibration,
    cal: &Calibration,
    m: &Measured,
) -> CompensationResult {
    let mut comp = CompensationResult::default();
    let nominal = (&cal0.model, cal0.p.as_slice());
    let calibrated = (&cal.model, cal.p.as_slice());
    let pv = CalibrationProblem::new(&cal.model, &cal.verif);
    let mut res = Vec::new();
    pv.residuals_m(&cal.p, &mut res);
    let mut row = 0;
    for (v, o) in m.verif.iter().enumerate() {
        // Prediction error of the first point (the residual rows of the
        // measured points, in order).
        let pred = o.points[0].is_some().then(|| {
            let r = &res[row..row + 3];
            (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt() * 1e3
        });
        row += 3 * o.measured();
        let h0 = &o.q;
        let target = cal0.model.point(&cal0.p, h0, 0);
        let before = (m.verif_true[v] - target).norm() * 1e3;
        // The target is programmed with the verification pose's
        // configuration (the controller's status and turn bits), so both
        // inverses start from it and keep its branch.
        let cmd = compensate(nominal, calibrated, &target, 0, h0)
            .and_then(|c| controller_motors(nominal, &c.program, h0));
        let reached = cmd.and_then(|h| cell.position(&h, 0));
        match reached {
            Ok(x) => {
                comp.before_mm.push(before);
                comp.after_mm.push((x - target).norm() * 1e3);
                if let Some(p) = pred {
                    comp.predicted_mm.push(p);
                }
            }
            Err(e) => comp.failed.push(format!("target {}: {e}", v + 1)),
        }
    }
    comp
}

/// Simulates, identifies and compensates Monte-Carlo robot `index`.
pub fn run_robot(sc: &Scenario, poses: &PoseSets, index: u64) -> Result<RobotResult> {
    let mut cell = Cell::new(&sc.cell, index)?;
    let m = measure_poses(&mut cell, poses);
    if m.ident.is_empty() {
        // Say why, with the first reason (a settle cap names its key).
        return Err(crate::error::Error::Identification(format!(
            "no identification pose measured: {} of {} dropped{}",
            m.dropped.len(),
            poses.identification.len() + poses.verification.len(),
            m.dropped
                .first()
                .map_or(String::new(), |d| format!(" (first: {d})"))
        )));
    }
    let opts = |groups| sc.calibrate_options(groups);
    // The uncalibrated robot: base frame and points fitted (code 00000).
    let cal0 = calibrate(sc.model.clone(), &m.ident, &m.verif, &opts(GroupSet(0)))?;
    let uncalibrated_mm = norms_mm(&cal0, &cal0.p);
    let mut rows = Vec::new();
    let mut final_cal = None;
    for &code in &sc.identify.codes {
        let r = if code == GroupSet(0) {
            Ok(cal0.clone())
        } else {
            calibrate(sc.model.clone(), &m.ident, &m.verif, &opts(code))
        };
        rows.push(code_row(code, &r));
        if code == sc.identify.compensation {
            final_cal = r.ok();
        }
    }
    let compensation = match &final_cal {
        Some(cal) => compensate_targets(&mut cell, &cal0, cal, &m),
        None => CompensationResult::default(),
    };
    Ok(RobotResult {
        index,
        identification: m.ident.len(),
        verification: m.verif.len(),
        dropped: m.dropped,
        uncalibrated_mm,
        rows,
        compensation,
        simulated_poses: cell.simulated(),
        truth_hash: cell.truth_hash().to_string(),
        plan_hash: poses.hash(),
    })
}
