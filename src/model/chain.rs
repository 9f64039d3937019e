//! The kinematic chain `X = B · A_1(q_1) · … · A_n(q_n) · W` (docs/DESIGN.md §2.1) as a
//! sequence of parameterised elementary transforms, with forward kinematics
//! and the analytic Jacobian of every measured point with respect to every
//! parameter.

use crate::model::polygon::JointKind;
use crate::model::transform::{Elementary, Frame};
use nalgebra::{Point3, Vector3};

/// Which of the paper's joint transformations a joint uses (docs/DESIGN.md §2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum JointForm {
    /// (a) rotary, next axis not parallel: `Rz(θ+q) Tz(d) Tx(a) Rx(α) Tz(s)`.
    A,
    /// (b) rotary, next axis parallel (Hayati): `Rz(θ+q) Tx(a) Rx(α) Ry(β) Tz(s)`.
    B,
    /// (c) prismatic: `Rz(θ) Tx(a) Tz(q+d) Rx(α) Ry(β) Tz(s)`; `θ`, `a` and `s`
    /// place the (kinematically irrelevant) axis position and are structural.
    C,
    /// Last joint, rotary: `Rz(θ+q)`.
    LastRevolute,
    /// Last joint, prismatic: `Tz(q+d)`.
    LastPrismatic,
}

/// One elementary transform of the chain: its value is `p[param]` plus, for
/// the element that carries the joint action, the joint value `q[joint]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Element {
    /// Rotation or translation, and about/along which axis.
    pub kind: Elementary,
    /// Index into the parameter vector.
    pub param: usize,
    /// The joint whose value is added, if this element carries the joint action.
    pub joint: Option<usize>,
}

/// A joint of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// Joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The joint transformation form chosen from the nominal geometry.
    pub form: JointForm,
    /// Range of the joint's elements in [`Chain::elements`].
    pub elements: std::ops::Range<usize>,
    /// Joint limits, if known.
    pub limits: Option<[f64; 2]>,
}

/// A measured point: its coordinates in the last joint's frame are parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolPoint {
    /// Name of the point.
    pub name: String,
    /// Parameter indices of the x, y, z coordinates.
    pub params: [usize; 3],
}

/// A beam (docs/DESIGN.md §2.3): after the translation element `element`, the
/// differential transformation of the beam's deflection is applied in the
/// beam frame (z along the beam), realised as `Tx(dx) Ty(dy) Tz(dz) Rx(εx)
/// Ry(εy) Rz(εz)`: equal to the differential transformation of docs/DESIGN.md §2.3 to first order in the (µrad)
/// deflections, and rigid, so that every frame stays orthonormal and every
/// analytic derivative exact.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamSlot {
    /// Index of the translation element the beam follows.
    pub element: usize,
    /// Rotation from the element frame to the beam frame (a cyclic permutation
    /// of the axes, sign-flipped for a negative translation).
    pub to_beam: Frame,
}

/// Order of the six differential sub-elements of a beam.
pub const BEAM_SUB_ELEMENTS: [Elementary; 6] = [
    Elementary::Trans(crate::model::transform::Axis::X),
    Elementary::Trans(crate::model::transform::Axis::Y),
    Elementary::Trans(crate::model::transform::Axis::Z),
    Elementary::Rot(crate::model::transform::Axis::X),
    Elementary::Rot(crate::model::transform::Axis::Y),
    Elementary::Rot(crate::model::transform::Axis::Z),
];

/// The kinematic chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Constant frame applied first: the robot base in the measuring frame
    /// (from the description, or from the registration of measured data).
    pub base_pre: Frame,
    /// Number of leading elements that form the base correction
    /// `Tx Ty Tz Rz Ry Rx`; after them [`Chain::base_post`] is applied.
    pub base_elements: usize,
    /// Constant frame from the robot base frame to joint 1's frame.
    pub base_post: Frame,
    /// All elements: base correction, then the joints in order.
    pub elements: Vec<Element>,
    /// The joints.
    pub joints: Vec<ChainJoint>,
    /// The measured points.
    pub tools: Vec<ToolPoint>,
    /// The beams, in chain order.
    pub beams: Vec<BeamSlot>,
}

/// The world axis and origin of one element's frame, as needed by the Jacobian.
#[derive(Debug, Clone, Copy, Default)]
pub struct ElementFrame {
    /// Direction of the element's axis in the measuring frame.
    pub axis: Vector3<f64>,
    /// Origin of the element's frame in the measuring frame.
    pub origin: Point3<f64>,
}

/// Forward kinematics of one pose, kept for computing points and Jacobians.
#[derive(Debug, Clone, Default)]
pub struct PoseFrames {
    /// Per element, the frame *before* the element is applied.
    pub elements: Vec<ElementFrame>,
    /// The last joint's frame (the flange), in which tool points are given.
    pub flange: Frame,
    /// Per joint, its frame before its first element (on the joint axis).
    pub joint_frames: Vec<Frame>,
    /// Per beam, the frames before its six sub-elements (when beams are applied).
    pub beam_elements: Vec<[ElementFrame; 6]>,
}

/// Applies beam `slot` with sub-element values `v` to frame `f`, recording the
/// sub-element frames in `rec`.
#[inline]
fn apply_beam(f: &mut Frame, slot: &BeamSlot, v: &[f64; 6], rec: Option<&mut [ElementFrame; 6]>) {
    let mut g = f.compose(&slot.to_beam);
    match rec {
        Some(rec) => {
            for (c, e) in BEAM_SUB_ELEMENTS.iter().enumerate() {
                let a = match e {
                    Elementary::Rot(a) | Elementary::Trans(a) => *a,
                };
                rec[c] = ElementFrame {
                    axis: g.axis(a),
                    origin: g.origin,
                };
                g.apply(*e, v[c]);
            }
        }
        None => {
            for (c, e) in BEAM_SUB_ELEMENTS.iter().enumerate() {
                g.apply(*e, v[c]);
            }
        }
    }
    *f = g.compose(&slot.to_beam.inverse());
}

impl Chain {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Value of element `e` for parameters `p` and joints `q`.
    #[inline]
    fn value(e: &Element, p: &[f64], q: &[f64]) -> f64 {
        p[e.param] + e.joint.map_or(0.0, |j| q[j])
    }

    /// Forward kinematics of the rigid chain: fills `out` with the frame before
    /// every element and the flange frame.
    pub fn frames_into(&self, p: &[f64], q: &[f64], out: &mut PoseFrames) {
        self.frames_with_beams(p, q, &[], out)
    }

    /// Forward kinematics with beam deflections `beams` (six sub-element values
    /// per beam, in [`Chain::beams`] order; empty for a rigid chain).
    pub fn frames_with_beams(
        &self,
        p: &[f64],
        q: &[f64],
        beams: &[[f64; 6]],
        out: &mut PoseFrames,
    ) {
        out.elements.clear();
        out.joint_frames.clear();
        out.beam_elements.clear();
        let mut next_beam = 0;
        let mut f = self.base_pre;
        let mut next_joint = 0;
        for (i, e) in self.elements.iter().enumerate() {
            if i == self.base_elements {
                f = f.compose(&self.base_post);
            }
            if next_joint < self.joints.len() && self.joints[next_joint].elements.start == i {
                out.joint_frames.push(f);
                next_joint += 1;
            }
            let axis = match e.kind {
                Elementary::Rot(a) | Elementary::Trans(a) => a,
            };
            out.elements.push(ElementFrame {
                axis: f.axis(axis),
                origin: f.origin,
            });
            f.apply(e.kind, Self::value(e, p, q));
            if !beams.is_empty()
                && next_beam < self.beams.len()
                && self.beams[next_beam].element == i
            {
                let mut rec = [ElementFrame::default(); 6];
                apply_beam(
                    &mut f,
                    &self.beams[next_beam],
                    &beams[next_beam],
                    Some(&mut rec),
                );
                out.beam_elements.push(rec);
                next_beam += 1;
            }
        }
        if self.elements.len() == self.base_elements {
            f = f.compose(&self.base_post);
        }
        out.flange = f;
    }

    /// Forward kinematics: the flange frame.
    pub fn flange(&self, p: &[f64], q: &[f64]) -> Frame {
        let mut pf = PoseFrames::default();
        self.frames_into(p, q, &mut pf);
        pf.flange
    }

    /// Position of tool point `k` given the pose frames.
    #[inline]
    pub fn tool_position(&self, frames: &PoseFrames, p: &[f64], k: usize) -> Point3<f64> {
        let t = &self.tools[k].params;
        frames
            .flange
            .transform_point(&Point3::new(p[t[0]], p[t[1]], p[t[2]]))
    }

    /// Position of tool point `k` at parameters `p` and joints `q`.
    pub fn point(&self, p: &[f64], q: &[f64], k: usize) -> Point3<f64> {
        let mut pf = PoseFrames::default();
        self.frames_into(p, q, &mut pf);
        self.tool_position(&pf, p, k)
    }
}

/// A constant element inside a run: its axis and origin in the run's start frame.
#[derive(Debug, Clone, Copy)]
struct RunElement {
    index: usize,
    axis: Vector3<f64>,
    origin: Point3<f64>,
}

/// What starts a segment: a joint-variable element or a beam.
#[derive(Debug, Clone, Copy)]
enum SegmentStart {
    Joint {
        var: usize,
        kind: Elementary,
        constant: f64,
        joint: usize,
    },
    Beam(usize),
}

/// A pose-dependent step and the run of constant elements after it.
#[derive(Debug, Clone)]
struct Segment {
    start: SegmentStart,
    run: Frame,
    run_elements: Vec<RunElement>,
}

/// The chain evaluated at fixed parameters: the constant elements between two
/// pose-dependent steps (joint-variable elements, beams) are multiplied out
/// once, so that a pose costs one elementary transform per joint (and six per
/// beam) plus one frame product per run. Gives the same frames as
/// [`Chain::frames_with_beams`] (tested), much faster.
#[derive(Debug, Clone)]
pub struct Prepared {
    start: Frame,
    pre: Vec<ElementFrame>,
    segments: Vec<Segment>,
    beams: Vec<BeamSlot>,
    n_elements: usize,
}

impl Chain {
    /// Prepares the chain at parameters `p` for many poses; beams are applied
    /// if `with_beams`.
    pub fn prepare(&self, p: &[f64], with_beams: bool) -> Prepared {
        let mut f = self.base_pre;
        let mut pre = Vec::new();
        let mut segments: Vec<Segment> = Vec::new();
        let mut local = Frame::identity();
        let mut next_beam = 0;
        let push = |segments: &mut Vec<Segment>, local: &mut Frame, start| {
            if let Some(last) = segments.last_mut() {
                last.run = *local;
            }
            segments.push(Segment {
                start,
                run: Frame::identity(),
                run_elements: Vec::new(),
            });
            *local = Frame::identity();
        };
        for (i, e) in self.elements.iter().enumerate() {
            if i == self.base_elements {
                if segments.is_empty() {
                    f = f.compose(&self.base_post);
                } else {
                    local = local.compose(&self.base_post);
                }
            }
            let axis_of = |fr: &Frame| match e.kind {
                Elementary::Rot(a) | Elementary::Trans(a) => fr.axis(a),
            };
            match e.joint {
                Some(j) => push(
                    &mut segments,
                    &mut local,
                    SegmentStart::Joint {
                        var: i,
                        kind: e.kind,
                        constant: p[e.param],
                        joint: j,
                    },
                ),
                None => {
                    if let Some(last) = segments.last_mut() {
                        last.run_elements.push(RunElement {
                            index: i,
                            axis: axis_of(&local),
                            origin: local.origin,
                        });
                        local.apply(e.kind, p[e.param]);
                    } else {
                        pre.push(ElementFrame {
                            axis: axis_of(&f),
                            origin: f.origin,
                        });
                        f.apply(e.kind, p[e.param]);
                    }
                }
            }
            if with_beams && next_beam < self.beams.len() && self.beams[next_beam].element == i {
                push(&mut segments, &mut local, SegmentStart::Beam(next_beam));
                next_beam += 1;
            }
        }
        if self.elements.len() == self.base_elements {
            f = f.compose(&self.base_post);
        }
        if let Some(last) = segments.last_mut() {
            last.run = local;
        }
        Prepared {
            start: f,
            pre,
            segments,
            beams: if with_beams {
                self.beams.clone()
            } else {
                Vec::new()
            },
            n_elements: self.elements.len(),
        }
    }
}

impl Prepared {
    /// The flange frame at joints `q` with beam sub-element values `beams`
    /// (ignored when prepared without beams).
    #[inline]
    pub fn flange(&self, q: &[f64], beams: &[[f64; 6]]) -> Frame {
        let mut w = self.start;
        for s in &self.segments {
            match s.start {
                SegmentStart::Joint {
                    kind,
                    constant,
                    joint,
                    ..
                } => w.apply(kind, constant + q[joint]),
                SegmentStart::Beam(b) => apply_beam(&mut w, &self.beams[b], &beams[b], None),
            }
            w = w.compose(&s.run);
        }
        w
    }

    /// Frames before every element (and beam sub-element) and the flange at
    /// joints `q` (the `joint_frames` of `out` are not filled).
    pub fn frames_into(&self, q: &[f64], beams: &[[f64; 6]], out: &mut PoseFrames) {
        if out.elements.len() != self.n_elements {
            out.elements.clear();
            out.elements
                .resize(self.n_elements, ElementFrame::default());
        }
        if out.beam_elements.len() != self.beams.len() {
            out.beam_elements.clear();
            out.beam_elements
                .resize(self.beams.len(), [ElementFrame::default(); 6]);
        }
        out.joint_frames.clear();
        out.elements[..self.pre.len()].copy_from_slice(&self.pre);
        let mut w = self.start;
        for s in &self.segments {
            match s.start {
                SegmentStart::Joint {
                    var,
                    kind,
                    constant,
                    joint,
                } => {
                    out.elements[var] = ElementFrame {
                        axis: match kind {
                            Elementary::Rot(a) | Elementary::Trans(a) => w.axis(a),
                        },
                        origin: w.origin,
                    };
                    w.apply(kind, constant + q[joint]);
                }
                SegmentStart::Beam(b) => apply_beam(
                    &mut w,
                    &self.beams[b],
                    &beams[b],
                    Some(&mut out.beam_elements[b]),
                ),
            }
            for r in &s.run_elements {
                out.elements[r.index] = ElementFrame {
                    axis: w.rot * r.axis,
                    origin: w.origin + w.rot * r.origin.coords,
                };
            }
            w = w.compose(&s.run);
        }
        out.flange = w;
    }
}

#[cfg(test)]
mod tests {
    use crate::model::KinematicModel;
    use crate::model::robot_toml::parse_toml;
    use crate::model::transform::Frame;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn prepared_chain_matches_the_element_by_element_chain() {
        use crate::test_support::{MIXED, RRP, SCARA, SIX_R};
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for text in [SIX_R, MIXED, SCARA, RRP] {
            let mut m = KinematicModel::from_polygon(parse_toml(text, "t.toml").unwrap());
            m.chain.base_pre = Frame::from_xyz_rpy([1.0, 2.0, 0.5], [0.3, -0.2, 0.9]);
            let mut p = m.params.nominal();
            for v in p.iter_mut() {
                *v += rng.random_range(-1e-2..1e-2);
            }
            let prep = m.chain.prepare(&p, false);
            let mut a = super::PoseFrames::default();
            let mut b = super::PoseFrames::default();
            for _ in 0..10 {
                let q: Vec<f64> = (0..m.chain.dof())
                    .map(|_| rng.random_range(-3.0..3.0))
                    .collect();
                m.chain.frames_into(&p, &q, &mut a);
                prep.frames_into(&q, &[], &mut b);
                assert!((a.flange.rot - b.flange.rot).norm() < 1e-12);
                assert!((a.flange.origin - b.flange.origin).norm() < 1e-12);
                assert!((prep.flange(&q, &[]).origin - a.flange.origin).norm() < 1e-12);
                for (x, y) in a.elements.iter().zip(&b.elements) {
                    assert!((x.axis - y.axis).norm() < 1e-12);
                    assert!((x.origin - y.origin).norm() < 1e-12);
                }
            }
        }
    }
}
