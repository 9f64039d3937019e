//! Statistically supported rank: how much model the data support.
//!
//! The numerical rank analysis (HFTI, [`crate::identify::solve::hfti`]) keeps every
//! pivoted column whose `|R_jj|` clears an absolute tolerance. That says the
//! parameter *can* be computed, not that the data determine it. With the
//! pivoted QR `J_s P = Q R` of the scaled Jacobian, `|R_jj|` is the norm of
//! column `j` after projecting out the columns pivoted before it (µm of
//! residual per scale unit). Given those earlier columns, the least-squares
//! estimate of parameter `j` has the standard deviation `σ / |R_jj|` scale
//! units, `σ` the noise of one measured coordinate (so a column with
//! `|R_jj| = σ` is determined to one scale unit).
//!
//! Which size of error must stand out of that noise? The one the parameter
//! can plausibly have: `δ_j`, the description's tolerance (default 1° for an
//! angle, 10 mm for a length, also for an approach-direction offset, which
//! is a joint offset; for another non-geometric parameter, a 10 mm TCP
//! effect), in scale units. An error of that size moves the residual vector,
//! beyond what the earlier columns explain, by `|R_jj| δ_j`. The rule keeps the
//! column iff
//!
//! ```text
//! |R_jj| · δ_j ≥ k · σ̂        (predicted standard deviation ≤ δ_j / k)
//! ```
//!
//! `k = 1` is the break-even of a hard threshold when `δ` is the prior
//! standard deviation: if the parameter's true (conditional) value θ has
//! `E[θ²] = δ²`, leaving it out costs `R² δ²` of expected squared prediction
//! bias along its direction, keeping it costs `σ²` of variance; keeping pays
//! exactly when `R δ > σ`. Here `δ` is the plausible *bound* (the same as the
//! large-correction warning), and real robots' uncorrected errors can exceed
//! it (TIAGo's identified `j6.theta` is −2.2°), while dropping a real
//! parameter biases every prediction. The default of `bench calibrate` is
//! [`DEFAULT_K`] = 1, that break-even, chosen from the derivation and not
//! from any validation file. (Before the approach-direction terms the
//! default was 1/2, chosen with the TIAGo validation figures in view:
//! `k = 1` dropped `j6.theta`, `j7.theta` there and validated at 3.80 mm,
//! `k = 1/2` at 3.06 mm. With the lost motion of the wrist modelled, the
//! weak wrist angles that `k = 1/2` keeps extrapolate badly instead:
//! `results/real/tiago.md`.) kr150 and the ABB IRB 120 keep every
//! parameter for any `k ≤ 4`. The bench's scenarios keep `k = 1/2`
//! ([`SCENARIO_DEFAULT_K`]), with which their tables were committed.
//! `--select cv` is the data-only check of the choice.
//! `σ̂² = ‖r‖² / (m − rank)` from the fit (or a known noise), iterated with
//! the rank to a fixed point: the weakest unsupported column is dropped, the
//! rest refitted, until every kept column passes. Registration parameters
//! (base frame, measured points) carry the frame, not a correction: they are
//! never dropped this way. The numerical tolerance stays as the floor.

use crate::error::Result;
use crate::identify::solve::gauss_newton::{GnOptions, GnResult, LeastSquares, identify};
use crate::model::params::{Group, Param, Quantity, TCP_SCALE};
use serde::Serialize;

/// The size `δ` of a tolerance-sized correction: the tolerance of the
/// description (the flags `--plausible-deg`, `--plausible-mm`: the largest
/// plausible correction). Used by the significance rule (`δ_j`) and by the
/// large-correction warning; "plausibility" names the checks that stop a
/// fit (`checks::plausibility`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ToleranceSize {
    /// Largest plausible angular correction (rad); default 1°.
    pub angle: f64,
    /// Largest plausible length correction (m), also the TCP effect of a
    /// plausible non-geometric correction; default 10 mm.
    pub length: f64,
}

/// Default largest plausible angular correction (deg): the defaults of
/// `--plausible-deg` and of [`ToleranceSize::default`].
pub const DEFAULT_PLAUSIBLE_DEG: f64 = 1.0;
/// Default largest plausible length correction (mm): `--plausible-mm`.
pub const DEFAULT_PLAUSIBLE_MM: f64 = 10.0;

impl Default for ToleranceSize {
    fn default() -> Self {
        ToleranceSize {
            angle: DEFAULT_PLAUSIBLE_DEG.to_radians(),
            length: DEFAULT_PLAUSIBLE_MM * 1e-3,
        }
    }
}

impl ToleranceSize {
    /// `δ_j` of a parameter in its scale units: the plausible correction
    /// divided by the parameter's scale (for a non-geometric parameter, whose
    /// scale unit moves the TCP by [`TCP_SCALE`], a TCP effect of `length`).
    pub fn units(&self, p: &Param) -> f64 {
        match (p.group, p.quantity) {
            (Group::Kinematic | Group::Structural | Group::Approach, Quantity::Angle) => {
                self.angle / p.scale
            }
            (Group::Kinematic | Group::Structural | Group::Approach, Quantity::Length) => {
                self.length / p.scale
            }
            _ => self.length / TCP_SCALE,
        }
    }

    /// Whether a correction `delta` (parameter units) of `p` is larger than
    /// the plausible size (registration parameters never are).
    pub fn exceeded(&self, p: &Param, delta: f64) -> bool {
        !p.registration && delta.abs() / p.scale > self.units(p)
    }
}

/// Default significance factor of `bench calibrate` (module docs: the
/// break-even of keeping a parameter whose prior standard deviation is its
/// plausible size; predicted standard deviation at most that size).
pub const DEFAULT_K: f64 = 1.0;

/// Default significance factor of a scenario's identifications
/// (`identify.significance`): 1/2, the value the committed bench tables and
/// their test bands were made with.
pub const SCENARIO_DEFAULT_K: f64 = 0.5;

/// The significance rule's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Significance {
    /// Significance factor `k` (0: the numerical rank only).
    pub k: f64,
    /// Known noise of one measured coordinate, in scale units (µm); `None`:
    /// `σ̂` from the residuals.
    pub sigma: Option<f64>,
    /// The tolerance-sized corrections `δ`.
    pub tolerance: ToleranceSize,
}

impl Default for Significance {
    fn default() -> Self {
        Significance {
            k: DEFAULT_K,
            sigma: None,
            tolerance: ToleranceSize::default(),
        }
    }
}

/// A fit whose kept parameters all stand out of the noise.
#[derive(Debug, Clone)]
pub struct SupportedFit {
    /// The final Gauss–Newton result (over the supported parameters).
    pub gn: GnResult,
    /// The noise used for the decision, in scale units (µm per coordinate).
    pub sigma: f64,
    /// Whether `sigma` was estimated from the residuals (else given).
    pub sigma_estimated: bool,
    /// Parameters dropped as not significant, in the order they were dropped.
    pub not_significant: Vec<usize>,
    /// The free parameters of the final fit.
    pub free: Vec<usize>,
    /// Fits done (1 + dropped).
    pub fits: usize,
    /// The first fit's rank analysis (first Jacobian and HFTI), ms.
    pub rank_analysis_ms: f64,
}

/// `σ̂ = ‖r‖ / √(m − rank)` of a fit, in scale units.
pub fn sigma_hat(gn: &GnResult) -> f64 {
    let m = gn.final_residuals.len();
    let dof = m.saturating_sub(gn.rank).max(1);
    let rss: f64 = gn.final_residuals.iter().map(|v| v * v).sum();
    (rss / dof as f64).sqrt()
}

/// `|R_jj|` of every identified parameter at the final linearisation, as
/// (parameter index, |R_jj|) in pivot order.
pub fn pivots(gn: &GnResult) -> Vec<(usize, f64)> {
    (0..gn.final_qr.rank)
        .map(|j| (gn.final_cols[gn.final_qr.perm[j]], gn.final_qr.r_diag[j]))
        .collect()
}

/// Identifies `free` from `p0` keeping only the statistically supported
/// parameters (module docs). `params` describes every parameter (for the
/// registration flag and `δ`). With `sig.k == 0` this is one plain
/// [`identify`].
pub fn fit_supported(
    problem: &dyn LeastSquares,
    p0: &[f64],
    free: &[usize],
    params: &[Param],
    gn_opts: &GnOptions,
    sig: &Significance,
) -> Result<SupportedFit> {
    let gn = identify(problem, p0, free, gn_opts)?;
    let start = SupportedFit {
        rank_analysis_ms: gn.rank_analysis_ms,
        sigma: sig.sigma.unwrap_or_else(|| sigma_hat(&gn)),
        gn,
        sigma_estimated: sig.sigma.is_none(),
        not_significant: Vec::new(),
        free: free.to_vec(),
        fits: 1,
    };
    continue_supported(problem, p0, params, gn_opts, sig, start)
}

/// Goes on from a fit (of [`fit_supported`] at a smaller or equal `k`, or a
/// plain one) with the factor of `sig`: drops the weakest unsupported column
/// and refits until every kept column passes. A fit that already passes is
/// returned as it is, without a new identification — so a path over
/// increasing `k` costs one fit plus one per dropped parameter.
pub fn continue_supported(
    problem: &dyn LeastSquares,
    p0: &[f64],
    params: &[Param],
    gn_opts: &GnOptions,
    sig: &Significance,
    mut state: SupportedFit,
) -> Result<SupportedFit> {
    loop {
        let sigma = state.sigma;
        let weakest = if sig.k > 0.0 {
            pivots(&state.gn)
                .into_iter()
                .filter(|&(i, _)| !params[i].registration)
                .map(|(i, r)| (i, r * sig.tolerance.units(&params[i]) / (sig.k * sigma)))
                .filter(|&(_, ratio)| ratio < 1.0)
                .min_by(|a, b| a.1.total_cmp(&b.1))
        } else {
            None
        };
        let Some((i, _)) = weakest else {
            return Ok(state);
        };
        state.free.retain(|&j| j != i);
        state.not_significant.push(i);
        state.gn = identify(problem, p0, &state.free, gn_opts)?;
        state.fits += 1;
        state.sigma = sig.sigma.unwrap_or_else(|| sigma_hat(&state.gn));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// Linear model y = Σ_j p_j a_j(t) with a weak last column of known
    /// strength: columns 0, 1 strong, column 2 = c · (orthogonal pattern).
    struct Linear {
        a: Vec<[f64; 3]>,
        y: Vec<f64>,
    }
    impl LeastSquares for Linear {
        fn rows(&self) -> usize {
            self.y.len()
        }
        fn residuals(&self, p: &[f64], out: &mut Vec<f64>) {
            out.clear();
            out.extend(
                self.a
                    .iter()
                    .zip(&self.y)
                    .map(|(a, y)| a[0] * p[0] + a[1] * p[1] + a[2] * p[2] - y),
            );
        }
        fn jacobian(&self, p: &[f64], cols: &[usize], jac: &mut Mat<f64>, res: &mut Vec<f64>) {
            self.residuals(p, res);
            *jac = Mat::from_fn(self.a.len(), cols.len(), |i, j| self.a[i][cols[j]]);
        }
        fn scales(&self) -> Vec<f64> {
            vec![1.0; 3]
        }
    }

    fn param(name: &str, registration: bool) -> Param {
        Param {
            name: name.into(),
            group: Group::Kinematic,
            quantity: Quantity::Length,
            nominal: 0.0,
            scale: 1.0,
            registration,
        }
    }

    /// Columns with orthogonal ±1 patterns (Walsh-like), so that |R_22| of the
    /// weak column is exactly `c √m` whatever the pivoting.
    fn problem(c: f64, m: usize, noise: &[f64]) -> Linear {
        let a: Vec<[f64; 3]> = (0..m)
            .map(|i| {
                let s1 = if i % 2 == 0 { 1.0 } else { -1.0 };
                let s2 = if (i / 2) % 2 == 0 { 1.0 } else { -1.0 };
                [1.0, s1, c * s2]
            })
            .collect();
        let truth = [3.0, -2.0, 0.5];
        let y = a
            .iter()
            .zip(noise)
            .map(|(a, e)| a[0] * truth[0] + a[1] * truth[1] + a[2] * truth[2] + e)
            .collect();
        Linear { a, y }
    }

    fn run(c: f64, sigma: f64, k: f64, delta: f64, registration_weak: bool) -> SupportedFit {
        let m = 64;
        let noise: Vec<f64> = (0..m)
            .map(|i| sigma * ((i * 7919 % 13) as f64 - 6.0) / 3.74)
            .collect();
        let pb = problem(c, m, &noise);
        let params = [
            param("a", false),
            param("b", false),
            param("w", registration_weak),
        ];
        let sig = Significance {
            k,
            sigma: Some(sigma),
            tolerance: ToleranceSize {
                angle: delta,
                length: delta,
            },
        };
        let opts = GnOptions {
            step_tolerance: 1e-12,
            predicted_change_tolerance: 0.0,
            ..GnOptions::default()
        };
        fit_supported(&pb, &[0.0; 3], &[0, 1, 2], &params, &opts, &sig).unwrap()
    }

    #[test]
    fn weak_column_dropped_exactly_below_k_sigma() {
        // |R_22| = c √64 = 8c; δ = 0.5, σ = 0.01, k = 2: threshold c = kσ/(8δ) = 0.005.
        let (sigma, k, delta) = (0.01, 2.0, 0.5);
        let threshold = k * sigma / (8.0 * delta);
        for (c, dropped) in [
            (threshold * 0.97, true),
            (threshold * 1.03, false),
            (threshold * 10.0, false),
        ] {
            let f = run(c, sigma, k, delta, false);
            let r = pivots(&f.gn);
            assert_eq!(
                f.not_significant == vec![2],
                dropped,
                "c = {c}: pivots {r:?}, dropped {:?}",
                f.not_significant
            );
            if dropped {
                assert_eq!(f.gn.p[2], 0.0, "a dropped parameter stays at its start");
                assert_eq!(f.fits, 2);
            } else {
                let rw = r.iter().find(|e| e.0 == 2).unwrap().1;
                assert!((rw - 8.0 * c).abs() < 1e-12 * 8.0 * c, "{rw}");
            }
        }
        // Noise-free strong columns are recovered either way.
        let f = run(threshold * 0.5, sigma, k, delta, false);
        assert!((f.gn.p[0] - 3.0).abs() < 0.01 && (f.gn.p[1] + 2.0).abs() < 0.01);
    }

    #[test]
    fn k_zero_and_registration_columns_are_never_dropped() {
        // |R_22| = 8e-3: above the numerical tolerance, far below k σ / δ = 0.04.
        let f = run(1e-3, 0.01, 0.0, 0.5, false);
        assert!(f.not_significant.is_empty());
        assert_eq!(f.gn.rank, 3);
        let f = run(1e-3, 0.01, 2.0, 0.5, false);
        assert_eq!(f.not_significant, vec![2]);
        let f = run(1e-3, 0.01, 2.0, 0.5, true);
        assert!(f.not_significant.is_empty(), "registration column kept");
    }

    #[test]
    fn estimated_sigma_is_the_residual_rms_over_the_degrees_of_freedom() {
        let m = 64;
        let noise: Vec<f64> = (0..m)
            .map(|i| if i % 3 == 0 { 0.02 } else { -0.01 })
            .collect();
        let pb = problem(1.0, m, &noise);
        let params = [param("a", false), param("b", false), param("w", false)];
        let f = fit_supported(
            &pb,
            &[0.0; 3],
            &[0, 1, 2],
            &params,
            &GnOptions {
                step_tolerance: 1e-12,
                ..GnOptions::default()
            },
            &Significance::default(),
        )
        .unwrap();
        assert!(f.sigma_estimated);
        let rss: f64 = f.gn.final_residuals.iter().map(|v| v * v).sum();
        assert!((f.sigma - (rss / 61.0).sqrt()).abs() < 1e-15);
    }
}
