//! Identifiability of every code of a scenario (docs/DESIGN.md §3) on the selected
//! identification poses: singular values of the scaled Jacobian, pseudo-rank
//! (HFTI), condition number and O1–O4 of the identified columns, the
//! unidentifiable parameters with the dependent combinations (null-space
//! directions named by parameter), predicted standard deviations and the
//! correlation matrix — at the nominal model, and at the parameters
//! identified on sampled true robots.

use crate::error::Result;
use crate::identify::solve::gauss_newton::LeastSquares;
use crate::identify::solve::hfti::{hfti_taking_first, inverse_normal};
use crate::identify::solve::observability::Observability;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::KinematicModel;
use crate::model::params::GroupSet;
use crate::scenario::Scenario;
use nalgebra::DMatrix;
use serde::Serialize;

/// A parameter's predicted standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PredictedStd {
    /// Parameter name.
    pub name: String,
    /// Standard deviation (SI: m, rad, m/N …) for the predicted measuring noise.
    pub std: f64,
    /// The same as its effect at the TCP (mm): std / scale × 1 µm.
    pub tcp_mm: f64,
}

/// The identifiability of one code on one pose set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CodeIdentifiability {
    /// Code.
    pub code: String,
    /// Parameters selected (registration included).
    pub parameters: usize,
    /// Pseudo-rank.
    pub rank: usize,
    /// Condition number of the identified columns.
    pub condition_number: f64,
    /// O1 (Borm & Menq).
    #[serde(rename = "O1")]
    pub o1: f64,
    /// O2 (inverse condition number).
    #[serde(rename = "O2")]
    pub o2: f64,
    /// O3 (smallest singular value).
    #[serde(rename = "O3")]
    pub o3: f64,
    /// O4 (noise amplification index).
    #[serde(rename = "O4")]
    pub o4: f64,
    /// Unidentifiable parameters (kept at their start values).
    pub unidentifiable: Vec<String>,
    /// Dependent combinations, one per unidentifiable parameter: the
    /// direction (scale units, normalised; components ≥ 0.1) that leaves the
    /// TCP unchanged, as `0.71 j1.theta − 0.71 base.rz`.
    pub null_space: Vec<String>,
    /// Singular values of the scaled Jacobian of every selected parameter
    /// (µm per scale unit), descending.
    pub singular_values: Vec<f64>,
    /// Predicted standard deviations of the identified parameters.
    pub predicted_std: Vec<PredictedStd>,
}

/// The scaled Jacobian of `cols` as a nalgebra matrix.
fn jacobian(
    model: &KinematicModel,
    p: &[f64],
    obs: &[Observation],
    cols: &[usize],
) -> DMatrix<f64> {
    let pb = CalibrationProblem::new(model, obs);
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = Vec::new();
    pb.jacobian(p, cols, &mut jac, &mut res);
    DMatrix::from_fn(jac.nrows(), jac.ncols(), |i, j| jac[(i, j)])
}

/// Dependent combinations: each dependent column `k` of `j` as the
/// least-squares combination of the identified ones `ji`, `J_d ≈ J_I c`,
/// i.e. the direction `e_d − Σ c_i e_i` (scale units) that changes nothing
/// at the TCP, written with the components of at least a tenth of its norm.
fn null_space(
    model: &KinematicModel,
    j: &DMatrix<f64>,
    ji: &DMatrix<f64>,
    inv: &DMatrix<f64>,
    cols: &[usize],
    identified: &[usize],
    dependent: &[usize],
) -> Vec<String> {
    dependent
        .iter()
        .map(|&k| {
            let jd = j.column(k);
            let c = inv * (ji.transpose() * jd);
            let mut comps: Vec<(f64, usize)> = std::iter::once((1.0, cols[k]))
                .chain(identified.iter().enumerate().map(|(a, &pi)| (-c[a], pi)))
                .collect();
            let norm = comps.iter().map(|(v, _)| v * v).sum::<f64>().sqrt();
            comps.retain(|(v, _)| v.abs() >= 0.1 * norm);
            comps.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
            let sign = comps.first().map_or(1.0, |c| c.0.signum());
            comps
                .iter()
                .enumerate()
                .map(|(n, (v, pi))| {
                    let v = v * sign / norm;
                    let name = &model.params.params[*pi].name;
                    match (n, v < 0.0) {
                        (0, _) => format!("{v:.2} {name}"),
                        (_, true) => format!(" − {:.2} {name}", -v),
                        (_, false) => format!(" + {v:.2} {name}"),
                    }
                })
                .collect::<String>()
        })
        .collect()
}

/// Identifiability of `code` at parameters `p` of `model` on `obs`, with
/// measuring noise `sigma_um` per coordinate (µm). Also returns the
/// identified parameter indices and their correlation matrix.
pub fn analyse(
    model: &KinematicModel,
    p: &[f64],
    obs: &[Observation],
    code: GroupSet,
    tolerance: f64,
    sigma_um: f64,
) -> Result<(CodeIdentifiability, Vec<usize>, Vec<Vec<f64>>)> {
    let cols = model.params.selected(code);
    let j = jacobian(model, p, obs, &cols);
    let jf = faer::Mat::from_fn(j.nrows(), j.ncols(), |a, b| j[(a, b)]);
    let zeros = vec![0.0; j.nrows()];
    // The registration first, as in the identification's rank analysis.
    let first: Vec<bool> = cols
        .iter()
        .map(|&c| model.params.params[c].registration)
        .collect();
    let h = hfti_taking_first(jf.as_ref(), &zeros, tolerance, &first)?;
    let identified: Vec<usize> = h.perm[..h.rank].iter().map(|&k| cols[k]).collect();
    let dependent: Vec<String> = h
        .dependent()
        .iter()
        .map(|&k| model.params.params[cols[k]].name.clone())
        .collect();
    let svd = j.clone().svd(false, false);
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let sv: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
    // The identified columns: condition, O1–O4, covariance.
    let ji = jacobian(model, p, obs, &identified);
    let svi = ji.clone().svd(false, false).singular_values;
    let ob = Observability::from_singular_values(svi.as_slice(), obs.len());
    let jif = faer::Mat::from_fn(ji.nrows(), ji.ncols(), |a, b| ji[(a, b)]);
    let invf = inverse_normal(jif.as_ref(), tolerance)?;
    let inv = DMatrix::from_fn(invf.nrows(), invf.ncols(), |a, b| invf[(a, b)]);
    let null_space = null_space(model, &j, &ji, &inv, &cols, &identified, &h.dependent());
    let predicted_std = identified
        .iter()
        .enumerate()
        .map(|(a, &pi)| {
            let q = &model.params.params[pi];
            let s_units = sigma_um * inv[(a, a)].sqrt();
            PredictedStd {
                name: q.name.clone(),
                std: s_units * q.scale,
                tcp_mm: s_units * 1e-3,
            }
        })
        .collect();
    let n = identified.len();
    let corr: Vec<Vec<f64>> = (0..n)
        .map(|a| {
            (0..n)
                .map(|b| inv[(a, b)] / (inv[(a, a)] * inv[(b, b)]).sqrt())
                .collect()
        })
        .collect();
    let cond = if ob.o2 > 0.0 {
        1.0 / ob.o2
    } else {
        f64::INFINITY
    };
    Ok((
        CodeIdentifiability {
            code: code.code(),
            parameters: cols.len(),
            rank: h.rank,
            condition_number: cond,
            o1: ob.o1,
            o2: ob.o2,
            o3: ob.o3,
            o4: ob.o4,
            unidentifiable: dependent,
            null_space,
            singular_values: sv,
            predicted_std,
        },
        identified,
        corr,
    ))
}

/// The same code at the parameters identified on sampled true robots: the
/// range of rank, condition number and O1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AtRobots {
    /// Code.
    pub code: String,
    /// Robots analysed.
    pub robots: usize,
    /// Robots whose calibration or analysis failed (left out of the
    /// ranges; with none analysed the ranges are empty, not infinite).
    pub failed: usize,
    /// Smallest pseudo-rank.
    pub rank_min: usize,
    /// Largest pseudo-rank.
    pub rank_max: usize,
    /// Smallest condition number.
    pub condition_min: f64,
    /// Largest condition number.
    pub condition_max: f64,
    /// Smallest O1.
    #[serde(rename = "O1_min")]
    pub o1_min: f64,
    /// Largest O1.
    #[serde(rename = "O1_max")]
    pub o1_max: f64,
}

/// Summarises per-robot analyses of one code (`failed` robots left out).
pub fn at_robots(code: GroupSet, per: &[CodeIdentifiability], failed: usize) -> AtRobots {
    let f = |g: &dyn Fn(&CodeIdentifiability) -> f64| {
        per.iter()
            .map(g)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
                (a.0.min(v), a.1.max(v))
            })
    };
    let (c0, c1) = f(&|c| c.condition_number);
    let (o0, o1) = f(&|c| c.o1);
    AtRobots {
        code: code.code(),
        robots: per.len(),
        failed,
        rank_min: per.iter().map(|c| c.rank).min().unwrap_or(0),
        rank_max: per.iter().map(|c| c.rank).max().unwrap_or(0),
        condition_min: c0,
        condition_max: c1,
        o1_min: o0,
        o1_max: o1,
    }
}

/// The scenario's predicted measuring noise per coordinate (µm): the
/// theodolites' predicted covariance (or the tracker's σ) averaged over the
/// points of `obs`.
pub fn measuring_sigma_um(sc: &Scenario, obs: &[Observation]) -> f64 {
    let c = sc.cell.measuring_setup(0);
    if let Some(m) = &c.mocap {
        return m.sigma * 1e6;
    }
    if let Some(t) = &c.tracker {
        let d = obs
            .iter()
            .flat_map(|o| o.points.iter().flatten())
            .map(|x| (c.base.transform_point(x) - t.position).norm())
            .sum::<f64>()
            / obs.len().max(1) as f64;
        let s2 = (t.sigma_distance.powi(2) + 2.0 * (d * t.sigma_angle).powi(2)) / 3.0;
        return s2.sqrt() * 1e6;
    }
    let mut s = 0.0;
    let mut n = 0;
    for x in obs.iter().flat_map(|o| o.points.iter().flatten()) {
        let cov = c.system.predicted_covariance(&c.base.transform_point(x));
        s += (cov.trace() / 3.0).sqrt();
        n += 1;
    }
    if n == 0 { 0.0 } else { s / n as f64 * 1e6 }
}
