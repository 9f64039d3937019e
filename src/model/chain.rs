//! The kinematic chain `X = B · A_1(q_1) · … · A_n(q_n) · W` (DESIGN §2.1) as a
//! sequence of parameterised elementary transforms, with forward kinematics
//! and the analytic Jacobian of every measured point with respect to every
//! parameter.

use crate::model::polygon::JointKind;
use crate::model::transform::{Elementary, Frame};
use nalgebra::{Point3, Vector3};

/// Which of the paper's joint transformations a joint uses (DESIGN §2.1).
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

    /// Forward kinematics: fills `out` with the frame before every element and
    /// the flange frame.
    pub fn frames_into(&self, p: &[f64], q: &[f64], out: &mut PoseFrames) {
        out.elements.clear();
        out.joint_frames.clear();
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

    /// Analytic Jacobian row block (3 × parameters) of tool point `k`.
    ///
    /// `column(param)` maps a parameter index to the output column, or `None`
    /// for parameters that are not differentiated; `put(row, col, value)`
    /// receives the entries, row 0..3 for x, y, z. Exact derivatives of the
    /// elementary transforms (see [`crate::model::transform`]).
    pub fn point_jacobian(
        &self,
        frames: &PoseFrames,
        p: &[f64],
        k: usize,
        column: impl Fn(usize) -> Option<usize>,
        mut put: impl FnMut(usize, usize, f64),
    ) -> Point3<f64> {
        let x = self.tool_position(frames, p, k);
        for (e, ef) in self.elements.iter().zip(&frames.elements) {
            let Some(c) = column(e.param) else { continue };
            let d = match e.kind {
                Elementary::Rot(_) => ef.axis.cross(&(x - ef.origin)),
                Elementary::Trans(_) => ef.axis,
            };
            for r in 0..3 {
                put(r, c, d[r]);
            }
        }
        for (a, &pi) in self.tools[k].params.iter().enumerate() {
            if let Some(c) = column(pi) {
                let d = frames.flange.rot.column(a);
                for r in 0..3 {
                    put(r, c, d[r]);
                }
            }
        }
        x
    }
}
