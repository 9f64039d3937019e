//! Gauss–Newton identification with HFTI steps, model-based column scaling,
//! Armijo backtracking line search and model-based stopping (docs/DESIGN.md §3;
//! Dennis & Schnabel, *Numerical Methods for Unconstrained Optimization*, 1983,
//! algorithm A6.3.1).

use crate::error::{Error, Result};
use crate::identify::solve::hfti::{Hfti, hfti, hfti_taking_first};
use faer::Mat;
use serde::Serialize;

/// A nonlinear least-squares problem in scaled form: residuals in units of the
/// TCP scale (µm) and the Jacobian with columns scaled so that a unit step moves
/// a parameter by its scale.
pub trait LeastSquares {
    /// Number of residuals.
    fn rows(&self) -> usize;
    /// Scaled residuals at `p`.
    fn residuals(&self, p: &[f64], out: &mut Vec<f64>);
    /// Scaled residuals and scaled Jacobian for the parameters `cols`.
    fn jacobian(&self, p: &[f64], cols: &[usize], jac: &mut Mat<f64>, res: &mut Vec<f64>);
    /// Scale of every parameter (parameter units per scaled unit).
    fn scales(&self) -> Vec<f64>;
    /// Whether parameter `param` is taken first by the rank analysis: of
    /// exactly dependent parameters, such a one is identified and the others
    /// reported ([`hfti_taking_first`]). The calibration problems mark the
    /// registration (base frame, measured points); by default none.
    fn taken_first(&self, param: usize) -> bool {
        let _ = param;
        false
    }
}

/// Options of the identification.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GnOptions {
    /// Absolute pseudo-rank tolerance `τ` on `|R_jj|` of the scaled Jacobian: a
    /// parameter whose independent effect over all residuals is below `τ` µm per
    /// scale unit (≈ 1 µm of TCP effect) is unidentifiable.
    pub rank_tolerance: f64,
    /// Converged when every parameter change is below this many scale units.
    pub step_tolerance: f64,
    /// Converged when the RMS of the predicted TCP change of a step is below
    /// this fraction of the RMS residual (far below the measurement noise).
    pub predicted_change_tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Cap on residual evaluations (line search included).
    pub max_evaluations: usize,
}

impl Default for GnOptions {
    fn default() -> Self {
        GnOptions {
            rank_tolerance: 1e-3,
            step_tolerance: 1e-2,
            predicted_change_tolerance: 1e-3,
            max_iterations: 50,
            max_evaluations: 500,
        }
    }
}

/// Why the iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// Every parameter change was below the step tolerance (converged).
    ParameterChangeBelowTolerance,
    /// The predicted TCP change was far below the residual level (converged).
    PredictedChangeBelowNoise,
    /// The Gauss–Newton direction gave no descent: at a minimum (converged).
    NoDescentDirection,
    /// The line search could not decrease the objective (not converged).
    LineSearchFailed,
    /// The iteration cap was reached (not converged).
    IterationCap,
    /// The evaluation cap was reached (not converged).
    EvaluationCap,
    /// Nothing to identify.
    NoParameters,
}

impl Termination {
    /// Whether the termination means convergence.
    pub fn converged(self) -> bool {
        matches!(
            self,
            Termination::ParameterChangeBelowTolerance
                | Termination::PredictedChangeBelowNoise
                | Termination::NoDescentDirection
                | Termination::NoParameters
        )
    }
}

/// Result of [`identify`].
#[derive(Debug, Clone)]
pub struct GnResult {
    /// Final parameter vector (all parameters).
    pub p: Vec<f64>,
    /// Parameters that were identified (free and independent), in `free` order.
    pub identified: Vec<usize>,
    /// Free parameters found dependent by the rank analysis, kept at their start values.
    pub unidentifiable: Vec<usize>,
    /// Pseudo-rank of the scaled Jacobian of the free parameters.
    pub rank: usize,
    /// Why the iteration stopped.
    pub termination: Termination,
    /// Gauss–Newton iterations done.
    pub iterations: usize,
    /// Residual evaluations (Jacobians included).
    pub evaluations: usize,
    /// HFTI of the scaled Jacobian at the last linearisation point (which
    /// differs from the solution by less than the last step); its pivot
    /// positions `..rank` are the identified columns.
    pub final_qr: Hfti,
    /// Parameter index of every column of `final_qr`.
    pub final_cols: Vec<usize>,
    /// Final scaled residuals (at `p`).
    pub final_residuals: Vec<f64>,
    /// `|R_jj|` of the rank analysis, in pivot order, with the parameter index.
    pub rank_spectrum: Vec<(usize, f64)>,
    /// Wall time of the first Jacobian and the rank analysis (its HFTI), ms;
    /// the rest of the call is the iterations.
    pub rank_analysis_ms: f64,
}

impl GnResult {
    /// `(J_sᵀ J_s)⁻¹` of the identified parameters in scaled units, as
    /// (parameter indices, matrix) in the same order.
    pub fn scaled_covariance_factor(&self) -> (Vec<usize>, Mat<f64>) {
        let k = self.final_qr.rank;
        let cols = self.final_qr.perm[..k]
            .iter()
            .map(|&j| self.final_cols[j])
            .collect();
        (cols, self.final_qr.inverse_normal_matrix())
    }

    /// Standard deviation of identified parameter `i` (SI), `σ √[(J_sᵀJ_s)⁻¹]_ii`
    /// times its `scale`, `sigma` the noise per coordinate in scale units;
    /// `None` if `i` was not identified.
    pub fn std_of(&self, i: usize, sigma: f64, scale: f64) -> Option<f64> {
        let (cols, inv) = self.scaled_covariance_factor();
        let a = cols.iter().position(|&c| c == i)?;
        Some(sigma * inv[(a, a)].sqrt() * scale)
    }
}

fn half_sq(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// Identifies the parameters `free` of `problem`, starting from `p0`.
///
/// 1. Rank analysis: HFTI of the scaled Jacobian at `p0`; the pivoted-out
///    columns are unidentifiable and stay at their start values. The same
///    factorisation gives the first step (the basic solution over the
///    independent columns).
/// 2. Gauss–Newton on the identified parameters: HFTI step, Armijo
///    backtracking (quadratic, then cubic interpolation, each step between a
///    tenth and a half of the previous one), model-based stopping, iteration
///    and evaluation caps. The full step is tried with a Jacobian evaluation,
///    which is the next linearisation when it is accepted.
pub fn identify(
    problem: &dyn LeastSquares,
    p0: &[f64],
    free: &[usize],
    opts: &GnOptions,
) -> Result<GnResult> {
    let t0 = std::time::Instant::now();
    let rows = problem.rows();
    check_start(rows, p0, free)?;
    let scales = problem.scales();
    let mut p = p0.to_vec();
    let mut jac = Mat::<f64>::zeros(0, 0);
    let mut res = Vec::new();
    problem.jacobian(&p, free, &mut jac, &mut res);
    if res.iter().any(|v| !v.is_finite()) {
        return Err(Error::Identification(
            "residuals at the start are not finite".into(),
        ));
    }
    let mut evaluations = 1;
    let neg: Vec<f64> = res.iter().map(|v| -v).collect();
    let first: Vec<bool> = free.iter().map(|&i| problem.taken_first(i)).collect();
    let mut qr = hfti_taking_first(jac.as_ref(), &neg, opts.rank_tolerance, &first)?;
    let rank_analysis_ms = t0.elapsed().as_secs_f64() * 1e3;
    let rank = qr.rank;
    let rank_spectrum: Vec<(usize, f64)> = qr
        .perm
        .iter()
        .zip(&qr.r_diag)
        .map(|(&j, &d)| (free[j], d))
        .collect();
    let mut unidentifiable: Vec<usize> = qr.dependent().iter().map(|&j| free[j]).collect();
    unidentifiable.sort_unstable();
    let identified: Vec<usize> = free
        .iter()
        .copied()
        .filter(|i| !unidentifiable.contains(i))
        .collect();
    // Step over `cols` (parameter indices); first the basic solution over `free`.
    let mut cols: Vec<usize> = free.to_vec();
    let mut delta = qr.basic_solution();
    let mut termination = Termination::NoParameters;
    let mut iterations = 0;
    let mut tjac = Mat::<f64>::zeros(0, 0);
    let mut tres = Vec::new();
    let mut ptry = p.clone();
    while !identified.is_empty() {
        if iterations >= opts.max_iterations {
            termination = Termination::IterationCap;
            break;
        }
        let f0 = half_sq(&res);
        // Predicted change J δ and the slope ∇f·δ = rᵀ J δ.
        let jd = predicted_change(&jac, &delta, rows);
        let slope: f64 = res.iter().zip(&jd).map(|(a, b)| a * b).sum();
        if let Some(t) = stop_before_step(&delta, &jd, f0, slope, opts) {
            termination = t;
            break;
        }
        // Line search on λ.
        let mut lambda = 1.0;
        let mut prev: Option<(f64, f64)> = None; // (λ, f) of the previous trial
        let mut accepted = None;
        loop {
            if evaluations >= opts.max_evaluations {
                termination = Termination::EvaluationCap;
                break;
            }
            for (c, &i) in cols.iter().enumerate() {
                ptry[i] = p[i] + lambda * delta[c] * scales[i];
            }
            if prev.is_none() {
                problem.jacobian(&ptry, &identified, &mut tjac, &mut tres);
            } else {
                problem.residuals(&ptry, &mut tres);
            }
            evaluations += 1;
            let f = half_sq(&tres);
            if f.is_finite() && f <= f0 + 1e-4 * lambda * slope {
                accepted = Some(lambda);
                break;
            }
            let next = backtrack(lambda, f, f0, slope, prev);
            prev = Some((lambda, f));
            lambda = next;
            if lambda < 1e-10 {
                termination = Termination::LineSearchFailed;
                break;
            }
        }
        if accepted.is_none() {
            break;
        }
        for &i in &cols {
            p[i] = ptry[i];
        }
        iterations += 1;
        if prev.is_none() {
            std::mem::swap(&mut jac, &mut tjac);
            std::mem::swap(&mut res, &mut tres);
        } else {
            std::mem::swap(&mut res, &mut tres);
            problem.jacobian(&p, &identified, &mut jac, &mut res);
            evaluations += 1;
        }
        let neg: Vec<f64> = res.iter().map(|v| -v).collect();
        qr = hfti(jac.as_ref(), &neg, opts.rank_tolerance)?;
        cols.clone_from(&identified);
        delta = qr.x.clone();
    }
    if identified.is_empty() {
        // Nothing identified: the residuals at the start are the result.
        problem.residuals(&p, &mut res);
    }
    Ok(GnResult {
        p,
        identified,
        unidentifiable,
        rank,
        termination,
        iterations,
        evaluations,
        final_qr: qr,
        final_cols: cols,
        final_residuals: res,
        rank_spectrum,
        rank_analysis_ms,
    })
}

/// The problem must have at least as many residuals as free parameters
/// and a finite start.
fn check_start(rows: usize, p0: &[f64], free: &[usize]) -> Result<()> {
    if free.len() > rows {
        return Err(Error::Identification(format!(
            "{rows} residuals for {} parameters: at least as many residuals as parameters are needed",
            free.len()
        )));
    }
    if p0.iter().any(|v| !v.is_finite()) {
        return Err(Error::Identification(
            "start parameters are not finite".into(),
        ));
    }
    Ok(())
}

/// The predicted change of the residuals `J δ` of the step `delta`.
fn predicted_change(jac: &Mat<f64>, delta: &[f64], rows: usize) -> Vec<f64> {
    let mut jd = vec![0.0; rows];
    for (c, d) in delta.iter().enumerate() {
        if *d != 0.0 {
            let col = jac.col(c);
            for (i, v) in jd.iter_mut().enumerate() {
                *v += col[i] * d;
            }
        }
    }
    jd
}

/// Model-based stopping on the step just computed (at `p`, objective
/// `f0`): every parameter change below its tolerance in scale units, or a
/// predicted TCP change far below the residual level, or no descent. The
/// step is then not taken.
fn stop_before_step(
    delta: &[f64],
    jd: &[f64],
    f0: f64,
    slope: f64,
    opts: &GnOptions,
) -> Option<Termination> {
    let rows = jd.len();
    let max_step = delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    let rms_pred = (jd.iter().map(|v| v * v).sum::<f64>() / rows as f64).sqrt();
    let rms_res = (2.0 * f0 / rows as f64).sqrt();
    if max_step < opts.step_tolerance {
        Some(Termination::ParameterChangeBelowTolerance)
    } else if rms_pred < opts.predicted_change_tolerance * rms_res {
        Some(Termination::PredictedChangeBelowNoise)
    } else if slope >= 0.0 {
        Some(Termination::NoDescentDirection)
    } else {
        None
    }
}

/// The next step length after `lambda` failed the Armijo test with
/// objective `f` (start `f0`, slope `slope`): the minimiser of the quadratic
/// through f0, slope and (λ, f) on the first backtrack, of the cubic through
/// the last two trials after (Dennis & Schnabel, *Numerical Methods for
/// Unconstrained Optimization*, §6.3.2), kept within [0.1 λ, 0.5 λ].
fn backtrack(lambda: f64, f: f64, f0: f64, slope: f64, prev: Option<(f64, f64)>) -> f64 {
    let next = if !f.is_finite() {
        0.1 * lambda
    } else {
        match prev {
            None => -slope / (2.0 * (f - f0 - slope)),
            Some((lp, fp)) => {
                // Cubic through f0, slope, (λ, f), (λp, fp).
                let r1 = f - f0 - lambda * slope;
                let r2 = fp - f0 - lp * slope;
                let d = lambda - lp;
                let a = (r1 / (lambda * lambda) - r2 / (lp * lp)) / d;
                let b = (-lp * r1 / (lambda * lambda) + lambda * r2 / (lp * lp)) / d;
                if a.abs() < 1e-300 {
                    -slope / (2.0 * b)
                } else {
                    let disc = b * b - 3.0 * a * slope;
                    (-b + disc.max(0.0).sqrt()) / (3.0 * a)
                }
            }
        }
    };
    let next = if next.is_finite() { next } else { 0.1 * lambda };
    next.clamp(0.1 * lambda, 0.5 * lambda)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exponential fit y = a exp(b t) + c: recovers known parameters; a
    /// duplicated parameter is found dependent and kept at its start.
    struct Exp {
        t: Vec<f64>,
        y: Vec<f64>,
    }
    impl Exp {
        fn model(p: &[f64], t: f64) -> f64 {
            // p[3] enters exactly like p[2]: c + d.
            p[0] * (p[1] * t).exp() + p[2] + p[3]
        }
    }
    impl LeastSquares for Exp {
        fn rows(&self) -> usize {
            self.t.len()
        }
        fn residuals(&self, p: &[f64], out: &mut Vec<f64>) {
            out.clear();
            out.extend(
                self.t
                    .iter()
                    .zip(&self.y)
                    .map(|(t, y)| Self::model(p, *t) - y),
            );
        }
        fn jacobian(&self, p: &[f64], cols: &[usize], jac: &mut Mat<f64>, res: &mut Vec<f64>) {
            self.residuals(p, res);
            *jac = Mat::from_fn(self.t.len(), cols.len(), |i, j| {
                let t = self.t[i];
                match cols[j] {
                    0 => (p[1] * t).exp(),
                    1 => p[0] * t * (p[1] * t).exp(),
                    _ => 1.0,
                }
            });
        }
        fn scales(&self) -> Vec<f64> {
            vec![1.0; 4]
        }
    }

    #[test]
    fn recovers_known_parameters_and_reports_dependence() {
        let truth = [2.0, -0.7, 0.5, 0.0];
        let t: Vec<f64> = (0..30).map(|i| i as f64 * 0.2).collect();
        let y: Vec<f64> = t.iter().map(|t| Exp::model(&truth, *t)).collect();
        let pb = Exp { t, y };
        // Unit scales here, so the step tolerance is set far below them.
        let opts = GnOptions {
            step_tolerance: 1e-10,
            ..GnOptions::default()
        };
        let r = identify(&pb, &[1.0, -0.2, 0.0, 0.0], &[0, 1, 2, 3], &opts).unwrap();
        assert!(r.termination.converged(), "{:?} {:?}", r.termination, r.p);
        assert_eq!(r.rank, 3);
        assert_eq!(r.unidentifiable.len(), 1);
        let dep = r.unidentifiable[0];
        assert!(dep == 2 || dep == 3);
        assert_eq!(r.p[dep], 0.0, "dependent parameter kept at its start value");
        assert!(
            (r.p[0] - 2.0).abs() < 1e-8 && (r.p[1] + 0.7).abs() < 1e-8,
            "{:?} {:?} {}",
            r.p,
            r.termination,
            r.iterations
        );
        assert!((r.p[2] + r.p[3] - 0.5).abs() < 1e-8);
    }

    /// Rosenbrock's residuals `[10 (x₂ − x₁²), 1 − x₁]` from (−1.2, 1): the full
    /// Gauss–Newton steps overshoot in the curved valley, so the line search
    /// must backtrack; it converges to (1, 1).
    struct Rosenbrock;
    impl LeastSquares for Rosenbrock {
        fn rows(&self) -> usize {
            2
        }
        fn residuals(&self, p: &[f64], out: &mut Vec<f64>) {
            out.clear();
            out.extend([10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0]]);
        }
        fn jacobian(&self, p: &[f64], cols: &[usize], jac: &mut Mat<f64>, res: &mut Vec<f64>) {
            self.residuals(p, res);
            let full = [[-20.0 * p[0], 10.0], [-1.0, 0.0]];
            *jac = Mat::from_fn(2, cols.len(), |i, j| full[i][cols[j]]);
        }
        fn scales(&self) -> Vec<f64> {
            vec![1.0; 2]
        }
    }

    #[test]
    fn line_search_handles_a_curved_valley() {
        let pb = Rosenbrock;
        let opts = GnOptions {
            step_tolerance: 1e-12,
            predicted_change_tolerance: 0.0,
            ..GnOptions::default()
        };
        let r = identify(&pb, &[-1.2, 1.0], &[0, 1], &opts).unwrap();
        assert!(r.termination.converged(), "{:?}", r.termination);
        assert!(
            (r.p[0] - 1.0).abs() < 1e-8 && (r.p[1] - 1.0).abs() < 1e-8,
            "{:?}",
            r.p
        );
        // The first full step (to x₂ = −3.84) raises f from 12.1 to 1171: backtracked.
        assert!(
            r.evaluations > r.iterations + 1,
            "{} evaluations, {} iterations",
            r.evaluations,
            r.iterations
        );
    }

    #[test]
    fn too_few_residuals_is_an_error() {
        let pb = Exp {
            t: vec![0.0, 1.0],
            y: vec![1.0, 2.0],
        };
        let e = identify(
            &pb,
            &[1.0, 0.0, 0.0, 0.0],
            &[0, 1, 2],
            &GnOptions::default(),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("2 residuals for 3 parameters"),
            "{e}"
        );
    }
}
