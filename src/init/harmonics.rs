//! What a real calibration leaves beyond its instrument, given to the
//! truth as the higher harmonics of the gears' transmission error
//! (`truth.harmonics_deg`; docs/DESIGN.md §4.3).
//!
//! The real identification's residual per coordinate, `σ̂` (its RSS over
//! `n − r` degrees of freedom), holds the instrument's noise `σ_i` and
//! what the calibration's model does not fit. The truth gets the latter as
//! the 2nd to 4th harmonics of every revolute joint's transmission error
//! (`truth::sim::TrueGear`), each cos and sin coefficient `N(0, σ_h²)`: no
//! model code has them, so no code removes them, as none removed the real
//! residual. Their displacement at the identification poses is linear in
//! the coefficients, `d = H c` (column `(j, m, cos|sin)` of `H` is
//! `∂x/∂q_j · cos(m q_j)` or `· sin(m q_j)` at every pose and point), and
//! the fit of the calibration's code (Jacobian `J`) absorbs its projection
//! on `J`'s columns, so the expected residual sum of squares is
//! `σ_i² (n − r) + σ_h² ‖(I − P_J) H‖_F²`. Equal to the real one,
//! `σ̂² (n − r)`:
//!
//! `σ_h² = (σ̂² − σ_i²) (n − r) / ‖(I − P_J) H‖_F²`.
//!
//! The form (harmonics of the gears) is assumed, not identified: the
//! gears' transmission error is the joint error the paper's eccentricity
//! term models to first order (Duelen & Schröer 1991), and the higher
//! orders are what it does not fit; only the size is measured.

use crate::error::Result;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use crate::model::KinematicModel;
use crate::model::params::GroupSet;
use crate::model::polygon::JointKind;
use crate::truth::sampler::HIGHEST_HARMONIC;
use nalgebra::DMatrix;

/// Joint step of the central differences (rad).
const STEP: f64 = 1e-6;

/// The harmonics' size for a real calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonics {
    /// `σ_h` (rad).
    pub sigma: f64,
    /// The share of such harmonics the code's fit absorbs at the poses,
    /// `1 − ‖(I − P_J) H‖² / ‖H‖²`.
    pub absorbed: f64,
}

/// [`Harmonics`] for a residual `sigma_hat_m` (m per coordinate) of the
/// code `code` against the instrument's `sigma_inst_m`, at the
/// identification poses of `poses_csv` (the calibration's `poses.csv`), for
/// the robot `model`; `None` where nothing is left beyond the instrument,
/// or without revolute joints or identification poses.
pub fn harmonics_for(
    model: &KinematicModel,
    poses_csv: &str,
    code: &str,
    sigma_hat_m: f64,
    sigma_inst_m: f64,
) -> Result<Option<Harmonics>> {
    let excess = sigma_hat_m.powi(2) - sigma_inst_m.powi(2);
    let poses =
        crate::scenario::procedure::parse_pose_file("--truth-from", "poses.csv", poses_csv, model)?;
    let revolute: Vec<usize> = (0..model.chain.dof())
        .filter(|&j| model.chain.joints[j].kind == JointKind::Revolute)
        .collect();
    let k_points = model.chain.tools.len();
    if excess <= 0.0 || revolute.is_empty() || poses.identification.is_empty() || k_points == 0 {
        return Ok(None);
    }
    let p = model.params.nominal();
    let obs: Vec<Observation> = poses
        .identification
        .iter()
        .map(|h| Observation {
            q: h.clone(),
            points: model.points(&p, h).into_iter().map(Some).collect(),
            line: 0,
            approach: Vec::new(),
        })
        .collect();
    let cols = model.params.selected(GroupSet::parse(code)?);
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = Vec::new();
    CalibrationProblem::new(model, &obs).scaled_jacobian(&p, &cols, &mut jac, &mut res);
    let rows = jac.nrows();
    let j = DMatrix::from_fn(rows, jac.ncols(), |r, c| jac[(r, c)]);
    let orders = HIGHEST_HARMONIC - 1;
    let mut h = DMatrix::<f64>::zeros(rows, revolute.len() * orders * 2);
    for (pose, hv) in poses.identification.iter().enumerate() {
        let q = model.nominal_joint_values(hv);
        for (ji, &jj) in revolute.iter().enumerate() {
            let (mut up, mut down) = (q.clone(), q.clone());
            up[jj] += STEP;
            down[jj] -= STEP;
            for k in 0..k_points {
                let d = (model.chain.point(&p, &up, k) - model.chain.point(&p, &down, k))
                    / (2.0 * STEP);
                for m in 0..orders {
                    let a = (m + 2) as f64 * q[jj];
                    for (s, f) in [a.cos(), a.sin()].into_iter().enumerate() {
                        let col = (ji * orders + m) * 2 + s;
                        for c in 0..3 {
                            h[(3 * (pose * k_points + k) + c, col)] = d[c] * f;
                        }
                    }
                }
            }
        }
    }
    // P_J through the left singular vectors of J's numerical range.
    let svd = j.svd(true, false);
    let smax = svd.singular_values.max();
    let u = svd.u.expect("U was asked for");
    let keep: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] > smax * 1e-10)
        .collect();
    let rank = keep.len();
    let u_r = u.select_columns(&keep);
    let left = &h - &u_r * (u_r.transpose() * &h);
    let (total, unfitted) = (h.norm_squared(), left.norm_squared());
    if unfitted <= 0.0 {
        return Ok(None);
    }
    Ok(Some(Harmonics {
        sigma: (excess * rows.saturating_sub(rank) as f64 / unfitted).sqrt(),
        absorbed: 1.0 - unfitted / total,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robot_toml::parse_toml;
    use crate::test_support::SIX_R;
    use crate::truth::sim::TrueGear;
    use rand::RngExt;
    use rand_distr::{Distribution, Normal};

    /// The sizing inverts itself through the truth's own harmonics: draws
    /// of `TrueGear` harmonics with a known σ, moved through the chain and
    /// fitted by the kinematic code's Jacobian (least squares), leave a mean
    /// residual from which `harmonics_for` gives that σ back.
    #[test]
    fn sizing_recovers_the_drawn_harmonics() {
        let model = KinematicModel::new(parse_toml(SIX_R, "t.toml").unwrap(), "t.toml").unwrap();
        let n = model.chain.dof();
        let mut rng = crate::seeds::rng(7, 0, "test.harmonics");
        let names: Vec<String> = model.chain.joints.iter().map(|j| j.name.clone()).collect();
        let mut csv = format!("{},split\n", names.join(","));
        let mut qs = Vec::new();
        for _ in 0..60 {
            let q: Vec<f64> = (0..n).map(|_| rng.random_range(-1.5..1.5)).collect();
            let cells: Vec<String> = q.iter().map(|v| format!("{v:.12}")).collect();
            csv.push_str(&format!("{},ident\n", cells.join(",")));
            qs.push(q);
        }
        let p = model.params.nominal();
        let cols = model.params.selected(GroupSet::parse("00001").unwrap());
        let obs: Vec<Observation> = qs
            .iter()
            .map(|q| Observation {
                q: model.nominal_motor_values(q).unwrap(),
                points: model
                    .points(&p, &model.nominal_motor_values(q).unwrap())
                    .into_iter()
                    .map(Some)
                    .collect(),
                line: 0,
                approach: Vec::new(),
            })
            .collect();
        let mut jac = faer::Mat::zeros(0, 0);
        CalibrationProblem::new(&model, &obs).scaled_jacobian(&p, &cols, &mut jac, &mut Vec::new());
        let j = DMatrix::from_fn(jac.nrows(), jac.ncols(), |r, c| jac[(r, c)]);
        let svd = j.clone().svd(true, true);
        let rank = svd.rank(svd.singular_values.max() * 1e-10);
        let sigma = 0.01f64.to_radians();
        let normal = Normal::new(0.0, sigma).unwrap();
        let (draws, mut rss) = (300, 0.0);
        for _ in 0..draws {
            let mut gear = TrueGear::identity(n);
            gear.harmonics = (0..n)
                .map(|_| {
                    (2..=HIGHEST_HARMONIC)
                        .map(|_| [normal.sample(&mut rng), normal.sample(&mut rng)])
                        .collect()
                })
                .collect();
            let mut d = Vec::new();
            for q in &qs {
                let mut g = vec![0.0; n];
                gear.output(q, &mut g);
                for k in 0..model.chain.tools.len() {
                    let e = model.chain.point(&p, &g, k) - model.chain.point(&p, q, k);
                    d.extend([e.x, e.y, e.z]);
                }
            }
            let d = nalgebra::DVector::from_vec(d);
            let fit = svd.solve(&d, svd.singular_values.max() * 1e-10).unwrap();
            rss += (&d - &j * fit).norm_squared();
        }
        let rows = j.nrows();
        let inst = 1e-5;
        let sigma_hat = (inst * inst + rss / draws as f64 / (rows - rank) as f64).sqrt();
        let got = harmonics_for(&model, &csv, "00001", sigma_hat, inst)
            .unwrap()
            .unwrap();
        let rel = got.sigma / sigma - 1.0;
        assert!(
            rel.abs() < 0.05,
            "σ_h {} against {sigma}: {rel:+.3}",
            got.sigma
        );
        assert!(got.absorbed > 0.0 && got.absorbed < 1.0, "{}", got.absorbed);
        // Nothing beyond the instrument: nothing to add.
        assert_eq!(
            harmonics_for(&model, &csv, "00001", inst, inst).unwrap(),
            None
        );
    }
}
