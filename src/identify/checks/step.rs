//! Steps inside a session: the robot bumped, the instrument moved, a marker
//! knocked — every pose after some line of the file is measured in a
//! slightly different frame. A calibration fits one frame to all of them and
//! spreads the step over the parameters; this test finds it.
//!
//! **Model.** After the fit (Jacobian `J` of the identified columns,
//! residuals `r`, both scaled), a step between poses `k − 1` and `k` is a
//! rigid motion of the measured points of poses `k…`: a translation `τ` and a
//! small rotation `ω` about the points' centroid `c`, i.e. residual columns
//! `S_k = D_k U`, `U` per measured point `[I₃, −[m − c]×]` and `D_k` keeping
//! the rows of poses `k…`. What the step explains beyond the fitted model is
//!
//! ```text
//! ΔRSS_k = (S_kᵀ P⊥ r)ᵀ (S_kᵀ P⊥ S_k)⁺ (S_kᵀ P⊥ r),   P⊥ = I − J (JᵀJ)⁻¹ Jᵀ
//! ```
//!
//! (the reduction of the residual sum of squares when the six step
//! parameters are added to the fit, to first order). With `g_k`, `H_k`,
//! `B_k` the suffix sums over poses `k…` of `Uᵀr`, `UᵀU` and `JᵀU`, and
//! `C = (JᵀJ)⁻¹`: `S_kᵀP⊥S_k = H_k − B_kᵀ C B_k`, `S_kᵀP⊥r = g_k − B_kᵀ C Jᵀr`,
//! so every split costs a 6 × 6 solve.
//!
//! **Decision.** `X_k = ΔRSS_k / σ²` is χ²₆ under the hypothesis of no step
//! at `k` (σ known, or `σ̂² = (RSS − ΔRSS)/(ν − 6)` of the fit with the
//! step). The largest `X_k` over the `K` candidate splits (at least
//! [`MIN_SEGMENT`] poses on each side) is a step when `K · Q₆(X) <`
//! [`STEP_ALPHA`] (Bonferroni: a false alarm in at most 1 % of step-free
//! files with Gaussian noise) **and** the step explains at least
//! [`STEP_SHARE`] of the residual sum of squares: more than all other model
//! error and noise together. The second bound is what real data need: a
//! real robot's model error is smooth in the joints and the file's order is
//! not random, so a six-parameter step "explains" a real share of any real
//! fit's residuals (measured on the clean files, results/real/tiago.md: TIAGo 0.23–0.38,
//! where the χ² test alone flags). A step smaller than the remaining model
//! error cannot be told from it.

use crate::identify::solve::gauss_newton::GnResult;
use crate::identify::solve::problem::{CalibrationProblem, Observation};
use faer::Mat;
use nalgebra::{Matrix6, Vector3, Vector6};
use serde::Serialize;

/// Family-wise false-alarm level of the step test.
pub const STEP_ALPHA: f64 = 0.01;

/// Share of the residual sum of squares a flagged step explains at least.
pub const STEP_SHARE: f64 = 0.5;

/// Poses on each side of a candidate split.
pub const MIN_SEGMENT: usize = 3;

/// The most likely step of a data set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepTest {
    /// File line of the first pose after the split.
    pub line: usize,
    /// Poses before and after the split.
    pub before: usize,
    /// See `before`.
    pub after: usize,
    /// Translation of the later poses' measuring frame (mm).
    pub translation_mm: [f64; 3],
    /// Its rotation about the measured points' centroid (deg).
    pub rotation_deg: [f64; 3],
    /// `X = ΔRSS / σ̂²`.
    pub statistic: f64,
    /// Bonferroni p-value over the candidate splits (≤ 1).
    pub p_value: f64,
    /// Share of the residual sum of squares the step explains.
    pub share: f64,
    /// Whether it is flagged as a step.
    pub flagged: bool,
}

/// `P(χ²₆ > x) = e^{−x/2} (1 + x/2 + x²/8)`.
fn chi2_6_survival(x: f64) -> f64 {
    let h = x / 2.0;
    (-h).exp() * (1.0 + h + h * h / 2.0)
}

/// The step test (module docs) of the fit `gn` to `obs` (in file order),
/// `sigma` the known noise per coordinate in scale units (`None`: estimated
/// from the fit with the step, `σ̂² = (RSS − ΔRSS)/(ν − 6)`); `None` with too
/// few poses to split.
pub fn step_test(pb: &CalibrationProblem, gn: &GnResult, sigma: Option<f64>) -> Option<StepTest> {
    let obs: &[Observation] = pb.obs;
    let n = obs.len();
    let nu = gn.final_residuals.len().saturating_sub(gn.rank);
    if n < 2 * MIN_SEGMENT || nu <= 6 {
        return None;
    }
    let (cols, c) = gn.scaled_covariance_factor();
    let mut jac = Mat::zeros(0, 0);
    let mut r = Vec::new();
    pb.scaled_jacobian(&gn.p, &cols, &mut jac, &mut r);
    let nc = cols.len();
    let per_pose = per_pose_sums(obs, &jac, &r);
    // Jᵀr and C Jᵀr.
    let jtr: Vec<f64> = (0..nc)
        .map(|j| (0..r.len()).map(|i| jac[(i, j)] * r[i]).sum())
        .collect();
    let cjtr: Vec<f64> = (0..nc)
        .map(|i| (0..nc).map(|j| c[(i, j)] * jtr[j]).sum())
        .collect();
    let rss: f64 = r.iter().map(|v| v * v).sum();
    let candidates = n - 2 * MIN_SEGMENT + 1;
    let (mut g, mut h, mut b) = (Vector6::zeros(), Matrix6::zeros(), Mat::<f64>::zeros(nc, 6));
    let mut best: Option<(f64, usize, Vector6<f64>)> = None;
    for k in (MIN_SEGMENT..n).rev() {
        let (gk, hk, bk) = &per_pose[k];
        g += gk;
        h += hk;
        b += bk;
        if n - k < MIN_SEGMENT {
            continue;
        }
        let (x, delta) = explained(&h, &g, &b, &c, &cjtr);
        if best.is_none_or(|bst| x > bst.0) {
            best = Some((x, k, delta));
        }
    }
    let (drss, k, delta) = best?;
    let var = match sigma {
        Some(s) => s * s,
        None => (rss - drss).max(0.0) / (nu - 6) as f64,
    };
    let statistic = if var > 0.0 { drss / var } else { f64::INFINITY };
    let p_value = (candidates as f64 * chi2_6_survival(statistic)).min(1.0);
    let share = if rss > 0.0 { drss / rss } else { 0.0 };
    // Scale units: 1 µm, 1 µrad. The fitted step moves the residuals by
    // −δ; the later poses' frame moved by −δ as seen from the model.
    Some(StepTest {
        line: obs[k].line,
        before: k,
        after: n - k,
        translation_mm: [0, 1, 2].map(|i| -delta[i] * 1e-3),
        rotation_deg: [3, 4, 5].map(|i| (-delta[i] * 1e-6).to_degrees()),
        statistic,
        p_value,
        share,
        flagged: p_value < STEP_ALPHA && share >= STEP_SHARE,
    })
}

/// Per pose, the sums over its residual rows of `Uᵀr`, `UᵀU` and `JᵀU`
/// (module docs), `U` about the measured points' centroid.
type PoseSums = (Vector6<f64>, Matrix6<f64>, Mat<f64>);

fn per_pose_sums(obs: &[Observation], jac: &Mat<f64>, r: &[f64]) -> Vec<PoseSums> {
    let nc = jac.ncols();
    let n = obs.len();
    // Centroid of the measured points (m).
    let pts: Vec<Vector3<f64>> = obs
        .iter()
        .flat_map(|o| o.points.iter().flatten().map(|p| p.coords))
        .collect();
    let centroid = pts.iter().sum::<Vector3<f64>>() / pts.len().max(1) as f64;
    // Per pose: Σ Uᵀr, Σ UᵀU, Σ JᵀU over its rows.
    let mut per_pose: Vec<PoseSums> = Vec::with_capacity(n);
    let mut row = 0;
    for o in obs {
        let (mut g, mut h, mut b) = (Vector6::zeros(), Matrix6::zeros(), Mat::zeros(nc, 6));
        for m in o.points.iter().flatten() {
            let d = m.coords - centroid;
            for a in 0..3 {
                // Row `a` of U: translation e_a, rotation (ω × d)_a.
                let mut u = Vector6::zeros();
                u[a] = 1.0;
                let w = [
                    Vector3::new(0.0, -d.z, d.y),
                    Vector3::new(d.z, 0.0, -d.x),
                    Vector3::new(-d.y, d.x, 0.0),
                ];
                for (k, wk) in w.iter().enumerate() {
                    u[3 + k] = wk[a];
                }
                let ri = r[row + a];
                g += u * ri;
                h += u * u.transpose();
                for j in 0..nc {
                    let jv = jac[(row + a, j)];
                    for k in 0..6 {
                        b[(j, k)] += jv * u[k];
                    }
                }
            }
            row += 3;
        }
        per_pose.push((g, h, b));
    }
    per_pose
}

/// What a step explains, `ΔRSS = vᵀA⁺v` (eigenvalues below 1e-10 of the
/// largest dropped), and the fitted step `A⁺v`, for
/// `A = H − BᵀCB`, `v = g − BᵀC(Jᵀr)`.
fn explained(
    h: &Matrix6<f64>,
    g: &Vector6<f64>,
    b: &Mat<f64>,
    c: &Mat<f64>,
    cjtr: &[f64],
) -> (f64, Vector6<f64>) {
    let nc = b.nrows();
    let cb = c * b;
    let mut a = *h;
    let mut v = *g;
    for p in 0..6 {
        for q in 0..6 {
            a[(p, q)] -= (0..nc).map(|j| b[(j, p)] * cb[(j, q)]).sum::<f64>();
        }
        v[p] -= (0..nc).map(|j| b[(j, p)] * cjtr[j]).sum::<f64>();
    }
    let eig = a.symmetric_eigen();
    let top = eig.eigenvalues.max();
    let mut delta = Vector6::zeros();
    let mut x = 0.0;
    for (i, &l) in eig.eigenvalues.iter().enumerate() {
        if l > 1e-10 * top {
            let e = eig.eigenvectors.column(i);
            let proj = e.dot(&v);
            x += proj * proj / l;
            delta += e * (proj / l);
        }
    }
    (x, delta)
}
