//! Static loads (DESIGN §2.4): with zero velocity and acceleration, the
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
    /// per unit torsion compliance (DESIGN §2.3 formulas, beam frame).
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

    /// Static loads at encoder values `h` (see the module documentation).
    pub fn loads(&self, h: &[f64]) -> PoseLoads {
        let st = &self.statics;
        let n = self.chain.dof();
        let p = self.params.nominal();
        let q = self.nominal_joint_values(h);
        let w = walk(self, &p, &q);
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
