//! The study's sweeps on stored simulated states: verification accuracy and
//! O1 against the number of identification poses (optimised and random
//! selection), and accuracy against the measuring system's noise.

use crate::error::Result;
use crate::identify::pipeline::calibrate;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::identify::stats::percentile;
use crate::measure::setup::MeasuringSetup;
use crate::measure::tracker::LaserTracker;
use crate::model::params::GroupSet;
use crate::plan::sets::{Pools, o1, select};
use crate::scenario::{PoseSelection, Scenario};
use crate::seeds;
use crate::study::data::{RobotStates, measure_all, subset};
use rayon::prelude::*;
use serde::Serialize;

/// Verification error of one code over the robots.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Accuracy {
    /// Mean verification error norm, all robots' points pooled (mm).
    pub mean_mm: f64,
    /// 95th percentile (mm).
    pub p95_mm: f64,
    /// Smallest robot mean (mm).
    pub robot_mean_mm_min: f64,
    /// Largest robot mean (mm).
    pub robot_mean_mm_max: f64,
    /// Robots whose identification failed.
    pub failed: usize,
}

/// One point of the pose-count sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PosePoint {
    /// `d-optimal` or `random`.
    pub selection: String,
    /// Identification poses.
    pub poses: usize,
    /// O1 of the set at the nominal model.
    #[serde(rename = "O1")]
    pub o1: f64,
    /// Verification accuracy with the final code.
    #[serde(flatten)]
    pub accuracy: Accuracy,
}

/// One point of the noise sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoisePoint {
    /// `theodolites` or `laser tracker`.
    pub instrument: String,
    /// Angle noise per reading (″).
    pub sigma_arcsec: f64,
    /// Mean measuring error |measured − true| at the verification points (mm).
    pub measurement_error_mm: f64,
    /// Verification accuracy with the final code.
    #[serde(flatten)]
    pub accuracy: Accuracy,
}

/// Measured identification pool and verification poses of one robot.
pub struct Measured {
    /// Per pool candidate.
    pub pool: Vec<Option<Observation>>,
    /// Verification observations.
    pub verification: Vec<Observation>,
}

/// Measures robot `r`'s states with `campaign` (noise stream `purpose`).
pub fn measure_robot(
    sc: &Scenario,
    states: &RobotStates,
    campaign: &MeasuringSetup,
    purpose: &str,
) -> Measured {
    let mut rng = seeds::rng(sc.cell.seed, states.index, purpose);
    let pool = measure_all(campaign, &states.pool, &mut rng);
    let verification = measure_all(campaign, &states.verification, &mut rng)
        .into_iter()
        .flatten()
        .collect();
    Measured { pool, verification }
}

/// Per robot, the verification error norms (mm) after identifying `code`
/// on the pool poses `idx` (`None` where the identification failed).
pub fn robot_errors(
    sc: &Scenario,
    measured: &[Measured],
    idx: &[usize],
    code: GroupSet,
) -> Vec<Option<Vec<f64>>> {
    let opts = sc.calibrate_options(code);
    measured
        .par_iter()
        .map(|m| {
            let ident = subset(&m.pool, idx);
            let cal = calibrate(sc.model.clone(), &ident, &m.verification, &opts).ok()?;
            Some(
                CalibrationProblem::new(&cal.model, &cal.verif)
                    .norms(&cal.p)
                    .iter()
                    .map(|v| v * 1e3)
                    .collect(),
            )
        })
        .collect()
}

/// Calibrates `code` on the pool subset `idx` of every robot; the pooled accuracy.
pub fn accuracy(sc: &Scenario, measured: &[Measured], idx: &[usize], code: GroupSet) -> Accuracy {
    let per = robot_errors(sc, measured, idx, code);
    let ok: Vec<&Vec<f64>> = per.iter().flatten().collect();
    let mut pooled: Vec<f64> = ok.iter().flat_map(|v| v.iter().copied()).collect();
    pooled.sort_by(f64::total_cmp);
    let means: Vec<f64> = ok
        .iter()
        .map(|v| v.iter().sum::<f64>() / v.len().max(1) as f64)
        .collect();
    Accuracy {
        mean_mm: pooled.iter().sum::<f64>() / pooled.len().max(1) as f64,
        p95_mm: percentile(&pooled, 0.95),
        robot_mean_mm_min: means.iter().copied().fold(f64::INFINITY, f64::min),
        robot_mean_mm_max: means.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        failed: per.len() - ok.len(),
    }
}

/// Pose counts of the sweep: 20 … 300 and the scenario's own count, within the pool.
pub fn pose_counts(sc: &Scenario, pools: &Pools) -> Vec<usize> {
    let m = sc.model.params.selected(sc.identify.compensation).len();
    let points = sc.model.chain.tools.len();
    let mut c: Vec<usize> = [20, 30, 50, 75, 100, 150, 200, 300]
        .into_iter()
        .chain(std::iter::once(sc.poses.identification))
        .filter(|&n| n <= pools.identification.len() && 3 * points * n >= m)
        .collect();
    c.sort_unstable();
    c.dedup();
    c
}

/// The pose-count sweep with the final (compensation) code.
pub fn pose_sweep(sc: &Scenario, pools: &Pools, measured: &[Measured]) -> Result<Vec<PosePoint>> {
    let mut out = Vec::new();
    for sel in [PoseSelection::DOptimal, PoseSelection::Random] {
        for n in pose_counts(sc, pools) {
            let idx = select(sc, pools, sel, n)?;
            out.push(PosePoint {
                selection: sel.name().into(),
                poses: n,
                o1: o1(sc, pools, &idx)?,
                accuracy: accuracy(sc, measured, &idx, sc.identify.compensation),
            });
        }
    }
    Ok(out)
}

/// The noise sweep: the scenario's theodolites at 0.25–8″ and a laser
/// tracker at the first station (1″, 10 µm in distance), the scenario's
/// identification selection, the final code.
pub fn noise_sweep(sc: &Scenario, states: &[RobotStates], chosen: &[usize]) -> Vec<NoisePoint> {
    let m = &sc.cell.measurement;
    let mut instruments: Vec<(String, f64, Option<f64>)> = Vec::new();
    if let Some(sigma) = m.mocap {
        // Motion capture: its own noise halved, as given, doubled (no
        // angles: the rows' sigma_arcsec is 0).
        for f in [0.5, 1.0, 2.0] {
            instruments.push((
                format!("motion capture {} mm", sigma * f * 1e3),
                0.0,
                Some(sigma * f),
            ));
        }
    } else {
        if m.tracker.is_none() {
            for s in [0.25, 0.5, 1.0, 2.0, 4.0, 8.0] {
                instruments.push(("theodolites".into(), s, None));
            }
        }
        instruments.push(("laser tracker".into(), 1.0, Some(10e-6)));
    }
    instruments
        .iter()
        .map(|(name, sigma, dist)| {
            let measured: Vec<Measured> = states
                .par_iter()
                .map(|st| {
                    let mut c = sc.cell.measuring_setup(st.index);
                    let rad = (sigma / 3600.0).to_radians();
                    c.system.sigma_angle = rad;
                    if let (Some(mc), Some(d)) = (&mut c.mocap, dist) {
                        mc.sigma = *d;
                    } else if let Some(d) = dist {
                        let (position, rotation) =
                            match (m.tracker.as_ref(), c.system.stations.first()) {
                                (Some(t), _) => (t.position, nalgebra::Matrix3::identity()),
                                (None, Some(s)) => (s.surveyed_position, s.surveyed_rotation),
                                (None, None) => {
                                    (nalgebra::Point3::origin(), nalgebra::Matrix3::identity())
                                }
                            };
                        c.tracker = Some(LaserTracker {
                            position,
                            rotation,
                            sigma_distance: *d,
                            sigma_angle: rad,
                        });
                    }
                    measure_robot(sc, st, &c, &format!("study.noise.{name}.{sigma}"))
                })
                .collect();
            // The measuring error itself, at the verification points.
            let mut err = Vec::new();
            for (st, me) in states.iter().zip(&measured) {
                let c = sc.cell.measuring_setup(st.index);
                for o in &me.verification {
                    let Some(s) = st.verification[o.line - 1].as_ref() else {
                        continue;
                    };
                    for (k, x) in o.points.iter().enumerate() {
                        if let Some(x) = x {
                            err.push((x - c.base.transform_point(&s.tools[k])).norm() * 1e3);
                        }
                    }
                }
            }
            NoisePoint {
                instrument: name.clone(),
                sigma_arcsec: *sigma,
                measurement_error_mm: err.iter().sum::<f64>() / err.len().max(1) as f64,
                accuracy: accuracy(sc, &measured, chosen, sc.identify.compensation),
            }
        })
        .collect()
}
