//! Inverse kinematics of the calibration model, what a controller knowing
//! only its model (the nominal one, or a calibrated one for compensation)
//! uses to turn target positions of a measured point into motor encoder
//! values.
//!
//! Position targets of a measured point: Levenberg–Marquardt on the motor
//! values `h` of the full model, `min ‖T(p, h) − X‖² + μ‖h − h₀‖²`, from the
//! current configuration `h₀` (the pull toward it selects a solution of the
//! redundant position-only problem and fades as the error vanishes).
//! Pose targets of the flange: closed forms for a spherical-wrist 6R arm and a
//! SCARA on the rigid chain ([`spherical_wrist`], [`scara`]), numerical
//! fallback otherwise ([`inverse_pose_joints`]).

use crate::error::{Error, Result};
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

/// Motor values that put point `k` at `target`, starting from `h0`.
pub fn inverse(
    model: &KinematicModel,
    p: &[f64],
    target: &Point3<f64>,
    k: usize,
    h0: &[f64],
    opts: &IkOptions,
) -> Result<Vec<f64>> {
    let err = |h: &[f64]| DVector::from_column_slice((model.point(p, h, k) - target).as_slice());
    let h = levenberg_marquardt(&err, h0, opts, true)?;
    check_limits(model, h)
}

/// Levenberg–Marquardt on `min ‖err(x)‖²` from `x0` with a central-difference
/// Jacobian; with `pull`, plus `μ ‖x − x₀‖²` where `μ = regularisation · ‖err‖`
/// (the pull toward the start selects a solution of a redundant problem and
/// fades as the error vanishes, so it does not bias the solution).
fn levenberg_marquardt(
    err: &dyn Fn(&[f64]) -> DVector<f64>,
    x0: &[f64],
    opts: &IkOptions,
    pull: bool,
) -> Result<Vec<f64>> {
    let n = x0.len();
    let mut x = x0.to_vec();
    let mut e = err(&x);
    let mut lambda = 1e-3;
    for _ in 0..opts.max_iterations {
        if e.norm() < opts.tolerance {
            return Ok(x);
        }
        let mut j = DMatrix::<f64>::zeros(e.len(), n);
        for c in 0..n {
            let (mut a, mut b) = (x.clone(), x.clone());
            a[c] += 1e-7;
            b[c] -= 1e-7;
            j.set_column(c, &((err(&a) - err(&b)) / 2e-7));
        }
        let mu = if pull {
            opts.regularisation * e.norm()
        } else {
            0.0
        };
        let reg = DVector::from_iterator(n, x.iter().zip(x0).map(|(a, b)| a - b));
        loop {
            let a = j.transpose() * &j + DMatrix::identity(n, n) * (lambda + mu);
            let g = j.transpose() * &e + &reg * mu;
            let Some(step) = a.lu().solve(&(-g)) else {
                return Err(Error::Model("inverse kinematics: singular system".into()));
            };
            let trial: Vec<f64> = x.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            let et = err(&trial);
            if et.norm() < e.norm() {
                x = trial;
                e = et;
                lambda = (lambda * 0.3).max(1e-12);
                break;
            }
            lambda *= 10.0;
            if lambda > 1e8 {
                return Err(Error::Model(format!(
                    "inverse kinematics did not converge: {:.3e} from the target",
                    e.norm()
                )));
            }
        }
    }
    if e.norm() < opts.tolerance {
        return Ok(x);
    }
    Err(Error::Model(format!(
        "inverse kinematics: {} iterations, still {:.3e} from the target",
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
            return Err(Error::Model(format!(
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
    use crate::model::robot_toml::load_robot;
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
                let target = model.point(&p, &h1, 0);
                let h = inverse(&model, &p, &target, 0, &h0, &IkOptions::default()).unwrap();
                let e = (model.point(&p, &h, 0) - target).norm();
                assert!(e < 1e-10, "{name}: {e:e} m");
            }
        }
    }
}

/// Moves every angle of `q` (except the indices in `linear`) by whole turns
/// to its representative nearest to `q0`.
fn wrap_near(q: &mut [f64], q0: &[f64], linear: &[usize]) {
    use std::f64::consts::TAU;
    for (i, (qi, r)) in q.iter_mut().zip(q0).enumerate() {
        if !linear.contains(&i) {
            *qi += TAU * ((*r - *qi) / TAU).round();
        }
    }
}

/// Sorts joint solutions by their distance to `q0`, nearest first.
fn nearest_first<const N: usize>(sols: &mut [[f64; N]], q0: &[f64]) {
    let dist = |q: &[f64; N]| q.iter().zip(q0).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
    sols.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
}

/// Rotation by `a` about `axis`.
fn rot(axis: &nalgebra::Vector3<f64>, a: f64) -> nalgebra::Matrix3<f64> {
    *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(*axis), a).matrix()
}

/// Signed angle from `a` to `b` about `axis`, of their components ⟂ `axis`.
fn angle_about(
    a: &nalgebra::Vector3<f64>,
    b: &nalgebra::Vector3<f64>,
    axis: &nalgebra::Vector3<f64>,
) -> f64 {
    use crate::model::transform::{perpendicular, signed_angle};
    signed_angle(&perpendicular(a, axis), &perpendicular(b, axis), axis)
}

/// Closed-form inverse kinematics of a 6R arm with a spherical wrist (axes 2
/// and 3 parallel and perpendicular to axis 1, axes 4, 5, 6 meeting in the
/// wrist centre, 4 ⟂ 5 ⟂ 6), on the rigid kinematic chain at parameters `p`
/// (product-of-exponentials form: the axes at the zero position).
/// `target` is the flange pose in the model's frame; returns every solution
/// (up to 8: shoulder, elbow, wrist) as chain joint values, the ones nearest
/// to `q0` first.
pub mod spherical_wrist {
    use super::{angle_about, nearest_first, rot, wrap_near};
    use crate::error::{Error, Result};
    use crate::model::KinematicModel;
    use crate::model::chain::PoseFrames;
    use crate::model::polygon::JointKind;
    use crate::model::transform::{Axis, Frame};
    use nalgebra::{Point3, Vector3};

    /// Solutions of `a cos x + b sin x = c`.
    fn trig(a: f64, b: f64, c: f64) -> Vec<f64> {
        let r = (a * a + b * b).sqrt();
        if r < 1e-12 || c.abs() > r * (1.0 + 1e-12) {
            return vec![];
        }
        let phi = b.atan2(a);
        let d = (c / r).clamp(-1.0, 1.0).acos();
        if d < 1e-12 {
            vec![phi]
        } else {
            vec![phi + d, phi - d]
        }
    }

    /// The solver's data: axes at the zero position and the zero flange pose.
    pub struct SphericalWristSolver {
        z: [Vector3<f64>; 6],
        o: [Point3<f64>; 6],
        wrist: Point3<f64>,
        flange0: Frame,
    }

    impl SphericalWristSolver {
        /// Checks the structure and prepares the solver.
        pub fn new(model: &KinematicModel, p: &[f64]) -> Result<SphericalWristSolver> {
            let c = &model.chain;
            if c.dof() != 6 || c.joints.iter().any(|j| j.kind != JointKind::Revolute) {
                return Err(Error::Model("closed-form IK: a 6R arm is needed".into()));
            }
            let mut pf = PoseFrames::default();
            c.frames_into(p, &[0.0; 6], &mut pf);
            let z: [Vector3<f64>; 6] = std::array::from_fn(|i| pf.joint_frames[i].axis(Axis::Z));
            let o: [Point3<f64>; 6] = std::array::from_fn(|i| pf.joint_frames[i].origin);
            let par = |a: &Vector3<f64>, b: &Vector3<f64>| 1.0 - a.dot(b).abs() < 1e-9;
            let perp = |a: &Vector3<f64>, b: &Vector3<f64>| a.dot(b).abs() < 1e-9;
            // Wrist centre: closest point of axes 4 and 5 (they must meet there, and 6 too).
            let w0 = o[3] - o[4];
            let (b, d, e) = (z[3].dot(&z[4]), z[3].dot(&w0), z[4].dot(&w0));
            let den = 1.0 - b * b;
            if den < 1e-12 {
                return Err(Error::Model(
                    "closed-form IK: wrist axes 4 and 5 are parallel".into(),
                ));
            }
            let t = (b * e - d) / den;
            let wrist = o[3] + z[3] * t;
            let on = |i: usize| {
                let r = wrist - o[i];
                (r - z[i] * r.dot(&z[i])).norm() < 1e-9
            };
            if !(par(&z[1], &z[2])
                && perp(&z[0], &z[1])
                && perp(&z[3], &z[4])
                && perp(&z[4], &z[5])
                && on(3)
                && on(4)
                && on(5))
            {
                return Err(Error::Model(
                    "closed-form IK: not a spherical-wrist arm (axes 2 ∥ 3 ⟂ 1, axes 4, 5, 6 meeting, 4 ⟂ 5 ⟂ 6)".into(),
                ));
            }
            Ok(SphericalWristSolver {
                z,
                o,
                wrist,
                flange0: pf.flange,
            })
        }

        /// All solutions for the flange pose `target`, nearest to `q0` first.
        pub fn solve(&self, target: &Frame, q0: &[f64]) -> Vec<[f64; 6]> {
            let (z, o) = (&self.z, &self.o);
            // Wrist centre of the target: w = T · T0⁻¹ · w0.
            let w = target.transform_point(&self.flange0.inverse().transform_point(&self.wrist));
            let mut out = Vec::new();
            // q1: the wrist centre must lie at the arm plane's offset along z2.
            let u = w - o[0];
            let up = u - z[0] * u.dot(&z[0]);
            let e = z[0].cross(&z[1]);
            let c = (self.wrist - o[1]).dot(&z[1]) - (o[0] - o[1]).dot(&z[1]);
            for q1 in trig(up.dot(&z[1]), up.dot(&e), c) {
                let w1 = o[0] + rot(&z[0], -q1) * u;
                // q3: planar triangle in the plane ⟂ z2 through axes 2, 3 and the wrist.
                let flat = |v: Vector3<f64>| v - z[1] * v.dot(&z[1]);
                let a32 = flat(o[2] - o[1]);
                let wc0 = flat(self.wrist - o[2]);
                let d = flat(w1 - o[1]);
                let (l1, l2, dd) = (a32.norm(), wc0.norm(), d.norm());
                let cg = (l1 * l1 + l2 * l2 - dd * dd) / (2.0 * l1 * l2);
                if cg.abs() > 1.0 + 1e-12 {
                    continue;
                }
                let g0 = angle_about(&(-a32), &wc0, &z[1]);
                let g = cg.clamp(-1.0, 1.0).acos();
                for gs in [g, -g] {
                    let q3 = gs - g0;
                    let w3 = o[2] + rot(&z[2], q3) * (self.wrist - o[2]);
                    let q2 = angle_about(&flat(w3 - o[1]), &d, &z[1]);
                    // Wrist: R_w = (R1 R2 R3)ᵀ R R0ᵀ = Rot(z4,q4) Rot(z5,q5) Rot(z6,q6).
                    let r123 = rot(&z[0], q1) * rot(&z[1], q2) * rot(&z[2], q3);
                    let rw = r123.transpose() * target.rot * self.flange0.rot.transpose();
                    let v = rw * z[5];
                    let b5 = z[3].dot(&z[4].cross(&z[5]));
                    for q5 in trig(z[3].dot(&z[5]), b5, z[3].dot(&v)) {
                        let m = rot(&z[4], q5) * z[5];
                        let q4 = angle_about(&m, &v, &z[3]);
                        let r45 = rot(&z[3], q4) * rot(&z[4], q5);
                        let x = z[4];
                        let q6 = angle_about(&x, &(r45.transpose() * rw * x), &z[5]);
                        let mut q = [q1, q2, q3, q4, q5, q6];
                        wrap_near(&mut q, q0, &[]);
                        out.push(q);
                    }
                }
            }
            nearest_first(&mut out, q0);
            out
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use crate::model::robot_toml::load_robot;
        use rand::{RngExt, SeedableRng};
        use rand_chacha::ChaCha8Rng;

        /// Every solution reproduces the target flange pose (1e-9 m, 1e-9 rad),
        /// and the nearest one is the configuration the pose came from.
        #[test]
        fn closed_form_reproduces_the_pose() {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios/robots/six_axis.toml");
            let model = KinematicModel::new(load_robot(&path, None, None).unwrap(), "six").unwrap();
            let p = model.params.nominal();
            let s = SphericalWristSolver::new(&model, &p).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(8);
            for _ in 0..20 {
                let q: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
                let target = model.chain.flange(&p, &q);
                let sols = s.solve(&target, &q);
                assert!(sols.len() >= 2, "{} solutions", sols.len());
                for sol in &sols {
                    let f = model.chain.flange(&p, sol);
                    assert!((f.origin - target.origin).norm() < 1e-9, "{sol:?}");
                    assert!((f.rot - target.rot).norm() < 1e-9, "{sol:?}");
                }
                let near = &sols[0];
                let d: f64 = near
                    .iter()
                    .zip(&q)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(d < 1e-8, "nearest solution {near:?} vs {q:?}");
            }
            // Not a spherical wrist: refused.
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios/robots/scara.toml");
            let scara =
                KinematicModel::new(load_robot(&path, None, None).unwrap(), "scara").unwrap();
            assert!(SphericalWristSolver::new(&scara, &scara.params.nominal()).is_err());
        }
    }
}

/// Closed-form inverse kinematics of a SCARA (RRPR with all axes vertical and
/// parallel): the arm's two rotations from the planar triangle, the screw
/// from the height, the tool rotation from the remaining angle about the
/// vertical. Same conventions as [`spherical_wrist`]; up to 2 solutions.
pub mod scara {
    use super::{angle_about, nearest_first, rot, wrap_near};
    use crate::error::{Error, Result};
    use crate::model::KinematicModel;
    use crate::model::chain::PoseFrames;
    use crate::model::polygon::JointKind;
    use crate::model::transform::{Axis, Frame};
    use nalgebra::{Point3, Vector3};

    /// The SCARA solver.
    pub struct ScaraSolver {
        z: [Vector3<f64>; 4],
        o: [Point3<f64>; 4],
        flange0: Frame,
    }

    impl ScaraSolver {
        /// Checks the structure (R R P R, all axes parallel) and prepares.
        pub fn new(model: &KinematicModel, p: &[f64]) -> Result<ScaraSolver> {
            let c = &model.chain;
            let kinds: Vec<JointKind> = c.joints.iter().map(|j| j.kind).collect();
            if kinds
                != [
                    JointKind::Revolute,
                    JointKind::Revolute,
                    JointKind::Prismatic,
                    JointKind::Revolute,
                ]
            {
                return Err(Error::Model(
                    "closed-form IK: a RRPR SCARA is needed".into(),
                ));
            }
            let mut pf = PoseFrames::default();
            c.frames_into(p, &[0.0; 4], &mut pf);
            let z: [Vector3<f64>; 4] = std::array::from_fn(|i| pf.joint_frames[i].axis(Axis::Z));
            let o: [Point3<f64>; 4] = std::array::from_fn(|i| pf.joint_frames[i].origin);
            if z.iter().any(|a| 1.0 - a.dot(&z[0]).abs() > 1e-9) {
                return Err(Error::Model(
                    "closed-form IK: the SCARA's axes are not parallel".into(),
                ));
            }
            Ok(ScaraSolver {
                z,
                o,
                flange0: pf.flange,
            })
        }

        /// All solutions for the flange pose `target`, nearest to `q0` first.
        pub fn solve(&self, target: &Frame, q0: &[f64]) -> Vec<[f64; 4]> {
            let (z, o) = (&self.z, &self.o);
            let flat = |v: Vector3<f64>| v - z[0] * v.dot(&z[0]);
            // A point on axis 4 follows joints 1–3 only.
            let p4 = target.transform_point(&self.flange0.inverse().transform_point(&o[3]));
            let d = flat(p4 - o[0]);
            let a12 = flat(o[1] - o[0]);
            let a24 = flat(o[3] - o[1]);
            let (l1, l2, dd) = (a12.norm(), a24.norm(), d.norm());
            let c2 = (dd * dd - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
            let mut out = Vec::new();
            if c2.abs() > 1.0 + 1e-12 {
                return out;
            }
            let g0 = angle_about(&a12, &a24, &z[0]);
            let g = c2.clamp(-1.0, 1.0).acos();
            for gs in [g, -g] {
                // Angle at joint 2 between the arm directions, about z1 (z2 may be ±z1).
                let q2 = (gs - g0) * z[1].dot(&z[0]).signum();
                let reach = a12 + rot(&z[1], q2) * a24;
                let q1 = angle_about(&reach, &d, &z[0]);
                let r12 = rot(&z[0], q1) * rot(&z[1], q2);
                let moved = o[0] + r12 * (o[3] - o[0]);
                let z3 = r12 * z[2];
                let q3 = (p4 - moved).dot(&z3);
                let rw = r12.transpose() * target.rot * self.flange0.rot.transpose();
                let x = z[3]
                    .cross(&Vector3::x())
                    .try_normalize(1e-9)
                    .unwrap_or_else(|| z[3].cross(&Vector3::y()).normalize());
                let q4 = angle_about(&x, &(rw * x), &z[3]);
                let mut q = [q1, q2, q3, q4];
                wrap_near(&mut q, q0, &[2]);
                out.push(q);
            }
            nearest_first(&mut out, q0);
            out
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use crate::model::robot_toml::load_robot;
        use rand::{RngExt, SeedableRng};
        use rand_chacha::ChaCha8Rng;

        #[test]
        fn scara_closed_form_reproduces_the_pose() {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios/robots/scara.toml");
            let model =
                KinematicModel::new(load_robot(&path, None, None).unwrap(), "scara").unwrap();
            let p = model.params.nominal();
            let s = ScaraSolver::new(&model, &p).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(12);
            for _ in 0..20 {
                let q = vec![
                    rng.random_range(-2.0..2.0),
                    rng.random_range(0.3..2.3),
                    rng.random_range(0.0..0.3),
                    rng.random_range(-3.0..3.0),
                ];
                let target = model.chain.flange(&p, &q);
                let sols = s.solve(&target, &q);
                assert_eq!(sols.len(), 2);
                for sol in &sols {
                    let f = model.chain.flange(&p, sol);
                    assert!((f.origin - target.origin).norm() < 1e-9, "{sol:?} vs {q:?}");
                    assert!((f.rot - target.rot).norm() < 1e-9, "{sol:?} vs {q:?}");
                }
                let d: f64 = sols[0]
                    .iter()
                    .zip(&q)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(d < 1e-8, "nearest {:?} vs {q:?}", sols[0]);
            }
        }
    }
}

/// Chain joint values for the flange pose `target` on the rigid kinematic
/// chain: the closed form where the arm has one (spherical-wrist 6R, SCARA),
/// the solution nearest to `q0` within the joint limits; otherwise
/// Levenberg–Marquardt on position and orientation (rotation-vector error,
/// 1 m ≙ 1 rad) from `q0`.
pub fn inverse_pose_joints(
    model: &KinematicModel,
    p: &[f64],
    target: &crate::model::transform::Frame,
    q0: &[f64],
) -> Result<Vec<f64>> {
    let within = |q: &[f64]| {
        model
            .chain
            .joints
            .iter()
            .zip(q)
            .all(|(j, v)| j.limits.is_none_or(|[lo, hi]| (lo..=hi).contains(v)))
    };
    if let Ok(s) = spherical_wrist::SphericalWristSolver::new(model, p) {
        return s
            .solve(target, q0)
            .into_iter()
            .map(|q| q.to_vec())
            .find(|q| within(q))
            .ok_or_else(|| {
                Error::Model(
                    "inverse kinematics: the pose is out of reach or outside the joint limits"
                        .into(),
                )
            });
    }
    if let Ok(s) = scara::ScaraSolver::new(model, p) {
        return s
            .solve(target, q0)
            .into_iter()
            .map(|q| q.to_vec())
            .find(|q| within(q))
            .ok_or_else(|| {
                Error::Model(
                    "inverse kinematics: the pose is out of reach or outside the joint limits"
                        .into(),
                )
            });
    }
    // Numerical fallback.
    let err = |q: &[f64]| {
        let f = model.chain.flange(p, q);
        let dr = nalgebra::Rotation3::from_matrix_unchecked(target.rot.transpose() * f.rot)
            .scaled_axis();
        let dp = f.origin - target.origin;
        DVector::from_vec(vec![dp.x, dp.y, dp.z, dr.x, dr.y, dr.z])
    };
    let opts = IkOptions {
        tolerance: 1e-11,
        max_iterations: 200,
        ..IkOptions::default()
    };
    let q = levenberg_marquardt(&err, q0, &opts, false)?;
    if within(&q) {
        Ok(q)
    } else {
        Err(Error::Model(
            "inverse kinematics: the solution is outside the joint limits".into(),
        ))
    }
}

#[cfg(test)]
mod pose_tests {
    use super::*;
    use crate::model::robot_toml::load_robot;

    /// A pose out of reach is the model's error, labelled so (not
    /// "simulation", which is the true robot's).
    #[test]
    fn an_unreachable_pose_is_a_model_error() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/six_axis.toml");
        let model = KinematicModel::new(load_robot(&path, None, None).unwrap(), "six").unwrap();
        let p = model.params.nominal();
        let q = vec![0.2; 6];
        let mut target = model.chain.flange(&p, &q);
        target.origin.x += 100.0;
        let e = inverse_pose_joints(&model, &p, &target, &q).unwrap_err();
        assert!(matches!(e, crate::error::Error::Model(_)), "{e:?}");
        let m = e.to_string();
        assert!(m.starts_with("model: inverse kinematics"), "{m}");
    }

    /// Closed form for the bundled arms, numerical fallback for the others.
    #[test]
    fn pose_targets_on_every_kind_of_arm() {
        for name in ["six_axis", "scara", "abb_irb120"] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join(format!("scenarios/robots/{name}.toml"));
            let model = KinematicModel::new(load_robot(&path, None, None).unwrap(), name).unwrap();
            let p = model.params.nominal();
            let n = model.chain.dof();
            let q: Vec<f64> = (0..n)
                .map(|i| {
                    if i == 2 && name == "scara" {
                        0.1
                    } else {
                        0.3 + 0.1 * i as f64
                    }
                })
                .collect();
            let target = model.chain.flange(&p, &q);
            let start: Vec<f64> = q.iter().map(|v| v + 0.05).collect();
            let sol = inverse_pose_joints(&model, &p, &target, &start).unwrap();
            let f = model.chain.flange(&p, &sol);
            assert!(
                (f.origin - target.origin).norm() < 1e-9 && (f.rot - target.rot).norm() < 1e-9,
                "{name}"
            );
        }
        // Axis 6 off the wrist centre: no closed form, the numerical fallback.
        let text = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios/robots/six_axis_kinematic.toml"),
        )
        .unwrap()
        .replace("point = [1.68, 0.0, 2.055]", "point = [1.68, 0.05, 2.055]");
        let poly = crate::model::robot_toml::parse_toml(&text, "k.toml").unwrap();
        let model = KinematicModel::new(poly, "k.toml").unwrap();
        assert!(
            spherical_wrist::SphericalWristSolver::new(&model, &model.params.nominal()).is_err()
        );
        let p = model.params.nominal();
        let q = [0.2, -0.6, 0.4, 0.3, -0.5, 0.1];
        let target = model.chain.flange(&p, &q);
        let sol = inverse_pose_joints(&model, &p, &target, &q.map(|v| v + 0.02)).unwrap();
        assert!((model.chain.flange(&p, &sol).origin - target.origin).norm() < 1e-9);
    }
}
