//! Registration of the measuring frame and the measured points: the base frame
//! `base_pre` and the tool points are estimated before identification, since the
//! measuring system's frame and the reflector positions are unknown.
//!
//! Start: alternate a rigid fit (Kabsch/Horn: SVD of the cross-covariance of
//! model and measured points) with a linear update of every tool point
//! (the mean of `F_j⁻¹ B⁻¹ M_jk` over poses), which decreases the same
//! objective each round; the caller then polishes base and tools by
//! Gauss–Newton.

use crate::error::{Error, Result};
use crate::identify::solve::problem::Observation;
use crate::model::KinematicModel;
use crate::model::transform::Frame;
use nalgebra::{Matrix3, Point3, Vector3};

/// Rigid transform `B` minimising `Σ ‖B a_i − b_i‖²` (Kabsch), `None` if the
/// points are degenerate (fewer than 3, or collinear).
pub fn kabsch(a: &[Point3<f64>], b: &[Point3<f64>]) -> Option<Frame> {
    if a.len() < 3 || a.len() != b.len() {
        return None;
    }
    let n = a.len() as f64;
    let ca = a.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let cb = b.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let mut h = Matrix3::zeros();
    for (pa, pb) in a.iter().zip(b) {
        h += (pa.coords - ca) * (pb.coords - cb).transpose();
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut s = svd.singular_values;
    s.as_mut_slice().sort_by(|x, y| y.total_cmp(x));
    if s[1] < 1e-12 * s[0].max(1e-300) {
        return None;
    }
    let v = vt.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    Some(Frame::new(r, Point3::from(cb - r * ca)))
}

/// Estimates `model.chain.base_pre` and the tool points in `p` (in place) from
/// the observations, with the base correction parameters set to zero.
pub fn register(model: &mut KinematicModel, p: &mut [f64], obs: &[Observation]) -> Result<()> {
    let chain = &model.chain;
    for e in &chain.elements[..chain.base_elements] {
        p[e.param] = 0.0;
    }
    // Flange frames in the robot frame (base_pre = identity).
    let mut c = chain.clone();
    c.base_pre = Frame::identity();
    let prep = c.prepare(p, false);
    let flanges: Vec<Frame> = obs
        .iter()
        .map(|o| prep.flange(&model.nominal_joint_values(&o.q), &[]))
        .collect();
    let ntool = chain.tools.len();
    let mut base = Frame::identity();
    let mut last = f64::INFINITY;
    for _round in 0..200 {
        let mut a = Vec::new();
        let mut b = Vec::new();
        for (o, f) in obs.iter().zip(&flanges) {
            for (k, m) in o.points.iter().enumerate() {
                if let Some(m) = m {
                    let t = &chain.tools[k].params;
                    a.push(f.transform_point(&Point3::new(p[t[0]], p[t[1]], p[t[2]])));
                    b.push(*m);
                }
            }
        }
        base = kabsch(&a, &b).ok_or_else(|| {
            Error::Identification(
                "cannot register the measuring frame: the measured points are degenerate (fewer than 3 or collinear)"
                    .into(),
            )
        })?;
        let binv = base.inverse();
        let mut sse = 0.0;
        for k in 0..ntool {
            let mut sum = Vector3::zeros();
            let mut cnt = 0usize;
            for (o, f) in obs.iter().zip(&flanges) {
                if let Some(m) = &o.points[k] {
                    sum += f.inverse().transform_point(&binv.transform_point(m)).coords;
                    cnt += 1;
                }
            }
            if cnt == 0 {
                return Err(Error::Identification(format!(
                    "tool point '{}' is never measured",
                    chain.tools[k].name
                )));
            }
            let t = sum / cnt as f64;
            let ti = chain.tools[k].params;
            for a in 0..3 {
                p[ti[a]] = t[a];
            }
        }
        for (o, f) in obs.iter().zip(&flanges) {
            for (k, m) in o.points.iter().enumerate() {
                if let Some(m) = m {
                    let t = &chain.tools[k].params;
                    let x = base.transform_point(
                        &f.transform_point(&Point3::new(p[t[0]], p[t[1]], p[t[2]])),
                    );
                    sse += (x - m).norm_squared();
                }
            }
        }
        if last - sse <= 1e-12 * last.max(1e-300) {
            break;
        }
        last = sse;
    }
    model.chain.base_pre = base;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kabsch_recovers_a_rigid_transform() {
        let f = Frame::from_xyz_rpy([2.6, -0.4, 0.3], [0.1, -0.2, 0.61]);
        let a: Vec<Point3<f64>> = (0..10)
            .map(|i| {
                let t = i as f64;
                Point3::new(t.sin(), (2.0 * t).cos(), 0.3 * t)
            })
            .collect();
        let b: Vec<Point3<f64>> = a.iter().map(|p| f.transform_point(p)).collect();
        let g = kabsch(&a, &b).unwrap();
        assert!((g.rot - f.rot).norm() < 1e-12);
        assert!((g.origin - f.origin).norm() < 1e-12);
        assert!(kabsch(&a[..2], &b[..2]).is_none());
    }
}
