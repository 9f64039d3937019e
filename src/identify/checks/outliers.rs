//! Gross measuring errors: studentized residuals of the identification and
//! their rejection (a mis-sighted theodolite, a tracker beam break).
//!
//! For the identified columns `A` (scaled Jacobian at the solution) the
//! leverage of residual `i` is `h_ii = a_iᵀ (AᵀA)⁻¹ a_i`, the squared row norm
//! of the thin `Q` of `A`. The externally studentized residual (Belsley, Kuh &
//! Welsch, *Regression Diagnostics*, 1980, §2.1) is
//!
//! ```text
//! t_i = r_i / (s_(i) √(1 − h_ii)),   s_(i)² = ((m − k) σ̂² − r_i² / (1 − h_ii)) / (m − k − 1)
//! ```
//!
//! (`s_(i)` is the noise estimate without residual `i`, so a gross error does
//! not hide itself by inflating `σ̂`); with a known noise `σ`, `t_i = r_i /
//! (σ √(1 − h_ii))`. A measured point is flagged when the largest `|t_i|` of
//! its three coordinates exceeds the threshold (default 4: about 2e-4 false
//! flags per point of Gaussian noise).

use crate::error::{Error, Result};
use crate::identify::solve::gauss_newton::{GnResult, LeastSquares};
use crate::identify::solve::hfti::hfti;
use crate::identify::solve::problem::Observation;
use faer::Mat;
use serde::Serialize;

/// The default threshold on the studentized residual (about 2e-4 false
/// flags per point of Gaussian noise).
pub const OUTLIER_THRESHOLD: f64 = 4.0;

/// What to do with gross errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OutlierMode {
    /// Flag them in the report (the default).
    Report,
    /// Remove the flagged points and refit.
    Reject,
    /// No outlier analysis.
    Off,
}

impl OutlierMode {
    /// Parses `report`, `reject` or `off`.
    pub fn parse(s: &str) -> Result<OutlierMode> {
        match s {
            "report" => Ok(OutlierMode::Report),
            "reject" => Ok(OutlierMode::Reject),
            "off" => Ok(OutlierMode::Off),
            _ => Err(Error::Option(format!(
                "outlier mode '{s}': expected report, reject or off"
            ))),
        }
    }
}

/// One flagged measured point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outlier {
    /// Source file of the pose.
    pub file: String,
    /// Line of the pose in its file.
    pub line: usize,
    /// Measured point (1-based).
    pub point: usize,
    /// The largest studentized residual of its coordinates (signed).
    pub studentized: f64,
    /// Residual norm at the fit that flagged it (mm).
    pub residual_mm: f64,
    /// Whether it was removed before the final fit.
    pub removed: bool,
}

/// Studentized residuals of every measured coordinate of a fit, in residual
/// order. `sigma`: a known noise (scale units), or `None` for `s_(i)`.
pub fn studentized(
    problem: &dyn LeastSquares,
    gn: &GnResult,
    sigma: Option<f64>,
) -> Result<Vec<f64>> {
    let identified = &gn.identified;
    let mut jac = Mat::<f64>::zeros(0, 0);
    let mut res = Vec::new();
    problem.jacobian(&gn.p, identified, &mut jac, &mut res);
    let m = res.len();
    let k = identified.len();
    let h = if k == 0 {
        vec![0.0; m]
    } else {
        let qr = hfti(jac.as_ref(), &vec![0.0; m], 0.0)?;
        let kk = qr.rank;
        let inv = qr.inverse_normal_matrix();
        (0..m)
            .map(|i| {
                let a: Vec<f64> = qr.perm[..kk].iter().map(|&c| jac[(i, c)]).collect();
                let mut s = 0.0;
                for u in 0..kk {
                    let mut t = 0.0;
                    for v in 0..kk {
                        t += inv[(u, v)] * a[v];
                    }
                    s += a[u] * t;
                }
                s.clamp(0.0, 1.0 - 1e-12)
            })
            .collect()
    };
    let dof = m.saturating_sub(k);
    let rss: f64 = res.iter().map(|v| v * v).sum();
    Ok(res
        .iter()
        .zip(&h)
        .map(|(&r, &hi)| {
            let s = match sigma {
                Some(s) => s,
                None if dof > 1 => ((rss - r * r / (1.0 - hi)) / (dof - 1) as f64)
                    .max(1e-300)
                    .sqrt(),
                None => f64::INFINITY,
            };
            r / (s * (1.0 - hi).sqrt())
        })
        .collect())
}

/// The measured points whose largest |studentized residual| exceeds
/// `threshold`; `t` and `res_m` in residual order (3 per measured point).
pub fn flag(
    obs: &[Observation],
    t: &[f64],
    res_m: &[f64],
    threshold: f64,
    file: &str,
) -> Vec<Outlier> {
    let mut out = Vec::new();
    let mut row = 0;
    for o in obs {
        for (k, m) in o.points.iter().enumerate() {
            if m.is_none() {
                continue;
            }
            let c = &t[row..row + 3];
            let worst = c
                .iter()
                .copied()
                .fold(0.0f64, |a, v| if v.abs() > a.abs() { v } else { a });
            if worst.abs() > threshold {
                let r = &res_m[row..row + 3];
                out.push(Outlier {
                    file: file.to_string(),
                    line: o.line,
                    point: k + 1,
                    studentized: worst,
                    residual_mm: (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt() * 1e3,
                    removed: false,
                });
            }
            row += 3;
        }
    }
    out
}

/// The observations without the given points (matched by line and point);
/// a pose left with no measured point is dropped.
pub fn without(obs: &[Observation], removed: &[Outlier]) -> Vec<Observation> {
    let mut v = obs.to_vec();
    for o in &mut v {
        for r in removed.iter().filter(|r| r.line == o.line) {
            if let Some(p) = o.points.get_mut(r.point - 1) {
                *p = None;
            }
        }
    }
    v.retain(|o| o.measured() > 0);
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::solve::gauss_newton::{GnOptions, identify};
    use nalgebra::Point3;

    /// A straight line y = a + b x through noisy points.
    struct Line {
        x: Vec<f64>,
        y: Vec<f64>,
    }
    impl LeastSquares for Line {
        fn rows(&self) -> usize {
            self.x.len()
        }
        fn residuals(&self, p: &[f64], out: &mut Vec<f64>) {
            out.clear();
            out.extend(self.x.iter().zip(&self.y).map(|(x, y)| p[0] + p[1] * x - y));
        }
        fn jacobian(&self, p: &[f64], cols: &[usize], jac: &mut Mat<f64>, res: &mut Vec<f64>) {
            self.residuals(p, res);
            *jac = Mat::from_fn(self.x.len(), cols.len(), |i, j| {
                if cols[j] == 0 { 1.0 } else { self.x[i] }
            });
        }
        fn scales(&self) -> Vec<f64> {
            vec![1.0; 2]
        }
    }

    fn line(outlier: f64) -> Line {
        let x: Vec<f64> = (0..30).map(|i| i as f64 / 3.0).collect();
        let y = x
            .iter()
            .enumerate()
            .map(|(i, x)| {
                1.0 + 0.5 * x
                    + 0.01 * ((i * 37 % 11) as f64 - 5.0)
                    + if i == 7 { outlier } else { 0.0 }
            })
            .collect();
        Line { x, y }
    }

    fn fit(l: &Line) -> GnResult {
        let o = GnOptions {
            step_tolerance: 1e-12,
            predicted_change_tolerance: 0.0,
            ..GnOptions::default()
        };
        identify(l, &[0.0, 0.0], &[0, 1], &o).unwrap()
    }

    #[test]
    fn externally_studentized_residuals_match_leave_one_out() {
        let l = line(0.2);
        let gn = fit(&l);
        let t = studentized(&l, &gn, None).unwrap();
        // Brute force: refit without point i; t_i = e_i / (s_(i) √(1 + x_iᵀ(X_(i)ᵀX_(i))⁻¹x_i)).
        for i in [0, 7, 29] {
            let keep: Vec<usize> = (0..30).filter(|&j| j != i).collect();
            let li = Line {
                x: keep.iter().map(|&j| l.x[j]).collect(),
                y: keep.iter().map(|&j| l.y[j]).collect(),
            };
            let gi = fit(&li);
            let rss: f64 = gi.final_residuals.iter().map(|v| v * v).sum();
            let s = (rss / 27.0).sqrt(); // 29 points, 2 parameters
            let n = 29.0;
            let mx = li.x.iter().sum::<f64>() / n;
            let sxx: f64 = li.x.iter().map(|x| (x - mx) * (x - mx)).sum();
            let var_pred = 1.0 / n + (l.x[i] - mx).powi(2) / sxx;
            let e = gi.p[0] + gi.p[1] * l.x[i] - l.y[i];
            let expect = e / (s * (1.0 + var_pred).sqrt());
            assert!(
                (t[i] - expect).abs() < 1e-8 * expect.abs().max(1.0),
                "{i}: {} vs {expect}",
                t[i]
            );
        }
    }

    #[test]
    fn a_point_is_flagged_exactly_above_the_threshold() {
        let l = line(0.2);
        let gn = fit(&l);
        let t = studentized(&l, &gn, None).unwrap();
        let t7 = t[7].abs();
        assert!(t7 > 4.0, "the 0.2 outlier stands out: {t7}");
        // One "point" per residual: three coordinates, two of them zero.
        let obs: Vec<Observation> = (0..30)
            .map(|i| Observation {
                q: vec![],
                points: vec![Some(Point3::origin())],
                line: i + 2,
                approach: Vec::new(),
            })
            .collect();
        let t3: Vec<f64> = t.iter().flat_map(|&v| [v, 0.0, 0.0]).collect();
        let r3 = vec![0.0; 90];
        let above = flag(&obs, &t3, &r3, t7 * 0.999, "f.csv");
        assert_eq!(above.len(), 1);
        assert_eq!((above[0].line, above[0].point), (9, 1));
        assert_eq!(above[0].file, "f.csv");
        assert!(flag(&obs, &t3, &r3, t7 * 1.001, "f.csv").is_empty());
        let rest = without(&obs, &above);
        assert_eq!(rest.len(), 29);
        assert!(rest.iter().all(|o| o.line != 9));
    }
}
