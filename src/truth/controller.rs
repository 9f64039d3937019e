//! The robot controller: it knows only its model (the nominal one, or a
//! calibrated one for compensation) and turns target positions of a measured
//! point into motor encoder values by inverse kinematics, or passes joint
//! targets through its nominal gear.
//!
//! Inverse kinematics here is numerical: Levenberg–Marquardt on the motor
//! values `h` for the position of one point, `min ‖T(p, h) − X‖² + μ‖h − h₀‖²`,
//! from the current configuration `h₀` (the small `μ` picks the solution of
//! the redundant position-only problem nearest to it). The closed forms for a
//! spherical-wrist 6R arm and a SCARA are not written yet.

use crate::error::{Error, Result};
use crate::identify::problem::{CalibrationProblem, Observation};
use crate::model::KinematicModel;
use nalgebra::{DMatrix, DVector, Point3};

/// Options of the inverse kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Converged when the position error is below this (m).
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Weight of the distance to the start configuration, per metre of
    /// remaining position error.
    pub regularisation: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            tolerance: 1e-10,
            max_iterations: 100,
            regularisation: 1e-3,
        }
    }
}

/// Position of point `k` at motor values `h` under `model` and parameters `p`.
pub fn forward(model: &KinematicModel, p: &[f64], h: &[f64], k: usize) -> Point3<f64> {
    let n = model.chain.tools.len();
    let obs = [Observation {
        q: h.to_vec(),
        points: (0..n).map(|i| (i == k).then(Point3::origin)).collect(),
        line: 0,
    }];
    let mut r = Vec::new();
    CalibrationProblem::new(model, &obs).residuals_m(p, &mut r);
    Point3::new(r[0], r[1], r[2])
}

/// Motor values that put point `k` at `target`, starting from `h0`.
pub fn inverse(
    model: &KinematicModel,
    p: &[f64],
    target: &Point3<f64>,
    k: usize,
    h0: &[f64],
    opts: &IkOptions,
) -> Result<Vec<f64>> {
    let n = h0.len();
    let mut h = h0.to_vec();
    let mut lambda = 1e-3;
    let err = |h: &[f64]| forward(model, p, h, k) - target;
    let mut e = err(&h);
    for _ in 0..opts.max_iterations {
        if e.norm() < opts.tolerance {
            return check_limits(model, h);
        }
        // Jacobian by central differences in h (n small).
        let mut j = DMatrix::<f64>::zeros(3, n);
        for c in 0..n {
            let d = 1e-7;
            let mut a = h.clone();
            let mut b = h.clone();
            a[c] += d;
            b[c] -= d;
            let col = (forward(model, p, &a, k) - forward(model, p, &b, k)) / (2.0 * d);
            j.set_column(c, &col);
        }
        let reg: DVector<f64> = DVector::from_iterator(n, h.iter().zip(h0).map(|(a, b)| a - b));
        // The pull toward h₀ fades with the error (per metre of error), so
        // that it selects a solution without biasing it.
        let mu = opts.regularisation * e.norm();
        loop {
            let a = j.transpose() * &j + DMatrix::identity(n, n) * (lambda + mu);
            let g = j.transpose() * DVector::from_column_slice(e.as_slice()) + &reg * mu;
            let Some(step) = a.lu().solve(&(-g)) else {
                return Err(Error::Simulation(
                    "inverse kinematics: singular system".into(),
                ));
            };
            let trial: Vec<f64> = h.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            let et = err(&trial);
            if et.norm() < e.norm() {
                h = trial;
                e = et;
                lambda = (lambda * 0.3).max(1e-12);
                break;
            }
            lambda *= 10.0;
            if lambda > 1e8 {
                return Err(Error::Simulation(format!(
                    "inverse kinematics did not converge: {:.3e} m from the target",
                    e.norm()
                )));
            }
        }
    }
    if e.norm() < opts.tolerance {
        return check_limits(model, h);
    }
    Err(Error::Simulation(format!(
        "inverse kinematics: {} iterations, still {:.3e} m from the target",
        opts.max_iterations,
        e.norm()
    )))
}

fn check_limits(model: &KinematicModel, h: Vec<f64>) -> Result<Vec<f64>> {
    let q = model.nominal_joint_values(&h);
    for (j, v) in model.chain.joints.iter().zip(&q) {
        if let Some([lo, hi]) = j.limits
            && !(lo..=hi).contains(v)
        {
            return Err(Error::Simulation(format!(
                "inverse kinematics: joint '{}' at {v:.6} outside its limits [{lo}, {hi}]",
                j.name
            )));
        }
    }
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::describe::load_robot;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Targets reached from nearby starts to 0.1 nm, on both bundled robots
    /// (gear couplings and the screw included).
    #[test]
    fn inverse_kinematics_round_trip() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for name in ["six_axis", "scara"] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join(format!("scenarios/robots/{name}.toml"));
            let model = KinematicModel::new(load_robot(&path, None, None).unwrap(), name).unwrap();
            let p = model.params.nominal();
            for _ in 0..10 {
                let h0: Vec<f64> = model
                    .chain
                    .joints
                    .iter()
                    .map(|j| {
                        let [lo, hi] = j.limits.unwrap_or([-2.0, 2.0]);
                        let (lo, hi) = (lo.max(-2.0), hi.min(2.0));
                        lo + (hi - lo) * rng.random_range(0.3..0.7)
                    })
                    .collect();
                let h1: Vec<f64> = h0
                    .iter()
                    .map(|v| v + rng.random_range(-0.05..0.05))
                    .collect();
                let target = forward(&model, &p, &h1, 0);
                let h = inverse(&model, &p, &target, 0, &h0, &IkOptions::default()).unwrap();
                let e = (forward(&model, &p, &h, 0) - target).norm();
                assert!(e < 1e-10, "{name}: {e:e} m");
            }
        }
    }
}
