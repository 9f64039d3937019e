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
    let mut pf = PoseFrames::default();
    for o in obs {
        model.chain.frames_into(p, &o.q, &mut pf);
        for (k, m) in o.points.iter().enumerate() {
            if let Some(m) = m {
                let x = model.chain.tool_position(&pf, p, k);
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
    let np = model.params.len();
    let mut colmap = vec![None; np];
    for (j, &c) in cols.iter().enumerate() {
        colmap[c] = Some(j);
    }
    let scale: Vec<f64> = model.params.params.iter().map(|q| q.scale / TCP_SCALE).collect();
    let mut pf = PoseFrames::default();
    let mut row = 0;
    for o in obs {
        model.chain.frames_into(p, &o.q, &mut pf);
        for (k, m) in o.points.iter().enumerate() {
            let Some(m) = m else { continue };
            let x = model.chain.point_jacobian(
                &pf,
                p,
                k,
                |pi| colmap[pi],
                |r, c, v| jac[(row + r, c)] += v * scale[cols[c]],
            );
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
