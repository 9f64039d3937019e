//! `bench init`: a scenario for any robot description (docs/DESIGN.md §4.2).
//! From a URDF or polygon TOML, the robot TOML a scenario needs — a tool
//! point outside every link capsule, link radii from the collision geometry
//! (else the class rule's), masses from the inertials (else the class
//! rule's), joint stiffness and truth tolerances by the class rule — and
//! the cell: the instrument placed around the reachable workspace, the
//! validated simulation defaults, the codes the description supports. Every
//! derived value carries its source, for the files' comments
//! (`report::init_files` renders them).

pub mod class_rule;
pub mod harmonics;
pub mod placement;
pub mod truth_from;

use crate::error::{Error, Result};
use crate::measure::setup::{MeasurementSpec, TrackerSpec};
use crate::model::KinematicModel;
use crate::model::polygon::{Body, JointKind, PolyTool, Polygon};
use crate::model::robot_toml::load_robot;
use crate::model::transform::Frame;
use crate::model::urdf_geometry::urdf_shape;
use crate::plan::candidates::{CandidateRules, candidates_counted, link_capsules};
use crate::plan::preflight::link_names;
use class_rule::{
    MIN_STIFFNESS, STIFFNESS_PER_LOAD, SizeTolerances, default_link_radius, estimated_masses,
    reach, round_sig, size_tolerances,
};
use nalgebra::{Point3, Vector3};
use placement::{Placement, Workspace, place};
use std::path::{Path, PathBuf};

/// The measuring instrument of the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Instrument {
    /// Theodolite stations (0.5″ precision theodolites).
    Theodolites,
    /// A laser tracker (1″, 10 µm in distance).
    Tracker,
    /// Motion capture (isotropic noise per coordinate).
    Mocap,
}

impl Instrument {
    /// `theodolites`, `tracker` or `mocap`.
    pub fn parse(s: &str) -> Result<Instrument> {
        match s {
            "theodolites" => Ok(Instrument::Theodolites),
            "tracker" => Ok(Instrument::Tracker),
            "mocap" => Ok(Instrument::Mocap),
            other => Err(Error::Option(format!(
                "--instrument '{other}': give theodolites, tracker or mocap"
            ))),
        }
    }
}

/// Default noise of each instrument, in its unit: theodolites 0.5″ per
/// reading (precision theodolites, the paper's class), a tracker 0.01 mm in
/// distance with 1″ angles (a laser tracker's data sheet, MPE/2), motion
/// capture 0.1 mm per coordinate (optical systems' stated accuracy in a
/// cell of a few metres).
pub fn default_noise(i: Instrument) -> f64 {
    match i {
        Instrument::Theodolites => 0.5,
        Instrument::Tracker => 0.01,
        Instrument::Mocap => 0.1,
    }
}

/// What `bench init` is asked.
#[derive(Debug, Clone)]
pub struct InitOptions {
    /// The robot description (URDF or polygon TOML).
    pub robot: PathBuf,
    /// URDF root link.
    pub root: Option<String>,
    /// URDF tip link.
    pub tip: Option<String>,
    /// The instrument.
    pub instrument: Instrument,
    /// Its noise (theodolites: ″; tracker: distance mm; mocap: mm), default
    /// [`default_noise`].
    pub noise: Option<f64>,
    /// Tool point offset from the tip (m): in the tip link's frame for a
    /// URDF, in the robot frame at the zero position for a TOML.
    pub tool: Option<[f64; 3]>,
    /// Payload at the tool point (kg).
    pub payload_kg: Option<f64>,
    /// A real calibration (`bench calibrate`'s output) whose truth and cell
    /// the scenario takes ([`truth_from`]).
    pub truth_from: Option<PathBuf>,
}

/// A derived value's source, per joint and for the robot.
#[derive(Debug, Clone, Default)]
pub struct Sources {
    /// Per joint: comment lines.
    pub joints: Vec<Vec<String>>,
    /// For the whole robot (tool, payload, reach).
    pub robot: Vec<String>,
}

/// The scenario `bench init` designs.
#[derive(Debug, Clone)]
pub struct InitDesign {
    /// The description given.
    pub source: String,
    /// The robot as the scenario's TOML describes it.
    pub polygon: Polygon,
    /// Where each derived value came from.
    pub sources: Sources,
    /// Reach (m).
    pub reach: f64,
    /// Truth tolerances (by size, or from a real calibration).
    pub tolerances: SizeTolerances,
    /// Where the tolerances came from.
    pub tolerance_source: String,
    /// Backlash bound (arcmin) from a real calibration's approach terms.
    pub backlash_arcmin: Option<f64>,
    /// The truth's transmission harmonics (°, σ: `truth.harmonics_deg`)
    /// and their source, from what a real calibration's model left.
    pub harmonics: Option<(f64, String)>,
    /// The real calibration the truth came from.
    pub real: Option<truth_from::RealCell>,
    /// Per joint, the true gears' stiffness and its source (`None`: the
    /// description's own, which the controller knows).
    pub joint_stiffness: Vec<Option<(f64, String)>>,
    /// The instrument.
    pub instrument: Instrument,
    /// Its noise, in its unit.
    pub noise: f64,
    /// The measuring system (stations, tracker or mocap; link radius).
    pub measurement: MeasurementSpec,
    /// How it was placed.
    pub placement: String,
    /// Share of the workspace measured.
    pub seen: f64,
    /// Identification and verification poses.
    pub poses: (usize, usize),
    /// Table rows.
    pub codes: Vec<String>,
    /// Notes for the user (stderr and the scenario's header).
    pub notes: Vec<String>,
}

/// Configurations sampled for the workspace.
pub const WORKSPACE_SAMPLE: usize = 2000;

/// Axial stiffness of a prismatic joint (N/m): a ball screw with its
/// bearings, order 1e8 N/m (screw manufacturers' catalogues).
pub const PRISMATIC_STIFFNESS: f64 = 1e8;

/// Smallest default tool offset from the tip (m).
pub const MIN_TOOL_OFFSET: f64 = 0.05;

/// The default tool point's offset across the tip axis, per unit of its
/// offset along it: a point on the last joint's axis would not see that
/// joint turn (its zero offset, ratio and eccentricity unidentifiable).
pub const TOOL_LATERAL: f64 = 0.5;

/// Clearance of the default tool point from every other link's capsule (m).
pub const TOOL_CLEARANCE: f64 = 0.01;

/// The tip axis: the last joint's axis where it is revolute (the flange
/// turns about it), pointing away from the joint before; else the
/// direction from the last joint's point to the tip.
fn tip_axis(p: &Polygon, tip: &Point3<f64>) -> Vector3<f64> {
    let n = p.joints.len();
    let last = &p.joints[n - 1];
    let from = if n >= 2 {
        p.joints[n - 2].point
    } else {
        last.point
    };
    let along = tip - from;
    if last.kind == JointKind::Revolute {
        let u = last.direction.normalize();
        let s = u.dot(&along);
        if s.abs() > 1e-9 {
            return u * s.signum();
        }
    }
    let d = tip - last.point;
    if d.norm() > 1e-9 {
        d.normalize()
    } else if along.norm() > 1e-9 {
        along.normalize()
    } else {
        Vector3::z()
    }
}

/// A direction across the tip axis `u`: the joint before the last's axis
/// made perpendicular to `u` where it is not along it, else the base axis
/// least along `u`.
fn lateral(p: &Polygon, u: &Vector3<f64>) -> Vector3<f64> {
    let n = p.joints.len();
    let cand = if n >= 2 {
        p.joints[n - 2].direction
    } else {
        Vector3::z()
    };
    let w = cand - u * cand.dot(u);
    if w.norm() > 0.1 {
        return w.normalize();
    }
    let e = [Vector3::x(), Vector3::y(), Vector3::z()]
        .into_iter()
        .min_by(|a, b| a.dot(u).abs().total_cmp(&b.dot(u).abs()))
        .unwrap_or(Vector3::x());
    (e - u * e.dot(u)).normalize()
}

/// Whether `x` lies outside every capsule but its own link's by `margin`.
fn clear_of(model: &KinematicModel, x: &Point3<f64>, radius: f64, margin: f64) -> bool {
    let p = model.params.nominal();
    let caps = link_capsules(model, &p, &vec![0.0; model.chain.dof()], radius);
    caps.iter()
        .take(caps.len().saturating_sub(1))
        .all(|c| crate::measure::segment_distance(x, x, &c.a, &c.b) >= c.radius + margin)
}

/// Designs the scenario of `o.robot`.
pub fn design(o: &InitOptions) -> Result<InitDesign> {
    let file = o.robot.display().to_string();
    let poly = load_robot(&o.robot, o.root.as_deref(), o.tip.as_deref())?;
    let n = poly.joints.len();
    let real = match &o.truth_from {
        Some(dir) => Some(truth_from::read(dir, &poly)?),
        None => None,
    };
    if real.is_some() && o.tool.is_some() {
        return Err(Error::Option(
            "--tool with --truth-from: the measured points are the calibration's".into(),
        ));
    }
    let sources = Sources {
        joints: vec![Vec::new(); n],
        robot: Vec::new(),
    };
    let mut notes = Vec::new();
    let is_urdf = matches!(
        o.robot.extension().and_then(|e| e.to_str()),
        Some("urdf" | "xml")
    );
    let shape = if is_urdf {
        let text = std::fs::read_to_string(&o.robot).map_err(|e| Error::io(&file, e))?;
        Some(urdf_shape(
            &text,
            &o.robot,
            o.root.as_deref(),
            o.tip.as_deref(),
        )?)
    } else {
        None
    };
    if let Some(s) = &shape
        && !s.unread.is_empty()
    {
        let links: std::collections::BTreeSet<&str> = s
            .unread
            .iter()
            .filter_map(|u| u.strip_prefix("link ").and_then(|l| l.split(':').next()))
            .collect();
        notes.push(format!(
            "collision geometry of {} link{} not read ({}; first: {}): their radii are the class rule's",
            links.len(),
            if links.len() == 1 { "" } else { "s" },
            links.into_iter().collect::<Vec<_>>().join(", "),
            s.unread[0]
        ));
    }
    let tip = poly
        .tools
        .first()
        .map_or(poly.joints[n - 1].point, |t| t.point);
    let mut w = Work {
        o,
        file,
        poly,
        sources,
        notes,
        real,
        shape,
        is_urdf,
        harmonics: None,
    };
    let r = reach(&w.poly);
    let default_r = w.radii(r);
    w.masses(r);
    w.tool(tip, default_r)?;
    let joint_stiffness = w.stiffness()?;
    let model = KinematicModel::new(w.poly.clone(), &w.file)?;
    let (tolerances, tolerance_source) = w.tolerances();
    let (noise, spec, placement) = w.instrument(&model, default_r, r)?;
    let (codes, poses, backlash_arcmin) = w.codes(&model, noise)?;
    let Work {
        file,
        poly,
        sources,
        notes,
        real,
        harmonics,
        ..
    } = w;
    Ok(InitDesign {
        source: file,
        polygon: poly,
        sources,
        reach: r,
        tolerances,
        tolerance_source,
        backlash_arcmin,
        harmonics,
        real,
        joint_stiffness,
        instrument: o.instrument,
        noise,
        measurement: spec,
        placement: placement.source,
        seen: placement.seen,
        poses,
        codes,
        notes,
    })
}

/// The reachable workspace: a sample of collision-free configurations,
/// every point taken as seen, and how many configurations each check
/// rejected.
fn workspace(
    model: &KinematicModel,
    radius: f64,
) -> (Workspace, crate::plan::candidates::Rejections) {
    let p = model.params.nominal();
    let all = |_k: usize, _x: &Point3<f64>, _c: &[crate::measure::Capsule]| true;
    let rules = CandidateRules {
        link_radius: radius,
        floor_z: 0.0,
        visible: &all,
        loaded: false,
    };
    let mut rng = crate::seeds::rng(1, 0, "init.workspace");
    let (pool, counts) = candidates_counted(model, &p, &rules, WORKSPACE_SAMPLE, &mut rng);
    let samples = pool
        .iter()
        .filter_map(|o| {
            let x = o.points.first().copied().flatten()?;
            let caps = link_capsules(model, &p, &o.q, radius);
            let hide = caps[..caps.len().saturating_sub(1)].to_vec();
            Some((x, hide))
        })
        .collect();
    (Workspace { samples }, counts)
}

/// The directory a design is written into and the robot file's name in it.
pub const ROBOT_FILE: &str = "robot.toml";

/// The true robot's description `--truth-from` writes (the calibrated one).
pub const TRUTH_FILE: &str = "truth.toml";

/// The calibration's poses `--truth-from` writes (`poses.file`).
pub const POSES_FILE: &str = "poses.csv";

/// The scenario file's name.
pub const SCENARIO_FILE: &str = "scenario.toml";

/// The scenario's name: the output directory's name.
pub fn scenario_name(out: &Path) -> String {
    out.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty() && s != "." && s != "..")
        .unwrap_or_else(|| "robot".into())
}

/// The table rows, the identification and verification counts and the
/// backlash bound of a design.
type Rows = (Vec<String>, (usize, usize), Option<f64>);

/// The state of one design: the description as it is being derived, with
/// the sources of its values and the notes for the user.
struct Work<'a> {
    o: &'a InitOptions,
    file: String,
    poly: Polygon,
    sources: Sources,
    notes: Vec<String>,
    real: Option<truth_from::RealCell>,
    shape: Option<crate::model::urdf_geometry::UrdfShape>,
    is_urdf: bool,
    /// The truth's transmission harmonics (°, σ) and their source.
    harmonics: Option<(f64, String)>,
}

impl Work<'_> {
    /// Link radii: the collision geometry, else the class rule's default
    /// (returned).
    fn radii(&mut self, r: f64) -> f64 {
        let n = self.poly.joints.len();
        // Link radii: the collision geometry, else the class rule.
        let default_r = default_link_radius(r);
        for i in 0..n {
            let from_urdf = self
                .shape
                .as_ref()
                .and_then(|s| s.radii.get(i).cloned().flatten());
            let given = self.poly.joints[i].body.and_then(|b| b.radius);
            let (radius, why) = match (given, from_urdf) {
                (Some(g), _) => (g, "the description's body.radius".to_string()),
                (None, Some(u)) => (round_sig(u.radius, 3), u.source),
                (None, None) => (
                    default_r,
                    format!("no collision geometry: 5 % of the reach {r:.3} m (class rule)"),
                ),
            };
            self.sources.joints[i].push(format!("radius {radius} m: {why}"));
            let cog = self.poly.joints[i].point;
            let b = self.poly.joints[i].body.get_or_insert(Body {
                mass: 0.0,
                cog,
                inertia: [0.0; 6],
                beam: true,
                radius: None,
            });
            b.radius = Some(radius);
        }
        default_r
    }

    /// Masses: the inertials, else the class rule.
    fn masses(&mut self, r: f64) {
        // Masses: the inertials, else the class rule.
        let massless = self
            .poly
            .joints
            .iter()
            .all(|j| j.body.is_none_or(|b| b.mass <= 0.0));
        if massless {
            let est = estimated_masses(&self.poly);
            for (i, (m, c)) in est.iter().enumerate() {
                let b = self.poly.joints[i].body.as_mut().expect("radius set above");
                b.mass = round_sig(*m, 3);
                b.cog = Point3::from(c.coords.map(|v| (v * 1e3).round() / 1e3));
                self.sources.joints[i].push(format!(
                    "mass {} kg at the link's middle: the description has no inertials; the class rule's {:.0} kg arm (100 kg · reach^2.5) × {} moving, spread by link length",
                    b.mass,
                    class_rule::arm_mass(r),
                    class_rule::MOVING_SHARE
                ));
            }
            self.notes.push(format!(
                "the description has no inertials: link masses estimated by the class rule ({:.0} kg for a {r:.2} m reach; docs/DESIGN.md §4.2) — replace them with the real ones if you have them",
                class_rule::arm_mass(r) * class_rule::MOVING_SHARE
            ));
        } else {
            for (i, j) in self.poly.joints.iter_mut().enumerate() {
                match &mut j.body {
                    Some(b) if b.mass > 0.0 => self.sources.joints[i].push(format!(
                        "mass {} kg, cog: the description's inertials",
                        round_sig(b.mass, 4)
                    )),
                    Some(b) => {
                        // A radius-only body of a massless link: 1 g.
                        b.mass = 0.001;
                        self.sources.joints[i].push("mass: none in the description (1 g)".into());
                    }
                    None => {}
                }
            }
        }
    }

    /// The measured points (the tool point outside every other capsule, or
    /// the calibration's) and the payload.
    fn tool(&mut self, tip: Point3<f64>, default_r: f64) -> Result<()> {
        // The tool point: outside every other capsule.
        let frame = self.shape.as_ref().map_or(Frame::identity(), |s| s.tip);
        if let Some(rc) = &self.real {
            self.poly.tools = rc.tools.clone();
            self.sources.robot.push(format!(
                "measured points {}: where the calibration in {} put them",
                rc.tools
                    .iter()
                    .map(|t| t.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                rc.dir
            ));
            for (i, j) in self.poly.joints.iter_mut().enumerate() {
                let [lo, hi] = rc.ranges[i];
                j.limits = Some([lo, hi]);
                self.sources.joints[i].push(format!(
                    "limits [{lo:.6}, {hi:.6}]: the range of the calibration's data (identification and verification poses)"
                ));
            }
        }
        let first_tool = self.poly.tools.first().map(|t| t.point);
        let (point, why) = match self.o.tool {
            _ if self.real.is_some() => (first_tool.unwrap_or(tip), String::new()),
            Some(t) => {
                let off = if self.is_urdf {
                    frame.rot * Vector3::from(t)
                } else {
                    Vector3::from(t)
                };
                (
                    tip + off,
                    format!(
                        "--tool {}, {}: {:.4} m from the tip",
                        t.map(|v| v.to_string()).join(","),
                        if self.is_urdf {
                            "in the tip link's frame"
                        } else {
                            "in the robot frame at the zero position"
                        },
                        off.norm()
                    ),
                )
            }
            None => {
                let u = tip_axis(&self.poly, &tip);
                let v = lateral(&self.poly, &u);
                let model0 = KinematicModel::new(self.poly.clone(), &self.file)?;
                let inside = !clear_of(&model0, &tip, default_r, 0.0);
                let mut d = MIN_TOOL_OFFSET;
                while d < 1.0 {
                    let x = tip + u * d + v * (TOOL_LATERAL * d);
                    if clear_of(&model0, &x, default_r, TOOL_CLEARANCE) {
                        break;
                    }
                    d += 0.01;
                }
                let d = (d * 100.0).round() / 100.0;
                (
                    tip + u * d + v * (TOOL_LATERAL * d),
                    format!(
                        "the tip plus {d} m along the tip axis ({:.3}, {:.3}, {:.3}) and {} m across it ({:.3}, {:.3}, {:.3}), off the last joint's axis so that its rotation moves the point: the shortest offset ≥ {MIN_TOOL_OFFSET} m that clears every other link's capsule by {TOOL_CLEARANCE} m{} — give --tool for your own",
                        u.x,
                        u.y,
                        u.z,
                        TOOL_LATERAL * d,
                        v.x,
                        v.y,
                        v.z,
                        if inside {
                            " (the description's tip lies inside a link's capsule: no line of sight reaches it)"
                        } else {
                            ""
                        }
                    ),
                )
            }
        };
        let point = Point3::from(point.coords.map(|v| (v * 1e6).round() / 1e6));
        if self.real.is_none() {
            self.poly.tools = vec![PolyTool {
                name: "point1".into(),
                point,
            }];
            self.sources.robot.push(format!("tool point1: {why}"));
        }
        if let Some(m) = self.o.payload_kg {
            if !(m.is_finite() && m >= 0.0) {
                return Err(Error::Option(format!(
                    "--payload-kg {m}: give a mass ≥ 0 kg"
                )));
            }
            self.poly.payload = Some(Body {
                mass: m,
                cog: point,
                inertia: [0.0; 6],
                beam: true,
                radius: None,
            });
            self.sources
                .robot
                .push(format!("payload {m} kg at the tool point: --payload-kg"));
        }
        Ok(())
    }

    /// The true gears' stiffness (`truth.joint_stiffness`): the
    /// calibration's, the description's, else the class rule's.
    fn stiffness(&mut self) -> Result<Vec<Option<(f64, String)>>> {
        let n = self.poly.joints.len();
        // Stiffness by the class rule, from the typical gravity loads.
        let model = KinematicModel::new(self.poly.clone(), &self.file)?;
        let loads = model.statics.typical_load.clone();
        let p0 = model.params.nominal();
        let loaded: Vec<bool> = (0..n)
            .map(|i| !crate::plan::candidates::never_loaded(&model, &p0, i))
            .collect();
        let mut ks = vec![0.0; n];
        let mut stiff_src: Vec<String> = vec![String::new(); n];
        let mut described = vec![false; n];
        for i in 0..n {
            if let Some((k, t)) = self.real.as_ref().and_then(|rc| rc.stiffness[i]) {
                // In truth.robot (the calibrated description) already.
                ks[i] = round_sig(k, 3);
                described[i] = true;
                self.sources.joints[i].push(format!(
                    "true stiffness {}: 1 / the compliance the calibration identified (t = {t:.1}), in truth.toml; the controller does not know it",
                    ks[i]
                ));
                continue;
            }
            if self.poly.joints[i].gear.compliance > 0.0 {
                ks[i] = 1.0 / self.poly.joints[i].gear.compliance;
                described[i] = true;
                self.sources.joints[i]
                    .push("stiffness: the description's (the controller knows it)".into());
                continue;
            }
            if self.poly.joints[i].kind == JointKind::Prismatic {
                ks[i] = PRISMATIC_STIFFNESS;
                stiff_src[i] = format!(
                    "stiffness {PRISMATIC_STIFFNESS:e} N/m: a ball screw's axial stiffness (class rule)"
                );
                continue;
            }
            if loaded[i] {
                ks[i] = round_sig((STIFFNESS_PER_LOAD * loads[i]).max(MIN_STIFFNESS), 2);
                stiff_src[i] = format!(
                    "stiffness {} {}: {STIFFNESS_PER_LOAD} rad⁻¹ × its typical gravity load {:.3} {} (class rule: 1 mrad at rated torque, rated at 2× gravity)",
                    ks[i],
                    if self.poly.joints[i].kind == JointKind::Revolute {
                        "N·m/rad"
                    } else {
                        "N/m"
                    },
                    loads[i],
                    if self.poly.joints[i].kind == JointKind::Revolute {
                        "N·m"
                    } else {
                        "N"
                    },
                );
            }
        }
        // Joints that never carry gravity take the next loaded joint's gears.
        for i in 0..n {
            if ks[i] == 0.0 {
                let next = (i + 1..n)
                    .find(|&k| ks[k] > 0.0 && self.poly.joints[k].kind == self.poly.joints[i].kind);
                ks[i] = next.map_or(MIN_STIFFNESS * 100.0, |k| ks[k]);
                stiff_src[i] = format!(
                    "stiffness {}: the joint never carries a gravity load; {}",
                    ks[i],
                    next.map_or("a stiff default".to_string(), |k| format!(
                        "that of {} (class rule)",
                        self.poly.joints[k].name
                    ))
                );
            }
        }
        // The true gears' stiffness goes to the scenario's truth.joint_stiffness:
        // what the controller's description does not know (a rigid nominal, as
        // the user's own controller).
        let joint_stiffness: Vec<Option<(f64, String)>> = (0..n)
            .map(|i| (!described[i]).then(|| (ks[i], std::mem::take(&mut stiff_src[i]))))
            .collect();
        Ok(joint_stiffness)
    }

    /// The truth's tolerances and their source.
    fn tolerances(&self) -> (SizeTolerances, String) {
        let mut tolerances = size_tolerances(&self.poly);
        let mut tolerance_source = format!(
            "By size (class rule): the median link is {:.3} m; ISO 2768-m allows ±{} mm\nthere, taken as ±3σ. Directions: that over the link length. Zero offsets:\nwith a mastering repeatability of {}° (σ).",
            tolerances.link_m,
            class_rule::iso2768_m(tolerances.link_m * 1e3),
            class_rule::MASTERING_DEG
        );
        if let Some(rc) = &self.real {
            let mut kinds = Vec::new();
            for (k, (v, slot)) in [
                (rc.length_mm, &mut tolerances.length_mm),
                (rc.angle_deg, &mut tolerances.angle_deg),
                (rc.offset_deg, &mut tolerances.offset_deg),
            ]
            .into_iter()
            .enumerate()
            {
                let what = ["lengths", "directions", "zero offsets"][k];
                let _ = v;
                match rc.std_rms[k] {
                    Some(s) => {
                        *slot = round_sig(s, 2);
                        kinds.push(format!("{what} over {} parameters", rc.counts[k]));
                    }
                    None => kinds.push(format!("{what}: none identified, the class rule's")),
                }
            }
            tolerance_source = format!(
                "The true robots are the robot as the calibration in {} found it (truth.robot,\ncode {}), uncertain by what that calibration knows of it: per kind the RMS of\nthe identified parameters' standard errors ({}; docs/DESIGN.md §4.3).\nThe corrections themselves were: lengths {}, directions {}, zero offsets {} (RMS, σ).",
                rc.dir,
                rc.code,
                kinds.join(", "),
                rc.length_mm.map_or("-".into(), |v| format!("{v:.3} mm")),
                rc.angle_deg.map_or("-".into(), |v| format!("{v:.4}°")),
                rc.offset_deg.map_or("-".into(), |v| format!("{v:.4}°")),
            );
        }
        (tolerances, tolerance_source)
    }

    /// The instrument: its noise, its measuring system and its placement.
    fn instrument(
        &mut self,
        model: &KinematicModel,
        default_r: f64,
        r: f64,
    ) -> Result<(f64, MeasurementSpec, Placement)> {
        // The instrument.
        let noise = self.o.noise.unwrap_or(default_noise(self.o.instrument));
        if !(noise.is_finite() && noise > 0.0) {
            return Err(Error::Option(format!(
                "--noise {noise}: give a positive noise"
            )));
        }
        let mut spec = MeasurementSpec {
            sigma_angle: match self.o.instrument {
                Instrument::Theodolites => (noise / 3600.0).to_radians(),
                Instrument::Tracker => (1.0f64 / 3600.0).to_radians(),
                Instrument::Mocap => 0.0,
            },
            setup_error: if self.o.instrument == Instrument::Theodolites {
                1e-5
            } else {
                0.0
            },
            setup_error_angle: if self.o.instrument == Instrument::Theodolites {
                (1.0f64 / 3600.0).to_radians()
            } else {
                0.0
            },
            link_radius: default_r,
            base: Frame::identity(),
            stations: Vec::new(),
            tracker: (self.o.instrument == Instrument::Tracker).then_some(TrackerSpec {
                position: Point3::origin(),
                yaw: 0.0,
                sigma_distance: noise * 1e-3,
            }),
            mocap: (self.o.instrument == Instrument::Mocap).then_some(noise * 1e-3),
        };
        if let Some(rc) = &self.real
            && self.o.instrument != Instrument::Theodolites
        {
            spec.base = rc.base;
        }
        let (ws, rejected) = workspace(model, default_r);
        if ws.samples.len() < WORKSPACE_SAMPLE / 20 {
            return Err(Error::description(
                &self.file,
                format!(
                    "only {} of {WORKSPACE_SAMPLE} random configurations are collision free: the robot cannot be planned for ({})",
                    ws.samples.len(),
                    rejected.describe(&link_names(model))
                ),
            ));
        }
        let placement = match self.o.instrument {
            Instrument::Tracker if self.real.is_some() => {
                let mut t = spec.clone();
                if let Some(tr) = &mut t.tracker {
                    tr.position = Point3::origin();
                }
                let seen = placement::seen_share(&t, &ws);
                Placement {
                    stations: Vec::new(),
                    tracker: t.tracker,
                    seen,
                    source: format!(
                        "the tracker at the measuring frame's origin, the robot's base where the calibration registered it ({:.0} % of {} collision-free random configurations measured)",
                        100.0 * seen,
                        ws.samples.len()
                    ),
                }
            }
            Instrument::Mocap => Placement {
                stations: Vec::new(),
                tracker: None,
                seen: 1.0,
                source:
                    "motion capture: cameras all around, every marker seen (no line of sight modelled)"
                        .into(),
            },
            i => place(&spec, &ws, r, i == Instrument::Tracker),
        };
        spec.stations = placement.stations.clone();
        if let Some(t) = placement.tracker {
            spec.tracker = Some(t);
        }
        if placement.seen < 0.5 {
            self.notes.push(format!(
                "the instrument measures the point in only {:.0} % of the workspace's configurations: the planner draws more candidates",
                100.0 * placement.seen
            ));
        }
        Ok((noise, spec, placement))
    }

    /// The table rows, the pose counts, the backlash bound, and what the
    /// truth lacks.
    fn codes(&mut self, model: &KinematicModel, noise: f64) -> Result<Rows> {
        // Codes the description supports.
        // (Link elasticity needs a truth with compliant links, `truth.link_ei`,
        // which the class rule does not give: not a row.)
        let mut codes = vec![
            "00000".to_string(),
            "00001".into(),
            "00011".into(),
            "10001".into(),
            "00101".into(),
        ];
        // The self.real calibration's own code is a row too (its `--groups auto`
        // choice, say), for the comparison.
        if let Some(rc) = &self.real
            && !rc.code.is_empty()
            && !codes.contains(&rc.code)
            && crate::model::params::GroupSet::parse(&rc.code).is_ok()
        {
            codes.push(rc.code.clone());
        }
        let params = model
            .params
            .selected(crate::model::params::GroupSet::parse(
                codes.last().unwrap(),
            )?)
            .len();
        let ident = (3 * params).clamp(100, 300).div_ceil(10) * 10;
        let poses = self
            .real
            .as_ref()
            .map_or((ident, 100), |rc| (rc.poses.0, rc.poses.1.max(1)));
        let backlash_arcmin = self.real.as_ref().and_then(|rc| rc.backlash_arcmin);
        if let Some(rc) = &self.real {
            let inst = match self.o.instrument {
                Instrument::Theodolites => None,
                Instrument::Tracker | Instrument::Mocap => Some(noise),
            };
            if let Some(si) = inst {
                let lack = (rc.sigma_hat_mm.powi(2) - si.powi(2)).max(0.0).sqrt();
                let found = harmonics::harmonics_for(
                    model,
                    &rc.poses_csv,
                    &rc.code,
                    rc.sigma_hat_mm * 1e-3,
                    si * 1e-3,
                )?;
                let top = crate::truth::sampler::HIGHEST_HARMONIC;
                match found {
                    Some(h) => {
                        let deg = round_sig(h.sigma.to_degrees(), 2);
                        self.notes.push(format!(
                            "the real identification leaves {:.3} mm per coordinate, the instrument's noise is {si} mm: the {lack:.3} mm its model does not fit are given to the truth as the 2nd to {top}th harmonics of the gears' transmission error (truth.harmonics_deg = {deg}; code {} absorbs {:.0} % of them at these poses)",
                            rc.sigma_hat_mm,
                            rc.code,
                            100.0 * h.absorbed
                        ));
                        self.harmonics = Some((
                            deg,
                            format!(
                                "What the real identification (code {}) leaves beyond the instrument:\n{:.3} mm per coordinate against its {si} mm. The truth gets it as the 2nd to\n{top}th harmonics of every revolute joint's transmission error, sized so that\nthat code's fit at the calibration's poses leaves the same residual (it\nabsorbs {:.0} % of them; docs/DESIGN.md §4.3).",
                                rc.code,
                                rc.sigma_hat_mm,
                                100.0 * h.absorbed
                            ),
                        ));
                    }
                    None => self.notes.push(format!(
                        "the real identification leaves {:.3} mm per coordinate, the instrument's noise is {si} mm: nothing beyond the instrument for the truth to add",
                        rc.sigma_hat_mm
                    )),
                }
            }
        }
        Ok((codes, poses, backlash_arcmin))
    }
}
