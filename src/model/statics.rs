//! Static loads (docs/DESIGN.md §2.4): with zero velocity and acceleration, the
//! recursive Newton–Euler equations reduce to sums over the distal masses.
//! For joint `i` with axis `z_i` through `o_i`:
//!
//! ```text
//! τ_i = z_i · Σ_{j distal} (c_j − o_i) × m_j g      (rotary)
//! f_i = z_i · Σ_{j distal} m_j g                    (prismatic)
//! ```
//!
//! and at the free end `e` of every beam the force `F = Σ m_j g` and moment
//! `M = Σ (c_j − e) × m_j g` of the masses beyond it (the beam link's own mass
//! half at each end), in the beam frame. The loads are computed from the
//! nominal model at the nominal transmitted joint values `C h`: their
//! dependence on the parameter errors is of second order, and a fixed
//! regressor keeps the identification's Jacobian exact.

use crate::model::KinematicModel;
use crate::model::chain::BeamSlot;
use crate::model::polygon::JointKind;
use crate::model::transform::{Elementary, Frame};
use nalgebra::{Point3, Vector3};

/// A point mass carried by a link: mass, and position in the link's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassPoint {
    /// Index of the joint that moves the link.
    pub link: usize,
    /// Centre of gravity in the link frame (m).
    pub local: Point3<f64>,
    /// Mass (kg).
    pub mass: f64,
}

/// Static data of a beam.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamStatic {
    /// Link (joint index) the beam belongs to.
    pub link: usize,
    /// Half of the link's mass, carried at the beam's free end (kg).
    pub half_mass: f64,
}

/// The static model: gravity, masses, beams, backlash thresholds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Statics {
    /// Gravity in the robot frame (m/s²).
    pub gravity: Vector3<f64>,
    /// Link masses and the payload (carried by the last link).
    pub masses: Vec<MassPoint>,
    /// One entry per [`crate::model::chain::Chain::beams`].
    pub beams: Vec<BeamStatic>,
    /// Typical load magnitude per joint (N·m or N): the sum of
    /// `m g |c − o_i|` (rotary) or `m g` (prismatic) over the distal masses at
    /// the zero position, an upper bound of `|F_i|`. Sets scales and the
    /// backlash threshold.
    pub typical_load: Vec<f64>,
    /// `|F_i|` below this fraction of the typical load counts as no load for
    /// backlash (its sign is undefined there).
    pub backlash_threshold: f64,
}

/// The loads of one pose.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseLoads {
    /// `F_i` per joint (N·m or N).
    pub joint: Vec<f64>,
    /// `sign(F_i)`, or 0 below the backlash threshold.
    pub sign: Vec<f64>,
    /// Per beam, the six sub-element values per unit bending compliance and
    /// per unit torsion compliance (docs/DESIGN.md §2.3 formulas, beam frame).
    pub beams: Vec<([f64; 6], [f64; 6])>,
}

/// Frames of a walk through the rigid nominal chain in the robot frame.
pub(crate) struct Walk {
    /// Per joint: axis and origin of its joint-variable element.
    pub axes: Vec<(Vector3<f64>, Point3<f64>)>,
    /// Per joint: the link frame (after its joint-variable element).
    pub links: Vec<Frame>,
    /// Per beam: the frame after its translation, in the beam frame's axes.
    pub beam_ends: Vec<Frame>,
    /// Per beam: its length at the pose (m, positive).
    pub beam_lengths: Vec<f64>,
}

/// Walks the chain in the robot frame (base correction and measuring frame left out).
pub(crate) fn walk(model: &KinematicModel, p: &[f64], q: &[f64]) -> Walk {
    let chain = &model.chain;
    let n = chain.dof();
    let mut w = Walk {
        axes: vec![(Vector3::zeros(), Point3::origin()); n],
        links: vec![Frame::identity(); n],
        beam_ends: Vec::with_capacity(chain.beams.len()),
        beam_lengths: Vec::with_capacity(chain.beams.len()),
    };
    let mut f = chain.base_post;
    let mut next_beam = 0;
    for (i, e) in chain.elements.iter().enumerate().skip(chain.base_elements) {
        let v = p[e.param] + e.joint.map_or(0.0, |j| q[j]);
        if let Some(j) = e.joint {
            let a = match e.kind {
                Elementary::Rot(a) | Elementary::Trans(a) => a,
            };
            w.axes[j] = (f.axis(a), f.origin);
        }
        f.apply(e.kind, v);
        if let Some(j) = e.joint {
            w.links[j] = f;
        }
        if next_beam < chain.beams.len() && chain.beams[next_beam].element == i {
            let slot: &BeamSlot = &chain.beams[next_beam];
            w.beam_ends.push(f.compose(&slot.to_beam));
            w.beam_lengths.push(v.abs());
            next_beam += 1;
        }
    }
    w
}

impl KinematicModel {
    /// Nominal transmitted joint values `q' = C_nominal h`.
    pub fn nominal_joint_values(&self, h: &[f64]) -> Vec<f64> {
        let p = self.params.nominal();
        self.gear
            .joints
            .iter()
            .enumerate()
            .map(|(i, g)| g.transmitted(i, &p, h))
            .collect()
    }

    /// Motor values `h` with `C_nominal h = q` (the controller's inverse gear).
    pub fn nominal_motor_values(&self, q: &[f64]) -> Option<Vec<f64>> {
        let n = q.len();
        let p = self.params.nominal();
        let mut c = nalgebra::DMatrix::<f64>::zeros(n, n);
        for (i, g) in self.gear.joints.iter().enumerate() {
            c[(i, i)] = p[g.ratio];
            for &(m, k) in &g.couplings {
                c[(i, m)] = p[k];
            }
        }
        c.lu()
            .solve(&nalgebra::DVector::from_column_slice(q))
            .map(|v| v.as_slice().to_vec())
    }

    /// Static loads at encoder values `h` (see the module documentation).
    pub fn loads(&self, h: &[f64]) -> PoseLoads {
        self.loads_at(&self.params.nominal(), h)
    }

    /// Static loads at encoder values `h`, given the nominal parameters `p`.
    pub fn loads_at(&self, p: &[f64], h: &[f64]) -> PoseLoads {
        let st = &self.statics;
        let n = self.chain.dof();
        if st.masses.is_empty() {
            return PoseLoads {
                joint: vec![0.0; n],
                sign: vec![0.0; n],
                beams: Vec::new(),
            };
        }
        let q: Vec<f64> = self
            .gear
            .joints
            .iter()
            .enumerate()
            .map(|(i, g)| g.transmitted(i, p, h))
            .collect();
        let w = walk(self, p, &q);
        let g = st.gravity;
        let cogs: Vec<(Point3<f64>, f64, usize)> = st
            .masses
            .iter()
            .map(|m| (w.links[m.link].transform_point(&m.local), m.mass, m.link))
            .collect();
        let mut joint = vec![0.0; n];
        for (i, ji) in joint.iter_mut().enumerate() {
            let (z, o) = w.axes[i];
            let mut v = 0.0;
            for &(c, m, link) in &cogs {
                if link >= i {
                    v += match self.chain.joints[i].kind {
                        JointKind::Revolute => z.dot(&(c - o).cross(&(g * m))),
                        JointKind::Prismatic => z.dot(&(g * m)),
                    };
                }
            }
            *ji = v;
        }
        let sign = joint
            .iter()
            .zip(&st.typical_load)
            .map(|(f, t)| {
                if f.abs() < st.backlash_threshold * t {
                    0.0
                } else {
                    f.signum()
                }
            })
            .collect();
        let mut beams = Vec::with_capacity(st.beams.len());
        for (b, bs) in st.beams.iter().enumerate() {
            let end = &w.beam_ends[b];
            let l = w.beam_lengths[b];
            let mut fw = g * bs.half_mass;
            let mut mw = Vector3::zeros();
            for &(c, m, link) in &cogs {
                if link > bs.link {
                    fw += g * m;
                    mw += (c - end.origin).cross(&(g * m));
                }
            }
            let fl = end.rot.transpose() * fw;
            let ml = end.rot.transpose() * mw;
            let (l2, l3) = (l * l, l * l * l);
            let bend = [
                fl.x * l3 / 3.0 + ml.y * l2 / 2.0,
                fl.y * l3 / 3.0 - ml.x * l2 / 2.0,
                0.0,
                -fl.y * l2 / 2.0 + ml.x * l,
                fl.x * l2 / 2.0 + ml.y * l,
                0.0,
            ];
            let torsion = [0.0, 0.0, 0.0, 0.0, 0.0, ml.z * l];
            beams.push((bend, torsion));
        }
        PoseLoads { joint, sign, beams }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::polygon::{PolyTool, Polygon};
    use crate::model::robot_toml::parse_toml;
    use crate::test_support::{scara_masses, six_r_masses};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Centre of gravity of body `j` at joints `q`, by an independent route:
    /// the chain truncated after joint `j` with the body's centre of gravity as
    /// its measured point, through the generic forward kinematics.
    fn cog(poly: &Polygon, j: usize, c: Point3<f64>, q: &[f64]) -> Point3<f64> {
        let mut t = poly.clone();
        t.joints.truncate(j + 1);
        for x in &mut t.joints {
            x.body = None;
        }
        t.payload = None;
        t.couplings.clear();
        t.tools = vec![PolyTool {
            name: "cog".into(),
            point: c,
        }];
        let m = KinematicModel::from_polygon(t);
        m.chain.point(&m.params.nominal(), &q[..=j], 0)
    }

    fn potential(poly: &Polygon, q: &[f64]) -> f64 {
        let n = poly.joints.len();
        let mut v = 0.0;
        for (j, jt) in poly.joints.iter().enumerate() {
            if let Some(b) = jt.body {
                v -= b.mass * poly.gravity.dot(&cog(poly, j, b.cog, q).coords);
            }
        }
        if let Some(b) = poly.payload {
            v -= b.mass * poly.gravity.dot(&cog(poly, n - 1, b.cog, q).coords);
        }
        v
    }

    /// Joint loads equal `−∂V/∂q_i` of the potential energy (central
    /// differences); prismatic joints included (SCARA).
    #[test]
    fn joint_loads_are_the_gradient_of_the_potential_energy() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for text in [six_r_masses(), scara_masses()] {
            let mut poly = parse_toml(&text, "t.toml").unwrap();
            poly.couplings.clear();
            // A tilted gravity exercises every component (vertical axes too).
            poly.gravity = Vector3::new(1.5, -2.0, -9.5);
            let m = KinematicModel::new(poly.clone(), "t.toml").unwrap();
            for _ in 0..5 {
                let q: Vec<f64> = (0..m.chain.dof())
                    .map(|_| rng.random_range(-2.0..2.0))
                    .collect();
                let loads = m.loads(&q);
                for i in 0..q.len() {
                    let h = 1e-6;
                    let (mut a, mut b) = (q.clone(), q.clone());
                    a[i] += h;
                    b[i] -= h;
                    let tau = -(potential(&poly, &a) - potential(&poly, &b)) / (2.0 * h);
                    let scale = m.statics.typical_load[i];
                    assert!(
                        (loads.joint[i] - tau).abs() <= 1e-6 * scale,
                        "joint {i}: {} vs {tau} (typical {scale})",
                        loads.joint[i]
                    );
                }
            }
        }
    }

    /// Beam end loads: the force is the weight beyond the beam end, the moment
    /// that of the distal masses about it (independent centres of gravity).
    #[test]
    fn beam_loads_from_distal_masses() {
        let mut poly = parse_toml(&six_r_masses(), "t.toml").unwrap();
        poly.couplings.clear();
        let m = KinematicModel::new(poly.clone(), "t.toml").unwrap();
        let q = [0.3, -0.8, 0.5, 1.0, -0.7, 0.2];
        let p = m.params.nominal();
        let w = walk(&m, &p, &q);
        let loads = m.loads(&q);
        let n = q.len();
        for (b, bs) in m.statics.beams.iter().enumerate() {
            let end = w.beam_ends[b];
            let l = w.beam_lengths[b];
            let mut f = poly.gravity * bs.half_mass;
            let mut mo = Vector3::zeros();
            for j in bs.link + 1..n {
                if let Some(body) = poly.joints[j].body {
                    let c = cog(&poly, j, body.cog, &q);
                    f += poly.gravity * body.mass;
                    mo += (c - end.origin).cross(&(poly.gravity * body.mass));
                }
            }
            let pl = poly.payload.unwrap();
            let c = cog(&poly, n - 1, pl.cog, &q);
            f += poly.gravity * pl.mass;
            mo += (c - end.origin).cross(&(poly.gravity * pl.mass));
            let (fl, ml) = (end.rot.transpose() * f, end.rot.transpose() * mo);
            let (bend, tors) = loads.beams[b];
            let want = fl.x * l.powi(3) / 3.0 + ml.y * l * l / 2.0;
            assert!(
                (bend[0] - want).abs() <= 1e-9 * want.abs().max(1.0),
                "beam {b}"
            );
            assert!(
                (tors[5] - ml.z * l).abs() <= 1e-9 * (ml.z * l).abs().max(1.0),
                "beam {b}: {} vs {}",
                tors[5],
                ml.z * l
            );
            assert!(
                (bend[4] - (fl.x * l * l / 2.0 + ml.y * l)).abs() <= 1e-9 * bend[4].abs().max(1.0)
            );
        }
    }
}
