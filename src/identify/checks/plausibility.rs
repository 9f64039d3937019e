//! Data that make no physical sense stop before a robot is calibrated on
//! them: a length unit forgotten (points 1000× too far apart or too close
//! together for this robot) or an angle unit, joint order or zero position
//! that the nominal model cannot follow at all.

use crate::error::{Error, Result};
use crate::identify::model_choice::significance::ToleranceSize;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::KinematicModel;

/// The measured points' spread may differ from the nominal model's by at
/// most this factor (either way) before the data are refused.
pub const SPREAD_FACTOR: f64 = 2.0;

/// The before model (nominal geometry, base frame and points registered)
/// may miss the data by at most this fraction of the points' spread (RMS).
pub const BEFORE_SHARE: f64 = 0.25;

/// A correction this many times the plausible size (100 mm, 10° by default)
/// is not a calibration but a wrong description or wrong data.
pub const ABSURD_FACTOR: f64 = 10.0;

/// Identified corrections beyond [`ABSURD_FACTOR`] times the plausible
/// size stop the calibration (the largest one is named).
pub fn check_corrections(
    model: &KinematicModel,
    p: &[f64],
    identified: &[usize],
    plausible: &ToleranceSize,
) -> Result<()> {
    let limit = ToleranceSize {
        angle: plausible.angle * ABSURD_FACTOR,
        length: plausible.length * ABSURD_FACTOR,
    };
    let worst = identified
        .iter()
        .map(|&i| (i, &model.params.params[i]))
        .filter(|(i, q)| limit.exceeded(q, p[*i] - q.nominal))
        .max_by(|a, b| {
            let r = |(i, q): &(usize, &crate::model::params::Param)| {
                (p[*i] - q.nominal).abs() / q.scale / limit.units(q)
            };
            r(a).total_cmp(&r(b))
        });
    if let Some((i, q)) = worst {
        let unit = unit_of(model, q);
        return Err(Error::Refused(format!(
            "the fit moves {} by {:.6} {unit} from its nominal {:.6} {unit}, more than {} times a plausible correction ({:.1}°, {:.0} mm): not a calibration — {}; --plausible-deg/--plausible-mm raise the bound",
            q.name,
            p[i] - q.nominal,
            q.nominal,
            ABSURD_FACTOR,
            plausible.angle.to_degrees(),
            plausible.length * 1e3,
            advice(q)
        )));
    }
    Ok(())
}

/// The SI unit of parameter `q` for messages: rad or m by its quantity; a
/// joint compliance rad/(N·m) (m/N on a prismatic joint); a gear ratio
/// correction is a ratio; a beam compliance (mixed load terms) is `SI`.
pub fn unit_of(model: &KinematicModel, q: &crate::model::params::Param) -> &'static str {
    use crate::model::params::Quantity;
    let field = q.name.rsplit('.').next().unwrap_or("");
    let prismatic = || {
        q.name
            .strip_prefix('j')
            .and_then(|r| r.split('.').next())
            .and_then(|n| n.parse::<usize>().ok())
            .and_then(|n| model.chain.joints.get(n.wrapping_sub(1)))
            .is_some_and(|j| j.kind == crate::model::polygon::JointKind::Prismatic)
    };
    match field {
        "ratio" => "(ratio)",
        "compliance" if prismatic() => "m/N",
        "compliance" => "rad/(N·m)",
        "k_xy" | "k_z" => "(SI)",
        _ => match q.quantity {
            Quantity::Angle => "rad",
            Quantity::Length => "m",
        },
    }
}

/// What to check when parameter `q` moves implausibly far, by its kind.
fn advice(q: &crate::model::params::Param) -> &'static str {
    use crate::model::params::Group;
    let n = q.name.as_str();
    match q.group {
        Group::JointElasticity | Group::LinkElasticity => {
            "an elasticity absorbs what the loads do not explain: check the description's masses and centres of gravity (and the payload), the stiffness units (N·m/rad, N/m), and whether the data vary that joint's load; or identify without this group"
        }
        Group::Transmission if n.ends_with(".ratio") => {
            "check the joint's gear ratio and the joint column's unit (--angle-unit, --length-unit), and that the column holds that joint"
        }
        Group::Transmission => {
            "a coupling absorbs another joint's motion: check the joint order of the data against the description and the coupling in the description"
        }
        Group::Eccentricity => {
            "an eccentricity this large is a periodic error the gear does not have: check the joint's ratio and screw lead, or identify without eccentricity"
        }
        Group::Backlash => {
            "check the description's masses (the sign of the load selects the flank) and the joint's unit"
        }
        Group::Approach => {
            "check that the rows are in the order the poses were visited (or the dir_<joint> columns), and the joint's unit"
        }
        _ if n.starts_with("base.") || n.starts_with("tool") || n.starts_with("point") => {
            "check the measured points' unit (--length-unit), which columns hold which point, and the description's tool points"
        }
        _ => {
            "check that parameter's joint in the description (axis direction, point, joint order) and the data"
        }
    }
}

/// RMS distance of points from their centroid, per point index, pooled.
fn spread(points: &[Vec<nalgebra::Point3<f64>>]) -> f64 {
    let (mut sq, mut n) = (0.0, 0usize);
    for pts in points {
        if pts.is_empty() {
            continue;
        }
        let c = pts
            .iter()
            .fold(nalgebra::Vector3::zeros(), |a, p| a + p.coords)
            / pts.len() as f64;
        sq += pts
            .iter()
            .map(|p| (p.coords - c).norm_squared())
            .sum::<f64>();
        n += pts.len();
    }
    if n == 0 { 0.0 } else { (sq / n as f64).sqrt() }
}

/// Compares the spread of the measured points with the spread of the
/// nominal model's points at the same joint values (frame-independent).
/// Read in `units`: where the measured points spread far more than the
/// model's and the revolute joints barely move, the hint is the angle unit
/// (radians read as degrees), not the length.
pub fn check_scale_in(
    model: &KinematicModel,
    obs: &[Observation],
    units: &crate::units::Units,
) -> Result<()> {
    let k = model.chain.tools.len();
    let p = model.params.nominal();
    let mut r = Vec::new();
    CalibrationProblem::new(model, obs).residuals_m(&p, &mut r);
    let (mut meas, mut pred) = (vec![Vec::new(); k], vec![Vec::new(); k]);
    let mut row = 0;
    for o in obs {
        for (j, m) in o.points.iter().enumerate() {
            if let Some(m) = m {
                meas[j].push(*m);
                pred[j].push(m + nalgebra::Vector3::new(r[row], r[row + 1], r[row + 2]));
                row += 3;
            }
        }
    }
    let (sm, sp) = (spread(&meas), spread(&pred));
    if sp <= 0.0 || sm <= 0.0 {
        return Ok(());
    }
    let ratio = sm / sp;
    if !(1.0 / SPREAD_FACTOR..=SPREAD_FACTOR).contains(&ratio) {
        // The widest range of a revolute joint in the data (rad).
        let span = (0..model.chain.dof())
            .filter(|&j| model.polygon.joints[j].kind == crate::model::polygon::JointKind::Revolute)
            .map(|j| {
                let v = obs.iter().filter_map(|o| o.q.get(j).copied());
                let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                });
                hi - lo
            })
            .fold(0.0f64, f64::max);
        let hint = if ratio > 1.0 && units.angle != 1.0 && span < 0.2 {
            format!(
                "the revolute joints span at most {:.2}° in the data as read: if the file holds radians, read it with --angle-unit rad",
                span.to_degrees()
            )
        } else {
            "check the length unit (--length-unit m|mm) and the robot description".to_string()
        };
        return Err(Error::Identification(format!(
            "the measured points spread {:.4} m (RMS about their centre) where the robot's nominal points at the same joint values spread {:.4} m ({ratio:.3e} times): {hint}",
            sm, sp
        )));
    }
    Ok(())
}

/// After registration: the nominal model must follow the data to a fraction
/// of the points' spread, else the joint values do not mean what the model
/// thinks (angle unit, joint order or signs, zero positions).
pub fn check_before(model: &KinematicModel, obs: &[Observation], p_before: &[f64]) -> Result<()> {
    let pb = CalibrationProblem::new(model, obs);
    let norms = pb.norms(p_before);
    if norms.is_empty() {
        return Ok(());
    }
    let rms = (norms.iter().map(|v| v * v).sum::<f64>() / norms.len() as f64).sqrt();
    let mut pts: Vec<Vec<nalgebra::Point3<f64>>> = vec![Vec::new(); model.chain.tools.len()];
    for o in obs {
        for (j, m) in o.points.iter().enumerate() {
            if let Some(m) = m {
                pts[j].push(*m);
            }
        }
    }
    let s = spread(&pts);
    if s > 0.0 && rms > BEFORE_SHARE * s {
        return Err(Error::Identification(format!(
            "the nominal robot misses the measured points by {:.1} mm RMS after registration, {:.0} % of their spread ({:.1} mm): the joint values cannot mean what the description says — check the angle unit (--angle-unit rad|deg), the joint order and directions, and the zero positions",
            rms * 1e3,
            100.0 * rms / s,
            s * 1e3
        )));
    }
    Ok(())
}
