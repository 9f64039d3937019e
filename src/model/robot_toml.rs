//! Robot descriptions in TOML: reading a polygon model, writing one back
//! (used for `calibrated.toml`), and loading either TOML or URDF by extension.
//!
//! Units: metres and radians. Everything is given at the zero position of all
//! joints, in the robot's base frame:
//!
//! ```toml
//! name = "my_robot"
//! parallel_threshold_deg = 10.0        # optional: form (b) below this angle
//! [base]                               # optional: robot base in the measuring frame
//! xyz = [0.0, 0.0, 0.0]
//! rpy = [0.0, 0.0, 0.0]                # URDF convention, Rz(y) Ry(p) Rx(r)
//! [[joints]]
//! name = "j1"
//! type = "revolute"                    # or "prismatic"
//! point = [0.0, 0.0, 0.0]              # a point on the axis (m)
//! direction = [0.0, 0.0, 1.0]          # axis direction, any length > 0
//! limits = [-3.0, 3.0]                 # optional (rad or m)
//! effort = 300.0                       # optional, for URDF output (N·m or N)
//! velocity = 2.0                       # optional, for URDF output (rad/s or m/s)
//! [[tool]]
//! name = "tcp"
//! point = [1.0, 0.0, 0.5]              # measured point (m)
//! ```
//!
//! Mass, gear and shape data are optional keys of the joints (`body = { mass,
//! cog, inertia, beam, radius }`, `ratio`, `stiffness`, `lead`, …), see docs/reference/file-formats.md.

use crate::error::{Error, Result};
use crate::model::polygon::{
    BeamCompliance, Body, Coupling, DEFAULT_BEAM_MIN_LENGTH, DEFAULT_PARALLEL_THRESHOLD_DEG,
    JointGear, JointKind, PolyJoint, PolyTool, Polygon, STANDARD_GRAVITY,
};
use crate::model::transform::Frame;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The robot base frame in the measuring frame.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseFrameToml {
    /// Translation (m).
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad), `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy: [f64; 3],
}

/// One joint of a robot TOML.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointToml {
    /// Joint name.
    pub name: String,
    /// `revolute` or `prismatic`.
    #[serde(rename = "type")]
    pub kind: JointKind,
    /// A point on the axis at the zero position (m).
    pub point: [f64; 3],
    /// Axis direction at the zero position.
    pub direction: [f64; 3],
    /// Joint limits (rad or m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<[f64; 2]>,
    /// The drive's largest effort (N·m or N), for URDF output; with
    /// `velocity`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort: Option<f64>,
    /// The drive's largest speed (rad/s or m/s), for URDF output; with
    /// `effort`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<f64>,
    /// Name of the link this joint moves (for URDF output).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
    /// Transmission coefficient, joint units per encoder unit (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio: Option<f64>,
    /// Screw lead of a prismatic joint (m per revolution).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead: Option<f64>,
    /// Nominal joint stiffness (N·m/rad or N/m), > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// Nominal joint compliance (rad/(N·m) or m/N), instead of `stiffness`
    /// (written for identified values that are not positive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compliance: Option<f64>,
    /// Nominal eccentricity `[cos, sin]` coefficients (rad or m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eccentricity: Option<[f64; 2]>,
    /// Nominal backlash (rad or m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backlash: Option<f64>,
    /// Nominal approach-direction (lost-motion) offset `h` (rad or m):
    /// `q += h · d`, `d` the sign of the joint's last move.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach: Option<f64>,
    /// Mass data of the link this joint moves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<BodyToml>,
}

/// Mass data of a link or the payload.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyToml {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of gravity at the zero position (m, robot frame).
    pub cog: [f64; 3],
    /// Inertia about the cog `[ixx, iyy, izz, ixy, ixz, iyz]` (kg·m²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<[f64; 6]>,
    /// Whether the link's long translations are beams (default true; links only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beam: Option<bool>,
    /// Radius of the link's capsule (from its joint axis point to the next
    /// one's) that blocks lines of sight (m); links only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
}

/// A coupling entry of the gear matrix.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingToml {
    /// Driven joint (name).
    pub joint: String,
    /// Driving motor (named by its joint).
    pub motor: String,
    /// Coefficient (joint units per encoder unit).
    pub value: f64,
}

/// A beam's compliance.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamToml {
    /// Beam name, e.g. `j2.a`.
    pub name: String,
    /// Bending compliance (1/(N·m²)).
    pub k_xy: f64,
    /// Torsion compliance (1/(N·m²)).
    pub k_z: f64,
}

/// A measured point of a robot TOML.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolToml {
    /// Point name.
    pub name: String,
    /// Position at the zero position (m).
    pub point: [f64; 3],
}

/// A robot TOML file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotToml {
    /// Robot name.
    pub name: String,
    /// Threshold between forms (a) and (b), degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parallel_threshold_deg: Option<f64>,
    /// Name of the root link (for URDF output).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub root_link: Option<String>,
    /// Base frame in the measuring frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<BaseFrameToml>,
    /// Gravity in the robot frame (m/s²), default `[0, 0, -9.80665]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<[f64; 3]>,
    /// Translations at least this long (m) are beams (default 0.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beam_min_length: Option<f64>,
    /// Payload: mass and centre of gravity at the zero position.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<BodyToml>,
    /// Joints from base to tip.
    pub joints: Vec<JointToml>,
    /// Measured points.
    pub tool: Vec<ToolToml>,
    /// Off-diagonal gear-matrix entries.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coupling: Vec<CouplingToml>,
    /// Beam compliances.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub beams: Vec<BeamToml>,
}

fn body_of(b: &BodyToml) -> Body {
    Body {
        mass: b.mass,
        cog: Point3::from(b.cog),
        inertia: b.inertia.unwrap_or([0.0; 6]),
        beam: b.beam.unwrap_or(true),
        radius: b.radius,
    }
}

/// A geometric value (m, rad, or a unit vector's component) as written:
/// rounded to 1e-12 (a picometre, a picoradian), so that the rounding noise
/// of the transforms it came through (`-2.2e-16` for a zero,
/// `0.35000000000000003`) does not reach the file. The description is read
/// back to 1e-12 of what was computed, far below any measured effect.
/// A value within 1e-10 of a decimal of at most six places is written as
/// that decimal (`-0.000000000005` of a URDF's `rpy="0 0 1.570796327"` is
/// 0, `0.6300000000000001` is 0.63): far below anything measured, and the
/// file says what its author meant.
fn geometric(v: f64) -> f64 {
    for places in 0..=6 {
        let f = 10f64.powi(places);
        let s = (v * f).round() / f;
        if (v - s).abs() <= 1e-10 {
            return if s == 0.0 { 0.0 } else { s };
        }
    }
    let r = (v * 1e12).round() / 1e12;
    if r == 0.0 { 0.0 } else { r }
}

/// [`geometric`] of every component.
fn geometric3(v: [f64; 3]) -> [f64; 3] {
    v.map(geometric)
}

fn body_toml(b: &Body, link: bool, g: fn([f64; 3]) -> [f64; 3]) -> BodyToml {
    BodyToml {
        mass: b.mass,
        cog: g(b.cog.coords.into()),
        inertia: (b.inertia != [0.0; 6]).then_some(b.inertia),
        beam: (link && !b.beam).then_some(false),
        radius: if link { b.radius } else { None },
    }
}

/// A joint of the description as a polygon joint (stiffness or compliance
/// checked by [`RobotToml::check_stiffness`]).
fn poly_joint(j: JointToml) -> PolyJoint {
    PolyJoint {
        name: j.name,
        kind: j.kind,
        point: Point3::from(j.point),
        direction: Vector3::from(j.direction),
        limits: j.limits,
        drive: j.effort.zip(j.velocity).map(|(e, v)| [e, v]),
        gear: JointGear {
            ratio: j.ratio.unwrap_or(1.0),
            lead: j.lead,
            compliance: match (j.stiffness, j.compliance) {
                (Some(k), None) => 1.0 / k,
                (None, Some(c)) => c,
                _ => 0.0,
            },
            eccentricity: j.eccentricity.unwrap_or([0.0; 2]),
            backlash: j.backlash.unwrap_or(0.0),
            approach: j.approach.unwrap_or(0.0),
        },
        body: j.body.as_ref().map(body_of),
    }
}

impl RobotToml {
    /// Either `stiffness` (positive, finite) or `compliance` per joint.
    fn check_stiffness(&self, file: &str) -> Result<()> {
        for j in &self.joints {
            match (j.stiffness, j.compliance) {
                (Some(_), Some(_)) => {
                    return Err(Error::description(
                        file,
                        format!(
                            "joint '{}': give either 'stiffness' or 'compliance', not both",
                            j.name
                        ),
                    ));
                }
                (Some(k), None) if !(k.is_finite() && k > 0.0) => {
                    return Err(Error::description(
                        file,
                        format!(
                            "joint '{}': key 'stiffness' must be positive and finite, got {k}",
                            j.name
                        ),
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// `effort` and `velocity` per joint: both or neither, positive and
    /// finite.
    fn check_drive(&self, file: &str) -> Result<()> {
        for j in &self.joints {
            let bad = |key: &str, v: f64| {
                Error::description(
                    file,
                    format!(
                        "joint '{}': key '{key}' must be positive and finite, got {v}",
                        j.name
                    ),
                )
            };
            match (j.effort, j.velocity) {
                (Some(e), Some(_)) if !(e.is_finite() && e > 0.0) => return Err(bad("effort", e)),
                (Some(_), Some(v)) if !(v.is_finite() && v > 0.0) => {
                    return Err(bad("velocity", v));
                }
                (Some(_), None) | (None, Some(_)) => {
                    return Err(Error::description(
                        file,
                        format!(
                            "joint '{}': give 'effort' and 'velocity' together (the URDF's <limit> needs both)",
                            j.name
                        ),
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Converts to a validated polygon model; `file` names the source in errors.
    pub fn into_polygon(self, file: &str) -> Result<Polygon> {
        let base = match &self.base {
            Some(b) => {
                if !b.xyz.iter().chain(&b.rpy).all(|v| v.is_finite()) {
                    return Err(Error::description(
                        file,
                        "key 'base': values must be finite",
                    ));
                }
                Frame::from_xyz_rpy(b.xyz, b.rpy)
            }
            None => Frame::identity(),
        };
        let mut links = Vec::new();
        if let Some(r) = &self.root_link {
            links.push(r.clone());
            for j in &self.joints {
                links.push(j.link.clone().unwrap_or_else(|| format!("{}_link", j.name)));
            }
        }
        self.check_stiffness(file)?;
        self.check_drive(file)?;
        let index = |name: &str, key: &str| {
            self.joints
                .iter()
                .position(|j| j.name == name)
                .ok_or_else(|| {
                    Error::description(file, format!("key '{key}': unknown joint '{name}'"))
                })
        };
        let mut couplings = Vec::new();
        for c in &self.coupling {
            couplings.push(Coupling {
                joint: index(&c.joint, "coupling.joint")?,
                motor: index(&c.motor, "coupling.motor")?,
                value: c.value,
            });
        }
        let mut p = Polygon {
            name: self.name,
            joints: self.joints.into_iter().map(poly_joint).collect(),
            tools: self
                .tool
                .into_iter()
                .map(|t| PolyTool {
                    name: t.name,
                    point: Point3::from(t.point),
                })
                .collect(),
            base,
            parallel_threshold: self
                .parallel_threshold_deg
                .unwrap_or(DEFAULT_PARALLEL_THRESHOLD_DEG)
                .to_radians(),
            links,
            gravity: self.gravity.map(Vector3::from).unwrap_or(Vector3::new(
                0.0,
                0.0,
                -STANDARD_GRAVITY,
            )),
            payload: self.payload.as_ref().map(body_of),
            couplings,
            beam_min_length: self.beam_min_length.unwrap_or(DEFAULT_BEAM_MIN_LENGTH),
            beams: self
                .beams
                .iter()
                .map(|b| BeamCompliance {
                    name: b.name.clone(),
                    k_xy: b.k_xy,
                    k_z: b.k_z,
                })
                .collect(),
        };
        if let Some(b) = &self.payload
            && b.beam.is_some()
        {
            return Err(Error::description(
                file,
                "key 'payload.beam': a payload is not a beam",
            ));
        }
        p.validate(file)?;
        Ok(p)
    }

    /// The TOML form of a polygon model.
    pub fn from_polygon(p: &Polygon) -> RobotToml {
        RobotToml::from_polygon_with(p, geometric3)
    }

    /// The TOML form with every bit of the geometry (content hashes).
    pub fn from_polygon_exact(p: &Polygon) -> RobotToml {
        RobotToml::from_polygon_with(p, |v| v)
    }

    /// The TOML form, the geometry written through `g`.
    fn from_polygon_with(p: &Polygon, g: fn([f64; 3]) -> [f64; 3]) -> RobotToml {
        let link = |i: usize| p.links.get(i + 1).cloned();
        RobotToml {
            name: p.name.clone(),
            parallel_threshold_deg: Some(p.parallel_threshold.to_degrees()),
            root_link: p.links.first().cloned(),
            base: Some(BaseFrameToml {
                xyz: g(p.base.origin.coords.into()),
                rpy: g(p.base.rpy()),
            }),
            joints: p
                .joints
                .iter()
                .enumerate()
                .map(|(i, j)| JointToml {
                    name: j.name.clone(),
                    kind: j.kind,
                    point: g(j.point.coords.into()),
                    direction: g(j.direction.into()),
                    limits: j.limits,
                    effort: j.drive.map(|d| d[0]),
                    velocity: j.drive.map(|d| d[1]),
                    link: link(i),
                    ratio: (j.gear.ratio != 1.0).then_some(j.gear.ratio),
                    lead: j.gear.lead,
                    stiffness: (j.gear.compliance > 0.0).then(|| 1.0 / j.gear.compliance),
                    compliance: (j.gear.compliance < 0.0).then_some(j.gear.compliance),
                    eccentricity: (j.gear.eccentricity != [0.0; 2]).then_some(j.gear.eccentricity),
                    backlash: (j.gear.backlash != 0.0).then_some(j.gear.backlash),
                    approach: (j.gear.approach != 0.0).then_some(j.gear.approach),
                    body: j.body.as_ref().map(|b| body_toml(b, true, g)),
                })
                .collect(),
            tool: p
                .tools
                .iter()
                .map(|t| ToolToml {
                    name: t.name.clone(),
                    point: g(t.point.coords.into()),
                })
                .collect(),
            gravity: Some(p.gravity.into()),
            beam_min_length: Some(p.beam_min_length),
            payload: p.payload.as_ref().map(|b| body_toml(b, false, g)),
            coupling: p
                .couplings
                .iter()
                .map(|c| CouplingToml {
                    joint: p.joints[c.joint].name.clone(),
                    motor: p.joints[c.motor].name.clone(),
                    value: c.value,
                })
                .collect(),
            beams: p
                .beams
                .iter()
                .map(|b| BeamToml {
                    name: b.name.clone(),
                    k_xy: b.k_xy,
                    k_z: b.k_z,
                })
                .collect(),
        }
    }
}

/// A TOML parse error as a one-line description error: `file: line N: message`.
pub fn toml_error(text: &str, file: &str, e: &toml::de::Error) -> Error {
    let loc = e
        .span()
        .map(|s| {
            let line = text[..s.start.min(text.len())].matches('\n').count() + 1;
            format!("line {line}: ")
        })
        .unwrap_or_default();
    Error::description(file, format!("{loc}{}", e.message()))
}

/// Parses a robot TOML from a string; `file` names it in errors.
pub fn parse_toml(text: &str, file: &str) -> Result<Polygon> {
    let t: RobotToml = toml::from_str(text).map_err(|e| toml_error(text, file, &e))?;
    t.into_polygon(file)
}

/// Writes a polygon model as robot TOML text.
pub fn to_toml_string(p: &Polygon, header: &str) -> String {
    with_header(&RobotToml::from_polygon(p), header)
}

/// The description's TOML with every bit of its geometry, for content
/// hashes (a hash must change with any change of the robot, and stays the
/// one the committed results carry).
pub fn to_toml_string_exact(p: &Polygon) -> String {
    with_header(&RobotToml::from_polygon_exact(p), "")
}

fn with_header(t: &RobotToml, header: &str) -> String {
    let body = toml::to_string(t).unwrap_or_default();
    let mut s = String::new();
    for l in header.lines() {
        s.push_str("# ");
        s.push_str(l);
        s.push('\n');
    }
    s.push_str(&body);
    s
}

/// Loads a robot description: `.toml` (polygon model) or `.urdf` (with optional
/// `root` and `tip` links).
pub fn load_robot(path: &Path, root: Option<&str>, tip: Option<&str>) -> Result<Polygon> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(&file, e))?;
    match path.extension().and_then(|e| e.to_str()) {
        Some("toml") => {
            if root.is_some() || tip.is_some() {
                return Err(Error::description(
                    &file,
                    "--root and --tip apply to URDF descriptions only",
                ));
            }
            parse_toml(&text, &file)
        }
        Some("urdf") | Some("xml") => crate::model::urdf::parse_urdf(&text, &file, root, tip),
        _ => Err(Error::description(
            &file,
            "unknown description format: use a .toml or .urdf file",
        )),
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn geometry_is_written_without_rounding_noise() {
        assert_eq!(geometric(-2.220446049250313e-16), 0.0);
        assert!(geometric(-1e-14).is_sign_positive());
        assert_eq!(geometric(0.35000000000000003), 0.35);
        // Within 1e-10 of a decimal of at most six places: that decimal
        // (a URDF's rpy noise, issue "Hardening", float noise).
        assert_eq!(geometric(4.8965888601467475e-12), 0.0);
        assert_eq!(geometric(-0.000000000005), 0.0);
        assert_eq!(geometric(0.6300000000000001), 0.63);
        assert_eq!(geometric(0.99999999998), 1.0);
        // A computed value keeps its picometres.
        assert_eq!(geometric(0.270013123456789), 0.270013123457);
        assert_eq!(geometric(2.055), 2.055);
        let k =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/six_axis.toml");
        let p = load_robot(&k, None, None).unwrap();
        let text = to_toml_string(&p, "t");
        let again = parse_toml(&text, "again").unwrap();
        for (a, b) in p.joints.iter().zip(&again.joints) {
            assert!(
                (a.point - b.point).norm() < 1e-12 && (a.direction - b.direction).norm() < 1e-12
            );
        }
    }

    use super::*;

    use crate::test_support::RR as SMALL;

    #[test]
    fn parses_a_small_robot() {
        let p = parse_toml(SMALL, "rr.toml").unwrap();
        assert_eq!(p.joints.len(), 2);
        assert_eq!(p.tools.len(), 1);
    }

    #[test]
    fn unknown_key_names_key_and_line() {
        let bad = SMALL.replace(
            "direction = [0, 1, 0]",
            "direction = [0, 1, 0]\nstiffnes = 3",
        );
        let e = parse_toml(&bad, "rr.toml").unwrap_err().to_string();
        assert!(e.starts_with("rr.toml: line 13"), "{e}");
        assert!(e.contains("stiffnes"), "{e}");
    }

    #[test]
    fn zero_axis_is_an_error() {
        let bad = SMALL.replace("direction = [0, 1, 0]", "direction = [0, 0, 0]");
        let e = parse_toml(&bad, "rr.toml").unwrap_err().to_string();
        assert!(
            e.contains("joint 'b': axis direction has zero length"),
            "{e}"
        );
    }

    #[test]
    fn coincident_axes_are_an_error() {
        let bad = SMALL.replace("direction = [0, 1, 0]", "direction = [0, 0, 1]");
        let bad = bad.replace("point = [0, 0, 0.5]", "point = [0, 0, 0.7]");
        let e = parse_toml(&bad, "rr.toml").unwrap_err().to_string();
        assert!(e.contains("coincide"), "{e}");
    }
}
