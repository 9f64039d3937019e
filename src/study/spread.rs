//! Parameter-spread diagnostics (the seed paper's §5.2): the same robot is
//! measured in repeated campaigns — the identification poses approached once
//! from above (every motor coming slowly down onto its target) and once from
//! below, plus two plain repeats — and identified with the final code; the
//! spread of each joint's zero offset across campaigns (re-identified on the
//! reference campaign's model), of all its parameters, and across the codes
//! that model every group of the final one, is converted to its effect at
//! the TCP. With every significant error source modelled it stays at the
//! ~0.1 mm level; a joint far above it carries an unmodelled or stochastic
//! error (the paper found joint 2's stick-slip this way) and is flagged.

use crate::cell::Cell;
use crate::error::Result;
use crate::identify::pipeline::{Calibration, calibrate};
use crate::identify::solve::gauss_newton::GnOptions;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::params::GroupSet;
use crate::plan::sets::PoseSets;
use crate::scenario::Scenario;
use nalgebra::DVector;
use serde::Serialize;

/// A joint's spread.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointSpread {
    /// Joint name.
    pub joint: String,
    /// Largest TCP effect (RMS over the identification poses) of the
    /// difference of the joint's zero offset between two campaigns, each
    /// campaign's offsets re-identified with every other parameter held at
    /// the reference campaign's model (mm). The flag's measure: the offsets
    /// of different joints have distinct effects, so a shift is attributed
    /// to its joint.
    pub campaigns_mm: f64,
    /// Largest TCP effect of the difference of all the joint's identified
    /// parameters between two campaigns, each fully identified (mm);
    /// correlated parameters of neighbouring joints share a shift here.
    pub parameters_mm: f64,
    /// The same between two codes on the reference campaign (mm).
    pub codes_mm: f64,
    /// Flagged: `campaigns_mm` above the threshold.
    pub flagged: bool,
}

/// The diagnosis of one robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread {
    /// Monte-Carlo robot.
    pub robot: u64,
    /// Campaigns: `approach +`, `approach −`, `repeat k`.
    pub campaigns: Vec<String>,
    /// The codes compared (those containing every group of the final code).
    pub codes: Vec<String>,
    /// Flag threshold (mm).
    pub threshold_mm: f64,
    /// Per joint.
    pub joints: Vec<JointSpread>,
    /// Flagged joint names.
    pub flagged_joints: Vec<String>,
}

/// Flag threshold: twice the paper's ~0.1 mm level of a fully modelled robot.
pub const THRESHOLD_MM: f64 = 0.2;

/// Motor pre-position offset of a directional approach (rad; m for prismatic joints: 1/10).
const APPROACH: f64 = 0.05;

/// Duration of a directional campaign's final approach (s).
const FINAL_APPROACH_S: f64 = 1.0;

/// One campaign: the identification poses in their visiting order, each
/// approached from `approach` (±1: from above/below, 0: directly), measured
/// with the campaign's noise stream.
fn campaign(
    sc: &Scenario,
    poses: &PoseSets,
    robot: u64,
    approach: f64,
    k: usize,
) -> Result<Vec<Observation>> {
    let l = &sc.cell;
    let mut cell = Cell::with_noise(l, robot, &format!("study.spread.{k}"))?;
    let prism: Vec<bool> = l
        .nominal
        .joints
        .iter()
        .map(|j| j.kind == crate::model::polygon::JointKind::Prismatic)
        .collect();
    let mut out = Vec::new();
    // Repeats visit the poses in reverse order, so each is approached from another pose.
    let order: Vec<&Vec<f64>> = if k % 2 == 1 && approach == 0.0 {
        poses.identification.iter().rev().collect()
    } else {
        poses.identification.iter().collect()
    };
    for (i, h) in order.into_iter().enumerate() {
        let h = l.quantised(h);
        if approach != 0.0 {
            let pre: Vec<f64> = h
                .iter()
                .zip(&prism)
                .map(|(v, &p)| v + approach * if p { APPROACH * 0.1 } else { APPROACH })
                .collect();
            if cell.settle(&pre, l.move_time).is_err() {
                continue;
            }
        }
        // A directional campaign ends with a slow, quasi-static approach
        // (APPROACH in 1 s): after a fast move a joint overshoots and the
        // side it sticks on is random; approached slowly it lags behind its
        // motor on the side it comes from.
        let duration = if approach != 0.0 {
            l.move_time.max(FINAL_APPROACH_S)
        } else {
            l.move_time
        };
        let Ok(pose) = cell.settle(&h, duration) else {
            continue;
        };
        if let Some(o) = cell.observe(&pose, i + 1) {
            out.push(o);
        }
    }
    Ok(out)
}

fn identify(sc: &Scenario, obs: &[Observation], code: GroupSet) -> Result<Calibration> {
    calibrate(sc.model.clone(), obs, &[], &sc.calibrate_options(code))
}

/// Joint of a parameter name `j{i}.…` (0-based), none for base and points.
fn joint_of(name: &str) -> Option<usize> {
    let rest = name.strip_prefix('j')?;
    let (num, _) = rest.split_once('.')?;
    num.parse::<usize>().ok()?.checked_sub(1)
}

/// TCP effect (mm, RMS over `obs`) of changing joint `j`'s parameters from
/// `a` to `b`, both identified (non-registration) in the two calibrations.
fn joint_effect(obs: &[Observation], a: &Calibration, b: &Calibration, j: usize) -> f64 {
    let cols: Vec<usize> = a
        .model
        .params
        .params
        .iter()
        .enumerate()
        .filter(|(i, q)| {
            !q.registration
                && joint_of(&q.name) == Some(j)
                && a.gn.identified.contains(i)
                && b.gn.identified.contains(i)
        })
        .map(|(i, _)| i)
        .collect();
    effect(obs, a, &cols, &b.p)
}

/// TCP effect (mm, RMS over `obs`) of moving the parameters `cols` of
/// calibration `a` to the values in `pb_`.
fn effect(obs: &[Observation], a: &Calibration, cols: &[usize], pb_: &[f64]) -> f64 {
    if cols.is_empty() {
        return 0.0;
    }
    let model = &a.model;
    // Scaled Jacobian (µm per scale unit) times the difference in scale units.
    let pb = CalibrationProblem::new(model, obs);
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = Vec::new();
    crate::identify::solve::gauss_newton::LeastSquares::jacobian(
        &pb, &a.p, cols, &mut jac, &mut res,
    );
    let d = DVector::from_iterator(
        cols.len(),
        cols.iter()
            .map(|&i| (pb_[i] - a.p[i]) / model.params.params[i].scale),
    );
    let m = nalgebra::DMatrix::from_fn(jac.nrows(), jac.ncols(), |r, c| jac[(r, c)]);
    // Rows in µm: the RMS of the 3-D displacement over the measured points.
    let e = m * d;
    let points = (e.len() / 3).max(1);
    (e.norm_squared() / points as f64).sqrt() * 1e-3
}

/// The zero-offset column of every joint in the reference calibration and
/// the parameters with only the zero offsets re-identified on each campaign.
type Offsets = (Vec<Option<usize>>, Vec<Vec<f64>>);

/// Every campaign's zero offsets, re-identified on the reference model
/// `ref_cal` with all its other parameters kept.
fn campaign_offsets(
    sc: &Scenario,
    ref_cal: &Calibration,
    obs: &[Vec<Observation>],
) -> Result<Offsets> {
    use rayon::prelude::*;
    let n = sc.model.chain.dof();
    let offset_cols: Vec<Option<usize>> = (0..n)
        .map(|j| {
            let name = match sc.model.polygon.joints[j].kind {
                crate::model::polygon::JointKind::Revolute => format!("j{}.theta", j + 1),
                crate::model::polygon::JointKind::Prismatic => format!("j{}.d", j + 1),
            };
            ref_cal.model.params.index_of(&name)
        })
        .collect();
    let free: Vec<usize> = offset_cols.iter().flatten().copied().collect();
    let offsets: Vec<Vec<f64>> = obs
        .par_iter()
        .map(|o| {
            let pb = CalibrationProblem::new(&ref_cal.model, o);
            let opts = GnOptions {
                rank_tolerance: sc.identify.rank_tolerance,
                ..GnOptions::default()
            };
            crate::identify::solve::gauss_newton::identify(&pb, &ref_cal.p, &free, &opts)
                .map(|r| r.p)
        })
        .collect::<Result<_>>()?;
    Ok((offset_cols, offsets))
}

/// Diagnoses robot `robot` of `sc` with its planned poses.
pub fn diagnose(sc: &Scenario, poses: &PoseSets, robot: u64) -> Result<Spread> {
    use rayon::prelude::*;
    let setups: Vec<(String, f64)> = vec![
        ("approach +".into(), 1.0),
        ("approach −".into(), -1.0),
        ("repeat 1".into(), 0.0),
        ("repeat 2".into(), 0.0),
    ];
    let obs: Vec<Vec<Observation>> = setups
        .par_iter()
        .enumerate()
        .map(|(k, (_, a))| campaign(sc, poses, robot, *a, k))
        .collect::<Result<_>>()?;
    let final_code = sc.identify.compensation;
    let cals: Vec<Calibration> = obs
        .par_iter()
        .map(|o| identify(sc, o, final_code))
        .collect::<Result<_>>()?;
    let codes: Vec<GroupSet> = sc
        .identify
        .codes
        .iter()
        .copied()
        .filter(|c| c.0 & final_code.0 == final_code.0)
        .collect();
    let code_cals: Vec<Calibration> = codes
        .par_iter()
        .map(|&c| identify(sc, &obs[2], c))
        .collect::<Result<_>>()?;
    let n = sc.model.chain.dof();
    let reference = &obs[2];
    // Zero offsets re-identified per campaign on the reference model.
    let ref_cal = &cals[2];
    let (offset_cols, offsets) = campaign_offsets(sc, ref_cal, &obs)?;
    let joints: Vec<JointSpread> = (0..n)
        .map(|j| {
            let pair_max = |cs: &[Calibration]| {
                let mut m = 0.0f64;
                for a in 0..cs.len() {
                    for b in a + 1..cs.len() {
                        m = m.max(joint_effect(reference, &cs[a], &cs[b], j));
                    }
                }
                m
            };
            let campaigns_mm = match offset_cols[j] {
                Some(c) => {
                    let mut m = 0.0f64;
                    for a in 0..offsets.len() {
                        for b in a + 1..offsets.len() {
                            // Move the reference's offset by the difference a − b.
                            let mut target = ref_cal.p.clone();
                            target[c] += offsets[a][c] - offsets[b][c];
                            m = m.max(effect(reference, ref_cal, &[c], &target));
                        }
                    }
                    m
                }
                None => 0.0,
            };
            JointSpread {
                joint: sc.model.polygon.joints[j].name.clone(),
                campaigns_mm,
                parameters_mm: pair_max(&cals),
                codes_mm: pair_max(&code_cals),
                flagged: campaigns_mm > THRESHOLD_MM,
            }
        })
        .collect();
    Ok(Spread {
        robot,
        campaigns: setups.into_iter().map(|s| s.0).collect(),
        codes: codes.iter().map(|c| c.code()).collect(),
        threshold_mm: THRESHOLD_MM,
        flagged_joints: joints
            .iter()
            .filter(|j| j.flagged)
            .map(|j| j.joint.clone())
            .collect(),
        joints,
    })
}
