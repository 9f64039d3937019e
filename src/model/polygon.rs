//! The polygon model: a robot described by its joint axes at the zero position
//! (docs/DESIGN.md §2.1), as read from a robot TOML or a URDF. Everything is expressed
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
    /// The drive's largest effort (N·m or N) and speed (rad/s or m/s), if
    /// known: a URDF's `<limit effort velocity>`, a TOML's `effort`,
    /// `velocity`; only written back to a URDF (the model does not use them).
    pub drive: Option<[f64; 2]>,
    /// Gear data of the joint.
    pub gear: JointGear,
    /// The link this joint moves (its mass data), if known.
    pub body: Option<Body>,
}

/// Gear data of one joint (docs/DESIGN.md §2.2): `q' = Σ_j c_ij h_j`,
/// `q = q' + e_c cos(arg) + e_s sin(arg) + k F + b sign(F)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointGear {
    /// Transmission coefficient `c_ii`: joint units per motor-encoder unit (1 when
    /// the data are joint values).
    pub ratio: f64,
    /// Screw lead of a prismatic joint (m per revolution), the period of its
    /// eccentricity; `None` for revolute joints or if unknown.
    pub lead: Option<f64>,
    /// Nominal compliance `k` (rad/(N·m) or m/N), the inverse of the
    /// stiffness; 0 = rigid.
    pub compliance: f64,
    /// Nominal eccentricity coefficients `[e_c, e_s]` (rad or m).
    pub eccentricity: [f64; 2],
    /// Nominal backlash (rad or m).
    pub backlash: f64,
    /// Nominal approach-direction offset `h` (rad or m; `q += h · d`, `d`
    /// the sign of the joint's last move).
    pub approach: f64,
}

impl Default for JointGear {
    fn default() -> Self {
        JointGear {
            ratio: 1.0,
            lead: None,
            compliance: 0.0,
            eccentricity: [0.0; 2],
            backlash: 0.0,
            approach: 0.0,
        }
    }
}

/// Mass data of a rigid body (a link or the payload).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of gravity at the zero position (m, robot frame).
    pub cog: Point3<f64>,
    /// Inertia about the centre of gravity `[ixx, iyy, izz, ixy, ixz, iyz]`
    /// (kg·m², robot frame at the zero position); not used by the static model.
    pub inertia: [f64; 6],
    /// Whether the link may be modelled as beams (its clearly non-zero translations).
    pub beam: bool,
    /// Radius of the link's capsule for lines of sight (m), if given.
    pub radius: Option<f64>,
}

/// A coupling entry `c_ij` of the gear matrix: joint `joint` moved by motor `motor`.
#[derive(Debug, Clone, PartialEq)]
pub struct Coupling {
    /// Index of the driven joint.
    pub joint: usize,
    /// Index of the driving motor (numbered as the joints).
    pub motor: usize,
    /// Nominal coefficient (joint units per encoder unit).
    pub value: f64,
}

/// Identified (or given) compliance of one beam, by its parameter stem (e.g. `j2.a`).
#[derive(Debug, Clone, PartialEq)]
pub struct BeamCompliance {
    /// Beam name: the joint and translation parameter it follows, e.g. `j2.a`.
    pub name: String,
    /// Bending compliance `k_xy` (1/(N·m²)).
    pub k_xy: f64,
    /// Torsion compliance `k_z` (1/(N·m²)).
    pub k_z: f64,
}

/// A measured point (reflector, marker, TCP) on the last link.
#[derive(Debug, Clone, PartialEq)]
pub struct PolyTool {
    /// Name of the point.
    pub name: String,
    /// Position at the zero position (m, robot frame).
    pub point: Point3<f64>,
}

/// The measured points of a description for data whose points are the
/// file's numbers `numbers` (1-based: the `x{k}, y{k}, z{k}` columns, after
/// any `--points` selection). One naming rule (docs/guide/calibrate.md, "Measured points"):
/// points the description names (`named`: a TOML's `[[tool]]`) keep their
/// names where their count is the data's; otherwise — a URDF, whose tip
/// names no point, or one described point standing for several — each
/// point is `point{k}` after its column, so `point3` is the file's third
/// point whether it is measured alone or with others. One described point
/// stands for all of the data's (each placed there at the start of the
/// registration); `None` when several are described and the counts differ.
pub fn measured_points(
    tools: &[PolyTool],
    numbers: &[usize],
    named: bool,
) -> Option<Vec<PolyTool>> {
    let name = |k: usize| format!("point{k}");
    if tools.len() == numbers.len() {
        if named {
            return Some(tools.to_vec());
        }
        return Some(
            tools
                .iter()
                .zip(numbers)
                .map(|(t, &k)| PolyTool {
                    name: name(k),
                    point: t.point,
                })
                .collect(),
        );
    }
    let [t] = tools else {
        return None;
    };
    Some(
        numbers
            .iter()
            .map(|&k| PolyTool {
                name: name(k),
                point: t.point,
            })
            .collect(),
    )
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
    /// Gravity in the robot frame (m/s²).
    pub gravity: Vector3<f64>,
    /// Payload (mass and centre of gravity at the zero position), if any.
    pub payload: Option<Body>,
    /// Off-diagonal entries of the gear matrix.
    pub couplings: Vec<Coupling>,
    /// Translations at least this long (m) in links marked as beams are beams.
    pub beam_min_length: f64,
    /// Nominal compliance of beams (default 0: rigid links).
    pub beams: Vec<BeamCompliance>,
}

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Default minimum beam length: 0.1 m.
pub const DEFAULT_BEAM_MIN_LENGTH: f64 = 0.1;

impl Default for Polygon {
    fn default() -> Self {
        Polygon {
            name: String::new(),
            joints: Vec::new(),
            tools: Vec::new(),
            base: Frame::identity(),
            parallel_threshold: DEFAULT_PARALLEL_THRESHOLD_DEG.to_radians(),
            links: Vec::new(),
            gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
            payload: None,
            couplings: Vec::new(),
            beam_min_length: DEFAULT_BEAM_MIN_LENGTH,
            beams: Vec::new(),
        }
    }
}

/// Default threshold between forms (a) and (b): 10°.
pub const DEFAULT_PARALLEL_THRESHOLD_DEG: f64 = 10.0;

/// Axes closer than this (m) count as intersecting or coincident.
pub const LINE_TOLERANCE: f64 = 1e-9;

/// Why joint `i`'s name would be misread as another column of a
/// measurement CSV (`x`, `y1`, `split`, or `q{k}` of another joint), if it
/// would.
fn column_clash(name: &str, i: usize) -> Option<String> {
    let numbered = |p: &str| {
        name.strip_prefix(p)
            .is_some_and(|r| r.chars().all(|c| c.is_ascii_digit()))
    };
    if ["x", "y", "z"].iter().any(|a| numbered(a)) || name == "split" {
        return Some("the name is that of a point column of the measurement CSV (x, y, z, x1, …, split): rename the joint".into());
    }
    if numbered("q") && name.len() > 1 && name != format!("q{}", i + 1) {
        return Some(format!(
            "the name is the CSV alias of another joint (joint {} is q{})",
            i + 1,
            i + 1
        ));
    }
    None
}

impl Polygon {
    /// Checks modelability (docs/DESIGN.md §2.1): non-zero directions (normalised here),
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
        for (i, j) in self.joints.iter().enumerate() {
            if let Some(m) = column_clash(&j.name, i) {
                return Err(err(format!("joint '{}': {m}", j.name)));
            }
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
        for (k, t) in self.tools.iter().enumerate() {
            if !t.point.coords.iter().all(|v| v.is_finite()) {
                return Err(err(format!("tool '{}': point must be finite", t.name)));
            }
            // Tool names name the point's parameters (`tool.<name>.x`).
            if self.tools[..k].iter().any(|o| o.name == t.name) {
                return Err(err(format!(
                    "tool '{}': two measured points have this name",
                    t.name
                )));
            }
        }
        self.check_gears(file)?;
        if let Some(b) = &self.payload {
            check_body(b, "key 'payload'", file)?;
        }
        if !self.gravity.iter().all(|v| v.is_finite()) {
            return Err(err("key 'gravity': must be finite".into()));
        }
        if !(self.beam_min_length.is_finite() && self.beam_min_length > 0.0) {
            return Err(err("key 'beam_min_length': must be positive".into()));
        }
        self.check_gear_matrix(file)?;
        let mut names = std::collections::HashSet::new();
        for j in &self.joints {
            if !names.insert(j.name.as_str()) {
                return Err(err(format!("joint name '{}' appears twice", j.name)));
            }
        }
        self.check_consecutive_axes(file)
    }

    /// Every joint's gear data and body.
    fn check_gears(&self, file: &str) -> Result<()> {
        let err = |m: String| Error::description(file, m);
        for j in &self.joints {
            let g = &j.gear;
            let key = |k: &str| format!("joint '{}': key '{k}'", j.name);
            if !(g.ratio.is_finite() && g.ratio != 0.0) {
                return Err(err(format!(
                    "{}: transmission ratio must be finite and non-zero, got {}",
                    key("ratio"),
                    g.ratio
                )));
            }
            if !g.compliance.is_finite() {
                return Err(err(format!("{}: must be finite", key("compliance"))));
            }
            if let Some(l) = g.lead
                && !(l.is_finite() && l > 0.0)
            {
                return Err(err(format!(
                    "{}: screw lead must be positive, got {l}",
                    key("lead")
                )));
            }
            if !(g.backlash.is_finite() && g.eccentricity.iter().all(|v| v.is_finite())) {
                return Err(err(format!(
                    "{}: backlash and eccentricity must be finite",
                    key("backlash")
                )));
            }
            if !g.approach.is_finite() {
                return Err(err(format!("{}: must be finite", key("approach"))));
            }
            if let Some(b) = &j.body {
                check_body(b, &key("body"), file)?;
            }
        }
        Ok(())
    }

    /// The gear matrix `C` (ratios and couplings) must be invertible.
    fn check_gear_matrix(&self, file: &str) -> Result<()> {
        let err = |m: String| Error::description(file, m);
        let n = self.joints.len();
        let mut c = nalgebra::DMatrix::<f64>::zeros(n, n);
        for (i, j) in self.joints.iter().enumerate() {
            c[(i, i)] = j.gear.ratio;
        }
        for cp in &self.couplings {
            if cp.joint >= n || cp.motor >= n || cp.joint == cp.motor || !cp.value.is_finite() {
                return Err(err(format!(
                    "key 'coupling': entry (joint {}, motor {}) must name two different joints and a finite value",
                    cp.joint + 1,
                    cp.motor + 1
                )));
            }
            c[(cp.joint, cp.motor)] = cp.value;
        }
        let svd = c.clone().svd(false, false);
        let smax = svd.singular_values.max();
        let smin = svd.singular_values.min();
        if smin.is_nan() || smin <= 1e-12 * smax {
            return Err(err(format!(
                "key 'coupling': the gear matrix C (ratios and couplings) is not invertible (singular values {smin:e} … {smax:e})"
            )));
        }
        Ok(())
    }

    /// Consecutive axes must not be degenerate: parallel prismatic axes,
    /// coinciding rotary axes.
    fn check_consecutive_axes(&self, file: &str) -> Result<()> {
        let err = |m: String| Error::description(file, m);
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

    /// Total mass distal to (moved by) joint `i`, payload included (kg).
    pub fn distal_mass(&self, i: usize) -> f64 {
        self.joints[i..]
            .iter()
            .filter_map(|j| j.body.map(|b| b.mass))
            .sum::<f64>()
            + self.payload.map_or(0.0, |b| b.mass)
    }

    /// Index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
}

fn check_body(b: &Body, key: &str, file: &str) -> Result<()> {
    if !(b.mass.is_finite() && b.mass > 0.0) {
        return Err(Error::description(
            file,
            format!("{key}: mass must be positive and finite, got {}", b.mass),
        ));
    }
    if let Some(r) = b.radius
        && !(r.is_finite() && r >= 0.0)
    {
        return Err(Error::description(
            file,
            format!("{key}: radius must be ≥ 0, got {r}"),
        ));
    }
    if !b.cog.coords.iter().chain(&b.inertia).all(|v| v.is_finite()) {
        return Err(Error::description(
            file,
            format!("{key}: cog and inertia must be finite"),
        ));
    }
    if let Some(m) = inertia_problem(&b.inertia) {
        return Err(Error::description(
            file,
            format!("{key}: inertia {:?} {m}", b.inertia),
        ));
    }
    Ok(())
}

/// Why `[ixx, iyy, izz, ixy, ixz, iyz]` (kg·m²) is not a rigid body's
/// inertia about its centre of gravity: the principal moments must be ≥ 0
/// and satisfy the triangle inequalities `I_a + I_b ≥ I_c` (any mass
/// distribution does; a point mass has all zero), to a relative 1e-9.
fn inertia_problem(i: &[f64; 6]) -> Option<String> {
    let [xx, yy, zz, xy, xz, yz] = *i;
    let m = nalgebra::Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
    let tol = 1e-9 * (xx.abs() + yy.abs() + zz.abs()).max(f64::MIN_POSITIVE);
    let mut e: Vec<f64> = m.symmetric_eigen().eigenvalues.iter().copied().collect();
    e.sort_by(f64::total_cmp);
    if e[0] < -tol {
        return Some(format!(
            "has a negative principal moment ({:.3e} kg·m²): not a body's inertia",
            e[0]
        ));
    }
    if e[0] + e[1] < e[2] - tol {
        return Some(format!(
            "has principal moments {:.3e}, {:.3e}, {:.3e} kg·m² that break the triangle inequality (the two smaller must sum to at least the largest): not a body's inertia",
            e[0], e[1], e[2]
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    /// A joint named like a CSV point column or another joint's alias is
    /// refused by the description, not misread by the data.
    #[test]
    fn joint_names_cannot_be_csv_columns() {
        assert!(super::column_clash("x1", 0).is_some());
        assert!(super::column_clash("split", 2).is_some());
        assert!(super::column_clash("q2", 0).is_some());
        assert!(super::column_clash("q1", 0).is_none());
        assert!(super::column_clash("a1", 0).is_none());
        assert!(super::column_clash("xray", 0).is_none());
    }
}
