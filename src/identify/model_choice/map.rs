//! Prior-informed identification (MAP) with the prior's weight from the
//! evidence (`--select map`).
//!
//! Every identifiable model parameter `j` (the columns the numerical rank
//! analysis keeps: a minimal set, never a redundant component) gets a
//! Gaussian prior on its correction, standard deviation `δ_j / √α` with
//! `δ_j` its plausible size ([`crate::identify::model_choice::significance::ToleranceSize`]);
//! registration parameters (base frame, measured points) stay flat. In
//! scale units `x_j = (p_j − p_j⁰)/s_j` the MAP estimate minimises
//!
//! ```text
//! β ‖r(x)‖² + α Σ_j (x_j / δ_j)²
//! ```
//!
//! (`β = 1/σ²`): the scaled Jacobian gets one row `√(α/β)/δ_j` per
//! parameter, and the Gauss–Newton, the QR and the covariance stay as they
//! are. `α` and `β` are chosen from the identification data alone, by the
//! marginal likelihood (evidence) of the linearised model — MacKay's
//! fixed point (MacKay 1992, "Bayesian interpolation"; Bishop 2006, §3.5.2):
//! with `λ_i` the eigenvalues of `β D S D` (`S` the Schur complement of
//! `JᵀJ` on the prior parameters after the flat ones, `D = diag δ`),
//!
//! ```text
//! γ = Σ λ_i / (λ_i + α),   α ← γ / ‖D⁻¹x‖²,   β ← (N − γ − n_flat) / ‖r‖²
//! ```
//!
//! iterated with refits until `α` moves by less than 1e-3 relative. `γ` is
//! the number of parameters the data determine; per parameter, the share of
//! its posterior precision that comes from the data is
//! `1 − σ_post² / σ_prior²`.

use crate::error::{Error, Result};
use crate::identify::model_choice::significance::{ToleranceSize, sigma_hat};
use crate::identify::solve::gauss_newton::{GnOptions, GnResult, LeastSquares, identify};
use crate::identify::solve::hfti::inverse_normal;
use crate::model::params::Param;
use faer::Mat;
use nalgebra::DMatrix;
use serde::Serialize;

/// A least-squares problem with prior rows appended.
struct WithPrior<'a> {
    inner: &'a dyn LeastSquares,
    /// (parameter, weight per scale unit, centre in parameter units).
    rows: Vec<(usize, f64, f64)>,
    scales: Vec<f64>,
}

impl LeastSquares for WithPrior<'_> {
    fn rows(&self) -> usize {
        self.inner.rows() + self.rows.len()
    }
    fn residuals(&self, p: &[f64], out: &mut Vec<f64>) {
        self.inner.residuals(p, out);
        for &(i, w, c) in &self.rows {
            out.push(w * (p[i] - c) / self.scales[i]);
        }
    }
    fn jacobian(&self, p: &[f64], cols: &[usize], jac: &mut Mat<f64>, res: &mut Vec<f64>) {
        let (mut j0, mut r0) = (Mat::zeros(0, 0), Vec::new());
        self.inner.jacobian(p, cols, &mut j0, &mut r0);
        let m = r0.len();
        *jac = Mat::zeros(m + self.rows.len(), cols.len());
        for c in 0..cols.len() {
            for r in 0..m {
                jac[(r, c)] = j0[(r, c)];
            }
        }
        res.clear();
        res.extend_from_slice(&r0);
        for (k, &(i, w, c)) in self.rows.iter().enumerate() {
            if let Some(col) = cols.iter().position(|&q| q == i) {
                jac[(m + k, col)] = w;
            }
            res.push(w * (p[i] - c) / self.scales[i]);
        }
    }
    fn scales(&self) -> Vec<f64> {
        self.scales.clone()
    }
    fn taken_first(&self, param: usize) -> bool {
        self.inner.taken_first(param)
    }
}

/// The MAP fit and its evidence iteration.
#[derive(Debug, Clone)]
pub struct MapFit {
    /// The final MAP identification (its QR includes the prior rows, so its
    /// covariance is the posterior's).
    pub gn: GnResult,
    /// Prior precision factor `α` (prior standard deviation `δ / √α`).
    pub alpha: f64,
    /// Noise per coordinate `σ = 1/√β`, scale units.
    pub sigma: f64,
    /// Well-determined parameters `γ`.
    pub gamma: f64,
    /// Evidence iterations.
    pub iterations: usize,
    /// The parameters with a prior.
    pub prior: Vec<usize>,
    /// Data residuals at the solution (scaled).
    pub residuals: Vec<f64>,
    /// Log evidence `ln p(y | α, β)` of the linearised model at the solution
    /// (module docs), up to a constant that depends only on the data and the
    /// flat (registration) parameters: comparable between models of the same
    /// data and registration.
    pub log_evidence: f64,
}

/// How the MAP fit chose its prior (`report.json` `map`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapSummary {
    /// `α`: the prior standard deviation is `δ / √α`.
    pub alpha: f64,
    /// `γ`: parameters the data determine.
    pub gamma: f64,
    /// Parameters with a prior.
    pub prior_parameters: usize,
    /// Evidence iterations.
    pub iterations: usize,
    /// Log evidence of the fit (nats, up to a constant shared by the models
    /// of the same data and registration).
    pub log_evidence: f64,
    /// Per parameter with a prior: its prior and posterior standard
    /// deviations (SI) and the share of its posterior precision the data
    /// carry, `1 − σ_post² / σ_prior²` (0: the prior alone, 1: the data).
    pub parameters: Vec<MapParameter>,
}

/// One parameter of a [`MapSummary`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapParameter {
    /// Name.
    pub name: String,
    /// Prior standard deviation `δ / √α` (SI).
    pub prior_std: f64,
    /// Posterior standard deviation (SI).
    pub posterior_std: f64,
    /// `1 − σ_post² / σ_prior²`.
    pub data_share: f64,
}

impl MapFit {
    /// The summary of the fit for the report.
    pub fn summary(&self, params: &[Param], plausible: &ToleranceSize) -> MapSummary {
        let parameters = self
            .prior
            .iter()
            .map(|&i| {
                let q = &params[i];
                let prior_std = plausible.units(q) / self.alpha.sqrt() * q.scale;
                let posterior_std = self.gn.std_of(i, self.sigma, q.scale).unwrap_or(prior_std);
                MapParameter {
                    name: q.name.clone(),
                    prior_std,
                    posterior_std,
                    data_share: 1.0 - (posterior_std / prior_std).powi(2),
                }
            })
            .collect();
        MapSummary {
            alpha: self.alpha,
            gamma: self.gamma,
            prior_parameters: self.prior.len(),
            iterations: self.iterations,
            log_evidence: self.log_evidence,
            parameters,
        }
    }
}

/// MAP identification of `free` from `p0` with the evidence-chosen prior
/// (module docs). `params` describes every parameter.
pub fn fit_map(
    problem: &dyn LeastSquares,
    p0: &[f64],
    free: &[usize],
    params: &[Param],
    gn_opts: &GnOptions,
    plausible: &ToleranceSize,
) -> Result<MapFit> {
    let first = identify(problem, p0, free, gn_opts)?;
    let cols = first.identified.clone();
    let prior: Vec<usize> = cols
        .iter()
        .copied()
        .filter(|&i| !params[i].registration)
        .collect();
    let flat: Vec<usize> = cols
        .iter()
        .copied()
        .filter(|&i| params[i].registration)
        .collect();
    let delta: Vec<f64> = prior.iter().map(|&i| plausible.units(&params[i])).collect();
    let scales: Vec<f64> = params.iter().map(|q| q.scale).collect();
    let n_data = problem.rows() as f64;
    let mut sigma = sigma_hat(&first).max(1e-12);
    let mut alpha: f64 = 1.0;
    let mut start = first.p.clone();
    let mut iterations = 0;
    loop {
        iterations += 1;
        let rows = prior
            .iter()
            .zip(&delta)
            .map(|(&i, &d)| (i, alpha.sqrt() * sigma / d, params[i].nominal))
            .collect();
        let wp = WithPrior {
            inner: problem,
            rows,
            scales: scales.clone(),
        };
        let gn = identify(&wp, &start, &cols, gn_opts)?;
        let (mut jac, mut r) = (Mat::zeros(0, 0), Vec::new());
        problem.jacobian(&gn.p, &cols, &mut jac, &mut r);
        let (lambdas, logdet_flat) = whitened_eigenvalues(&jac, &cols, &prior, &flat, &delta)?;
        let beta = 1.0 / (sigma * sigma);
        let gamma: f64 = lambdas.iter().map(|l| beta * l / (beta * l + alpha)).sum();
        let u2: f64 = prior
            .iter()
            .zip(&delta)
            .map(|(&i, &d)| ((gn.p[i] - params[i].nominal) / scales[i] / d).powi(2))
            .sum();
        let rss: f64 = r.iter().map(|v| v * v).sum();
        let log_evidence = log_evidence(&Evidence {
            n_data,
            beta,
            alpha,
            rss,
            u2,
            lambdas: &lambdas,
            n_flat: flat.len(),
            logdet_flat,
        });
        let new_alpha = if u2 > 0.0 {
            (gamma / u2).max(1e-12)
        } else {
            1e12
        };
        let dof = (n_data - gamma - flat.len() as f64).max(1.0);
        let new_sigma = (rss / dof).sqrt().max(1e-12);
        let done = (new_alpha - alpha).abs() <= 1e-3 * alpha || iterations >= 50;
        alpha = new_alpha;
        sigma = new_sigma;
        start = gn.p.clone();
        if done {
            return Ok(MapFit {
                gn,
                alpha,
                sigma,
                gamma,
                iterations,
                prior,
                residuals: r,
                log_evidence,
            });
        }
    }
}

/// What the log evidence is computed from (scale units; `lambdas` are the
/// eigenvalues of `D S D`, `logdet_flat` is `ln det J_Fᵀ J_F`).
struct Evidence<'a> {
    n_data: f64,
    beta: f64,
    alpha: f64,
    rss: f64,
    u2: f64,
    lambdas: &'a [f64],
    n_flat: usize,
    logdet_flat: f64,
}

/// Log evidence of the linearised model with a Gaussian prior
/// `N(0, δ²/α)` on the `k` prior parameters and a flat prior on the
/// `n_F` registration parameters (Laplace's approximation at the MAP
/// point, exact for a linear model; MacKay 1992, eq. 4.14; Bishop 2006,
/// eq. 3.86, extended by integrating the flat parameters out):
///
/// ```text
/// ln p(y) = N/2 ln(β/2π) − β/2 ‖r‖² − α/2 ‖D⁻¹x‖² + k/2 ln α
///           − ½ Σ ln(β λ_i + α) − n_F/2 ln β − ½ ln det J_Fᵀ J_F + c
/// ```
///
/// The Hessian's determinant splits into the flat block `β J_Fᵀ J_F` and
/// the Schur complement `β S + α D⁻²`, whose `det D⁻²` cancels the prior's
/// normaliser; `c = n_F (ln c_flat + ½ ln 2π)` depends only on the flat
/// prior's constant density and is dropped: the value compares models that
/// share the data and the registration parameters.
fn log_evidence(e: &Evidence) -> f64 {
    let k = e.lambdas.len() as f64;
    0.5 * e.n_data * (e.beta / std::f64::consts::TAU).ln()
        - 0.5 * e.beta * e.rss
        - 0.5 * e.alpha * e.u2
        + 0.5 * k * e.alpha.ln()
        - 0.5
            * e.lambdas
                .iter()
                .map(|l| (e.beta * l + e.alpha).ln())
                .sum::<f64>()
        - 0.5 * e.n_flat as f64 * e.beta.ln()
        - 0.5 * e.logdet_flat
}

/// Eigenvalues of `D S D`, `S = J_Pᵀ J_P − J_Pᵀ J_F (J_Fᵀ J_F)⁻¹ J_Fᵀ J_P`,
/// and `ln det J_Fᵀ J_F` (0 without flat parameters).
fn whitened_eigenvalues(
    jac: &Mat<f64>,
    cols: &[usize],
    prior: &[usize],
    flat: &[usize],
    delta: &[f64],
) -> Result<(Vec<f64>, f64)> {
    let col = |i: usize| cols.iter().position(|&c| c == i).unwrap_or(0);
    let m = jac.nrows();
    let jp = Mat::from_fn(m, prior.len(), |r, c| jac[(r, col(prior[c]))]);
    let jf = Mat::from_fn(m, flat.len(), |r, c| jac[(r, col(flat[c]))]);
    let np = prior.len();
    let dot = |a: &Mat<f64>, i: usize, b: &Mat<f64>, j: usize| -> f64 {
        (0..m).map(|r| a[(r, i)] * b[(r, j)]).sum()
    };
    let mut s = DMatrix::from_fn(np, np, |i, j| dot(&jp, i, &jp, j));
    let mut logdet_flat = 0.0;
    if !flat.is_empty() {
        let nf = flat.len();
        let ff = DMatrix::from_fn(nf, nf, |i, j| dot(&jf, i, &jf, j));
        let chol = ff.cholesky().ok_or_else(|| {
            Error::Numerics("evidence: registration columns not positive definite".into())
        })?;
        logdet_flat = 2.0 * chol.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        let inv = inverse_normal(jf.as_ref(), 1e-12)
            .map_err(|e| Error::Numerics(format!("evidence: registration columns: {e}")))?;
        let b = DMatrix::from_fn(flat.len(), np, |i, j| dot(&jf, i, &jp, j));
        let invm = DMatrix::from_fn(flat.len(), flat.len(), |i, j| inv[(i, j)]);
        s -= b.transpose() * invm * &b;
    }
    // Nothing under the prior (only the registration, or nothing at all):
    // no eigenvalues (nalgebra cannot decompose an empty matrix).
    if np == 0 {
        return Ok((Vec::new(), logdet_flat));
    }
    let d = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(delta));
    let w = &d * s * &d;
    let w = (&w + w.transpose()) * 0.5;
    let lambdas = w
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .map(|l| l.max(0.0))
        .collect();
    Ok((lambdas, logdet_flat))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear problem `y = A x + e` whose parameters have a known prior
    /// spread: the evidence finds α near the truth's (1/var of the
    /// whitened parameters) and the MAP estimate is the ridge solution.
    struct Linear {
        a: Mat<f64>,
        y: Vec<f64>,
    }
    impl LeastSquares for Linear {
        fn rows(&self) -> usize {
            self.y.len()
        }
        fn residuals(&self, p: &[f64], out: &mut Vec<f64>) {
            out.clear();
            for r in 0..self.y.len() {
                let v: f64 = (0..p.len()).map(|c| self.a[(r, c)] * p[c]).sum();
                out.push(v - self.y[r]);
            }
        }
        fn jacobian(&self, p: &[f64], cols: &[usize], jac: &mut Mat<f64>, res: &mut Vec<f64>) {
            self.residuals(p, res);
            *jac = Mat::from_fn(self.y.len(), cols.len(), |r, c| self.a[(r, cols[c])]);
        }
        fn scales(&self) -> Vec<f64> {
            vec![1.0; self.a.ncols()]
        }
    }

    /// The prior rows' Jacobian against central differences.
    #[test]
    fn prior_rows_match_central_differences() {
        let a = Mat::from_fn(5, 3, |r, c| ((r * 3 + c) as f64 * 0.37).sin());
        let pb = Linear {
            a,
            y: vec![0.1, -0.2, 0.3, 0.0, 0.5],
        };
        let wp = WithPrior {
            inner: &pb,
            rows: vec![(0, 2.5, 0.3), (2, 0.7, -1.0)],
            scales: vec![2.0, 1.0, 0.5],
        };
        let p = [0.4, -0.3, 0.9];
        let cols = [0, 1, 2];
        let (mut j, mut r) = (Mat::zeros(0, 0), Vec::new());
        wp.jacobian(&p, &cols, &mut j, &mut r);
        assert_eq!(j.nrows(), 7);
        for c in 0..3 {
            let h = 1e-6;
            let (mut rp, mut rm) = (Vec::new(), Vec::new());
            let mut q = p;
            q[c] += h;
            wp.residuals(&q, &mut rp);
            q[c] -= 2.0 * h;
            wp.residuals(&q, &mut rm);
            for row in 5..7 {
                // Scaled Jacobian: per scale unit of the parameter.
                let fd = (rp[row] - rm[row]) / (2.0 * h) * wp.scales[c];
                assert!((j[(row, c)] - fd).abs() < 1e-8, "row {row} col {c}");
            }
        }
    }

    #[test]
    fn evidence_recovers_the_prior_spread_and_map_is_ridge() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let (m, n) = (60, 20);
        // Uniform(-√3, √3) has unit variance.
        let mut u = || rng.random_range(-3f64.sqrt()..3f64.sqrt());
        let a = Mat::from_fn(m, n, |_, _| u() * 0.3);
        // Parameters of spread 2 (prior δ = 1: α ≈ 1/4), noise 0.05.
        let x: Vec<f64> = (0..n).map(|_| 2.0 * u()).collect();
        let y: Vec<f64> = (0..m)
            .map(|r| (0..n).map(|c| a[(r, c)] * x[c]).sum::<f64>() + 0.05 * u())
            .collect();
        let pb = Linear { a: a.clone(), y };
        let params: Vec<Param> = (0..n)
            .map(|i| Param {
                name: format!("x{i}"),
                group: crate::model::params::Group::Kinematic,
                quantity: crate::model::params::Quantity::Length,
                nominal: 0.0,
                scale: 1.0,
                registration: false,
            })
            .collect();
        let plausible = ToleranceSize {
            angle: 1.0,
            length: 1.0,
        };
        let free: Vec<usize> = (0..n).collect();
        let f = fit_map(
            &pb,
            &vec![0.0; n],
            &free,
            &params,
            &GnOptions::default(),
            &plausible,
        )
        .unwrap();
        assert!(
            f.alpha > 0.25 / 2.5 && f.alpha < 0.25 * 2.5,
            "α = {}",
            f.alpha
        );
        assert!((f.sigma - 0.05).abs() < 0.02, "σ = {}", f.sigma);
        // The log evidence equals the exact marginal density of y,
        // N(0, σ² I + A diag(δ²/α) Aᵀ) (no flat parameters here), at the
        // converged α, σ (the evidence is stationary there: the 1e-3
        // convergence of α moves it by far less than the tolerance).
        let c = DMatrix::from_fn(m, m, |i, j| {
            (0..n).map(|k| a[(i, k)] * a[(j, k)]).sum::<f64>() / f.alpha
                + if i == j { f.sigma * f.sigma } else { 0.0 }
        });
        let yv = nalgebra::DVector::from_column_slice(&pb.y);
        let chol = c.cholesky().unwrap();
        let logdet = 2.0 * chol.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        let exact = -0.5 * yv.dot(&chol.solve(&yv))
            - 0.5 * logdet
            - 0.5 * m as f64 * std::f64::consts::TAU.ln();
        assert!(
            (f.log_evidence - exact).abs() < 0.01,
            "log evidence {} against exact {exact}",
            f.log_evidence
        );
        // Ridge: (AᵀA + (σ²α/δ²) I) x = Aᵀy at the final α, σ.
        let lam = f.sigma * f.sigma * f.alpha;
        let ata = DMatrix::from_fn(n, n, |i, j| {
            (0..m).map(|r| a[(r, i)] * a[(r, j)]).sum::<f64>() + if i == j { lam } else { 0.0 }
        });
        let aty =
            nalgebra::DVector::from_fn(n, |i, _| (0..m).map(|r| a[(r, i)] * pb.y[r]).sum::<f64>());
        let ridge = ata.lu().solve(&aty).unwrap();
        // The last refit used the previous iteration's α, σ (converged to 1e-3).
        for i in 0..n {
            assert!(
                (f.gn.p[i] - ridge[i]).abs() < 1e-2 * (1.0 + ridge[i].abs()),
                "{i}"
            );
        }
    }
}
