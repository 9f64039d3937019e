//! The polygon model: a robot described by its joint axes at the zero position
//! (DESIGN §2.1), as read from a robot TOML or a URDF. Everything is expressed
//! in the robot's own base frame, in SI units.

use crate::error::{Error, Result};
use crate::model::transform::Frame;
use nalgebra::{Point3, Vector3};

/// Joint type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation about the axis (rad).
    Revolute,
    /// Translation along the axis (m).
    Prismatic,
}

/// One joint of the polygon model.
#[derive(Debug, Clone, PartialEq)]
pub struct PolyJoint {
    /// Joint name (the column name in measurement files).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// A point on the joint axis at the zero position (m, robot frame).
    pub point: Point3<f64>,
    /// Unit direction of the axis at the zero position (robot frame); the
    /// positive joint direction follows the right-hand rule about it.
    pub direction: Vector3<f64>,
    /// Lower and upper joint limits (rad or m), if known.
    pub limits: Option<[f64; 2]>,
}

/// A measured point (reflector, marker, TCP) on the last link.
#[derive(Debug, Clone, PartialEq)]
pub struct PolyTool {
    /// Name of the point.
    pub name: String,
    /// Position at the zero position (m, robot frame).
    pub point: Point3<f64>,
}

/// A robot's polygon model.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    /// Robot name.
    pub name: String,
    /// Joints from the base to the tip.
    pub joints: Vec<PolyJoint>,
    /// Measured points on the last link; at least one.
    pub tools: Vec<PolyTool>,
    /// Robot base frame in the measuring frame (identity if unknown; the
    /// identification registers it from the data).
    pub base: Frame,
    /// Consecutive rotary axes closer to parallel than this angle (rad) use the
    /// Hayati form (b) instead of DH form (a).
    pub parallel_threshold: f64,
    /// Names of the links along the chain (root, then the child link of every
    /// joint), for URDF output; empty if the description has none.
    pub links: Vec<String>,
}

/// Default threshold between forms (a) and (b): 10°.
pub const DEFAULT_PARALLEL_THRESHOLD_DEG: f64 = 10.0;

/// Axes closer than this (m) count as intersecting or coincident.
pub const LINE_TOLERANCE: f64 = 1e-9;

impl Polygon {
    /// Checks modelability (DESIGN §2.1): non-zero directions (normalised here),
    /// no coincident consecutive rotary axes, no parallel consecutive prismatic
    /// axes, at least one joint and one measured point, finite numbers.
    /// `file` names the description in errors.
    pub fn validate(&mut self, file: &str) -> Result<()> {
        let err = |m: String| Error::description(file, m);
        if self.joints.is_empty() {
            return Err(err("the robot has no movable joint".into()));
        }
        if self.tools.is_empty() {
            return Err(err("the robot has no measured point (key 'tool')".into()));
        }
        if !(self.parallel_threshold.is_finite()
            && self.parallel_threshold > 0.0
            && self.parallel_threshold < std::f64::consts::FRAC_PI_4)
        {
            return Err(err(format!(
                "parallel_threshold_deg must be in (0, 45), got {}",
                self.parallel_threshold.to_degrees()
            )));
        }
        for j in &mut self.joints {
            let n = j.direction.norm();
            if !(j.point.coords.iter().all(|v| v.is_finite()) && n.is_finite()) {
                return Err(err(format!(
                    "joint '{}': point and direction must be finite",
                    j.name
                )));
            }
            if n < 1e-9 {
                return Err(err(format!(
                    "joint '{}': axis direction has zero length",
                    j.name
                )));
            }
            j.direction /= n;
            if let Some([lo, hi]) = j.limits
                && !(lo.is_finite() && hi.is_finite() && lo < hi)
            {
                return Err(err(format!(
                    "joint '{}': limits must be finite with lower < upper, got [{lo}, {hi}]",
                    j.name
                )));
            }
        }
        for t in &self.tools {
            if !t.point.coords.iter().all(|v| v.is_finite()) {
                return Err(err(format!("tool '{}': point must be finite", t.name)));
            }
        }
        let mut names = std::collections::HashSet::new();
        for j in &self.joints {
            if !names.insert(j.name.as_str()) {
                return Err(err(format!("joint name '{}' appears twice", j.name)));
            }
        }
        for w in self.joints.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            let cos = a.direction.dot(&b.direction).abs();
            let parallel = 1.0 - cos < 1e-12;
            match (a.kind, b.kind) {
                (JointKind::Prismatic, JointKind::Prismatic) if parallel => {
                    return Err(err(format!(
                        "joints '{}' and '{}': consecutive prismatic axes are parallel (degenerate)",
                        a.name, b.name
                    )));
                }
                (JointKind::Revolute, JointKind::Revolute) if parallel => {
                    let off = b.point - a.point;
                    let perp = off - a.direction * off.dot(&a.direction);
                    if perp.norm() < LINE_TOLERANCE {
                        return Err(err(format!(
                            "joints '{}' and '{}': consecutive rotary axes coincide (degenerate)",
                            a.name, b.name
                        )));
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
}
