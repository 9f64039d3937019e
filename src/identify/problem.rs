//! The least-squares problem of identification: measured points at poses,
//! residuals `T(p, q) − M` and the (column-scaled) Jacobian (DESIGN §3).

use crate::model::KinematicModel;
use crate::model::chain::PoseFrames;
use crate::model::params::TCP_SCALE;
use faer::Mat;
use nalgebra::Point3;

/// One measured pose: joint values (SI) and the measured points (`None` where a
/// point was not measured), in the measuring frame (m).
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Joint values, rad or m, in the model's joint order.
    pub q: Vec<f64>,
    /// Measured position of every tool point, if measured.
    pub points: Vec<Option<Point3<f64>>>,
    /// Line of the pose in its source file (for messages), 0 if none.
    pub line: usize,
}

impl Observation {
    /// Number of measured points.
    pub fn measured(&self) -> usize {
        self.points.iter().filter(|p| p.is_some()).count()
    }
}

/// Number of residuals (3 per measured point) of a set of observations.
pub fn residual_count(obs: &[Observation]) -> usize {
    obs.iter().map(|o| 3 * o.measured()).sum()
}

/// Predicted minus measured position of every measured point, stacked
/// (x, y, z per point, poses in order), in metres.
pub fn residuals(model: &KinematicModel, p: &[f64], obs: &[Observation], out: &mut Vec<f64>) {
    out.clear();
    let prep = model.chain.prepare(p);
    let tools: Vec<Point3<f64>> = model
        .chain
        .tools
        .iter()
        .map(|t| Point3::new(p[t.params[0]], p[t.params[1]], p[t.params[2]]))
        .collect();
    for o in obs {
        let f = prep.flange(&o.q);
        for (m, t) in o.points.iter().zip(&tools) {
            if let Some(m) = m {
                let x = f.transform_point(t);
                out.extend_from_slice(&[x.x - m.x, x.y - m.y, x.z - m.z]);
            }
        }
    }
}

/// Error norms `‖T(p, q) − M‖` of every measured point (m).
pub fn error_norms(model: &KinematicModel, p: &[f64], obs: &[Observation]) -> Vec<f64> {
    let mut r = Vec::new();
    residuals(model, p, obs, &mut r);
    r.chunks_exact(3)
        .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
        .collect()
}

/// Residuals (in units of [`TCP_SCALE`], i.e. µm) and the scaled Jacobian
/// `J_s = J · diag(scale) / TCP_SCALE` for the parameters `cols`, so that a
/// unit step in column `j` changes parameter `cols[j]` by its scale.
pub fn scaled_jacobian(
    model: &KinematicModel,
    p: &[f64],
    obs: &[Observation],
    cols: &[usize],
    jac: &mut Mat<f64>,
    res: &mut Vec<f64>,
) {
    let rows = residual_count(obs);
    if jac.nrows() != rows || jac.ncols() != cols.len() {
        *jac = Mat::zeros(rows, cols.len());
    } else {
        jac.fill(0.0);
    }
    res.clear();
    // Which elements and tool coordinates feed which column.
    let scale: Vec<f64> = cols
        .iter()
        .map(|&c| model.params.params[c].scale / TCP_SCALE)
        .collect();
    let mut colmap = vec![None; model.params.len()];
    for (j, &c) in cols.iter().enumerate() {
        colmap[c] = Some(j);
    }
    let elems: Vec<(usize, usize, bool)> = model
        .chain
        .elements
        .iter()
        .enumerate()
        .filter_map(|(i, e)| {
            colmap[e.param].map(|c| {
                (
                    i,
                    c,
                    matches!(e.kind, crate::model::transform::Elementary::Rot(_)),
                )
            })
        })
        .collect();
    let tools: Vec<(Point3<f64>, [Option<usize>; 3])> = model
        .chain
        .tools
        .iter()
        .map(|t| {
            (
                Point3::new(p[t.params[0]], p[t.params[1]], p[t.params[2]]),
                t.params.map(|i| colmap[i]),
            )
        })
        .collect();
    let mut pf = PoseFrames::default();
    let prep = model.chain.prepare(p);
    let mut row = 0;
    for o in obs {
        prep.frames_into(&o.q, &mut pf);
        for (m, (t, tcols)) in o.points.iter().zip(&tools) {
            let Some(m) = m else { continue };
            let x = pf.flange.transform_point(t);
            for &(i, c, rot) in &elems {
                let ef = &pf.elements[i];
                let d = if rot {
                    ef.axis.cross(&(x - ef.origin))
                } else {
                    ef.axis
                };
                let col = jac.col_as_slice_mut(c);
                col[row] += d.x * scale[c];
                col[row + 1] += d.y * scale[c];
                col[row + 2] += d.z * scale[c];
            }
            for (a, tc) in tcols.iter().enumerate() {
                if let Some(c) = *tc {
                    let d = pf.flange.rot.column(a);
                    let col = jac.col_as_slice_mut(c);
                    col[row] += d[0] * scale[c];
                    col[row + 1] += d[1] * scale[c];
                    col[row + 2] += d[2] * scale[c];
                }
            }
            res.extend_from_slice(&[
                (x.x - m.x) / TCP_SCALE,
                (x.y - m.y) / TCP_SCALE,
                (x.z - m.z) / TCP_SCALE,
            ]);
            row += 3;
        }
    }
}

/// The kinematic identification problem: a model and its observations.
pub struct KinematicProblem<'a> {
    /// The calibration model.
    pub model: &'a KinematicModel,
    /// The measured poses.
    pub obs: &'a [Observation],
}

impl crate::identify::gauss_newton::LeastSquares for KinematicProblem<'_> {
    fn rows(&self) -> usize {
        residual_count(self.obs)
    }
    fn residuals(&self, p: &[f64], out: &mut Vec<f64>) {
        residuals(self.model, p, self.obs, out);
        for v in out.iter_mut() {
            *v /= TCP_SCALE;
        }
    }
    fn jacobian(&self, p: &[f64], cols: &[usize], jac: &mut Mat<f64>, res: &mut Vec<f64>) {
        scaled_jacobian(self.model, p, self.obs, cols, jac, res);
    }
    fn scales(&self) -> Vec<f64> {
        self.model.params.scales()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::build::tests::{MIXED, RRP, SCARA, SIX_R};
    use crate::model::describe::parse_toml;
    use crate::model::transform::Frame;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Analytic Jacobian against central finite differences, every parameter
    /// (base, every joint form, structural offsets, tool points), seeded random
    /// poses and parameters; relative error ≤ 1e-6 per column.
    #[test]
    fn jacobian_matches_central_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(2024);
        for text in [SIX_R, MIXED, SCARA, RRP] {
            let mut model = KinematicModel::from_polygon(parse_toml(text, "t.toml").unwrap());
            model.chain.base_pre = Frame::from_xyz_rpy([2.6, 0.4, -0.2], [0.05, -0.1, 0.61]);
            let mut p = model.params.nominal();
            for v in p.iter_mut() {
                *v += rng.random_range(-0.02..0.02);
            }
            let ntool = model.chain.tools.len();
            let obs: Vec<Observation> = (0..8)
                .map(|i| Observation {
                    q: (0..model.chain.dof())
                        .map(|_| rng.random_range(-2.5..2.5))
                        .collect(),
                    points: (0..ntool)
                        .map(|k| {
                            if (i + k) % 3 == 2 {
                                None
                            } else {
                                Some(Point3::new(1.0, 0.5, 0.2))
                            }
                        })
                        .collect(),
                    line: 0,
                })
                .collect();
            let all: Vec<usize> = (0..model.params.len()).collect();
            let mut jac = Mat::zeros(0, 0);
            let mut res = Vec::new();
            scaled_jacobian(&model, &p, &obs, &all, &mut jac, &mut res);
            let mut r0 = Vec::new();
            residuals(&model, &p, &obs, &mut r0);
            for (c, &i) in all.iter().enumerate() {
                let h = 1e-6;
                let mut pp = p.clone();
                pp[i] += h;
                let mut rp = Vec::new();
                residuals(&model, &pp, &obs, &mut rp);
                pp[i] -= 2.0 * h;
                let mut rm = Vec::new();
                residuals(&model, &pp, &obs, &mut rm);
                let s = model.params.params[i].scale / TCP_SCALE;
                let mut num = 0.0;
                let mut den = 0.0;
                for r in 0..rp.len() {
                    let fd = (rp[r] - rm[r]) / (2.0 * h) * s;
                    num += (jac[(r, c)] - fd).powi(2);
                    den += fd * fd;
                }
                let rel = (num / den.max(1e-300)).sqrt();
                assert!(
                    rel <= 1e-6,
                    "{}: {}: relative error {rel:e}",
                    text.lines().nth(1).unwrap_or(""),
                    model.params.params[i].name
                );
            }
            // Residuals in µm agree with the metre residuals.
            for (a, b) in res.iter().zip(&r0) {
                assert!((a * TCP_SCALE - b).abs() < 1e-15);
            }
        }
    }
}
