//! Generation of the internal model from a polygon model (docs/DESIGN.md §2.1): the
//! joint transformation form of every joint, its nominal parameters, the base
//! and tool parameters, names, groups and model-based scales.

use crate::error::{Error, Result};
use crate::model::chain::{BeamSlot, Chain, ChainJoint, Element, JointForm, ToolPoint};
use crate::model::gear::{Gear, GearJoint};
use crate::model::params::{Group, Param, ParamSet, Quantity, TCP_SCALE};
use crate::model::polygon::{JointKind, LINE_TOLERANCE, PolyJoint, Polygon};
use crate::model::statics::{BeamStatic, MassPoint, Statics, Walk, walk};
use crate::model::transform::{Axis, Elementary, Frame, signed_angle};
use nalgebra::{Matrix3, Point3, Vector3};

/// The calibration model of a robot (docs/DESIGN.md §2): its chain of elementary
/// transforms with beams, the gear model, the static model and the parameter
/// vector.
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicModel {
    /// The polygon model the chain was generated from.
    pub polygon: Polygon,
    /// The chain of elementary transforms.
    pub chain: Chain,
    /// Names, groups, nominal values and scales of the parameters.
    pub params: ParamSet,
    /// Encoder values to joint values.
    pub gear: Gear,
    /// Masses, beams and load magnitudes.
    pub statics: Statics,
    /// What the model generation decided that a user should know (e.g. a beam
    /// along a rotary axis whose torsion is not identified).
    pub notes: Vec<String>,
    /// Per beam: the parameters `k_xy` and (unless along a rotary axis) `k_z`.
    pub beam_params: Vec<(usize, Option<usize>)>,
}

/// Characteristic length of the robot (m): the sum of all nominal translations
/// plus the largest tool offset; an upper bound of the reach, used to scale
/// angular parameters (an angle of `TCP_SCALE / L` moves the TCP by about
/// `TCP_SCALE`).
fn characteristic_length(params: &ParamSet) -> f64 {
    let l: f64 = params
        .params
        .iter()
        .filter(|p| p.quantity == Quantity::Length && !p.registration)
        .map(|p| p.nominal.abs())
        .sum();
    l.max(0.1)
}

/// Builds a frame with `z` along `dir` at `origin`, its x axis the projection of
/// `hint` (or another axis if `hint` is parallel to `dir`).
fn frame_on_axis(origin: Point3<f64>, dir: Vector3<f64>, hint: Vector3<f64>) -> Frame {
    let z = dir.normalize();
    let mut x = hint - z * hint.dot(&z);
    if x.norm() < 1e-6 {
        let alt = if z.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        x = alt - z * alt.dot(&z);
    }
    let x = x.normalize();
    let y = z.cross(&x);
    Frame::new(Matrix3::from_columns(&[x, y, z]), origin)
}

/// Closest points of two non-parallel lines `o1 + t d1`, `o2 + u d2`: (t, u).
fn closest_params(
    o1: &Point3<f64>,
    d1: &Vector3<f64>,
    o2: &Point3<f64>,
    d2: &Vector3<f64>,
) -> (f64, f64) {
    let w0 = o1 - o2;
    let b = d1.dot(d2);
    let d = d1.dot(&w0);
    let e = d2.dot(&w0);
    let den = 1.0 - b * b;
    ((b * e - d) / den, (e - b * d) / den)
}

struct Builder {
    params: ParamSet,
    elements: Vec<Element>,
}

impl Builder {
    /// The joint form of joint `i` (frame `f` on its axis at q = 0) and its
    /// elements: (a) common normal to a skew next axis, (b) Hayati's
    /// `Rx Ry` for a (near-)parallel next axis, (c) prismatic, or the last
    /// joint's single variable.
    fn joint_form(&mut self, i: usize, js: &[PolyJoint], f: &Frame, cos_par: f64) -> JointForm {
        let n = js.len();
        let kind = js[i].kind;
        let z = f.axis(Axis::Z);
        let o = f.origin;
        let x = f.axis(Axis::X);
        use Elementary::{Rot, Trans};
        use Group::{Kinematic as K, Structural as S};
        let (rx, rz, ry) = (Rot(Axis::X), Rot(Axis::Z), Rot(Axis::Y));
        let (tx, tz) = (Trans(Axis::X), Trans(Axis::Z));
        if i + 1 == n {
            match kind {
                JointKind::Revolute => {
                    self.form(i, &[("theta", K, rz, 0.0, true)]);
                    JointForm::LastRevolute
                }
                JointKind::Prismatic => {
                    self.form(i, &[("d", K, tz, 0.0, true)]);
                    JointForm::LastPrismatic
                }
            }
        } else {
            let pn = js[i + 1].point;
            let zn = js[i + 1].direction;
            let parallel = z.dot(&zn).abs() >= cos_par;
            match (kind, parallel) {
                (JointKind::Revolute, false) => {
                    // (a): along the common normal to axis i+1.
                    let nrm = z.cross(&zn).normalize();
                    let (t, u) = closest_params(&o, &z, &pn, &zn);
                    let foot_n = pn + zn * u;
                    let theta = signed_angle(&x, &nrm, &z);
                    let a = (foot_n - (o + z * t)).dot(&nrm);
                    let alpha = signed_angle(&z, &zn, &nrm);
                    let s = (pn - foot_n).dot(&zn);
                    self.form(
                        i,
                        &[
                            ("theta", K, rz, theta, true),
                            ("d", K, tz, t, false),
                            ("a", K, tx, a, false),
                            ("alpha", K, rx, alpha, false),
                            ("s", S, tz, s, false),
                        ],
                    );
                    JointForm::A
                }
                (JointKind::Revolute, true) => {
                    // (b): to the point of axis i+1 in the plane through o
                    // perpendicular to z.
                    let q = pn + zn * (-(pn - o).dot(&z) / zn.dot(&z));
                    let (theta, a) = offset_angle(&x, &z, &(q - o));
                    let (alpha, beta) = alpha_beta(f, theta, &zn);
                    self.form(
                        i,
                        &[
                            ("theta", K, rz, theta, true),
                            ("a", K, tx, a, false),
                            ("alpha", K, rx, alpha, false),
                            ("beta", K, ry, beta, false),
                            ("s", S, tz, (pn - q).dot(&zn), false),
                        ],
                    );
                    JointForm::B
                }
                (JointKind::Prismatic, _) => {
                    // (c): Rz(θ) Tx(a) reach the line through the next
                    // axis point parallel to this axis, Tz(d) the point
                    // itself; Rx(α) Ry(β) turn z onto the next axis (any
                    // unit vector is reachable: no parallel special case).
                    let off = pn - o;
                    let d = off.dot(&z);
                    let (theta, a) = offset_angle(&x, &z, &(off - z * d));
                    let (alpha, beta) = alpha_beta(f, theta, &zn);
                    self.form(
                        i,
                        &[
                            ("theta", S, rz, theta, false),
                            ("a", S, tx, a, false),
                            ("d", K, tz, d, true),
                            ("alpha", K, rx, alpha, false),
                            ("beta", K, ry, beta, false),
                            ("s", S, tz, 0.0, false),
                        ],
                    );
                    JointForm::C
                }
            }
        }
    }

    /// The measured points in the flange frame `f` (registration parameters).
    fn tool_points(&mut self, polygon: &Polygon, f: &Frame) -> Vec<ToolPoint> {
        let finv = f.inverse();
        let mut tools = Vec::new();
        for t in &polygon.tools {
            let local = finv.transform_point(&t.point);
            let mut idx = [0; 3];
            for (a, ax) in ["x", "y", "z"].iter().enumerate() {
                let i = self.param(
                    format!("tool.{}.{ax}", t.name),
                    Group::Kinematic,
                    Quantity::Length,
                    local[a],
                );
                self.params.params[i].registration = true;
                idx[a] = i;
            }
            tools.push(ToolPoint {
                name: t.name.clone(),
                params: idx,
            });
        }
        tools
    }

    fn param(&mut self, name: String, group: Group, quantity: Quantity, nominal: f64) -> usize {
        self.params.push(Param {
            name,
            group,
            quantity,
            nominal,
            scale: 0.0,
            registration: false,
        })
    }
    fn elem(&mut self, kind: Elementary, param: usize, joint: Option<usize>) {
        self.elements.push(Element { kind, param, joint });
    }
    /// Appends the elements of joint `joint` (0-based): per element the
    /// parameter suffix, group, elementary transform, nominal value and
    /// whether it carries the joint action.
    fn form(&mut self, joint: usize, spec: &[(&str, Group, Elementary, f64, bool)]) {
        for &(suffix, group, kind, nominal, action) in spec {
            let quantity = match kind {
                Elementary::Rot(_) => Quantity::Angle,
                Elementary::Trans(_) => Quantity::Length,
            };
            let i = self.param(format!("j{}.{suffix}", joint + 1), group, quantity, nominal);
            self.elem(kind, i, action.then_some(joint));
        }
    }
}

/// `θ` about `z` from `x` to the offset `w` (⟂ `z`) and its length `a`;
/// zero for a vanishing offset.
fn offset_angle(x: &Vector3<f64>, z: &Vector3<f64>, w: &Vector3<f64>) -> (f64, f64) {
    if w.norm() > LINE_TOLERANCE {
        (signed_angle(x, &w.normalize(), z), w.norm())
    } else {
        (0.0, 0.0)
    }
}

/// `α`, `β` with `Rx(α) Ry(β) e_z` = `zn` expressed in `f · Rz(θ)`.
fn alpha_beta(f: &Frame, theta: f64, zn: &Vector3<f64>) -> (f64, f64) {
    let u = f.then(Elementary::Rot(Axis::Z), theta).rot.transpose() * zn;
    ((-u.y).atan2(u.z), u.x.clamp(-1.0, 1.0).asin())
}

/// A beam's name and its `k_xy` and `k_z` parameter indices.
type BeamParams = (String, usize, Option<usize>);

impl KinematicModel {
    /// Generates the model from a validated polygon model, with the
    /// non-geometric parts (gear, statics, beams); `file` names the description
    /// in errors.
    /// A beam compliance given for a translation that is not a beam is an error.
    pub fn new(polygon: Polygon, file: &str) -> Result<KinematicModel> {
        // Checked on a copy: a polygon that was validated already is built
        // as it is (validation normalises the axis directions).
        polygon.clone().validate(file)?;
        let mut m = KinematicModel::kinematic(polygon);
        if let Some(e) = m.add_non_geometric() {
            return Err(Error::description(file, e));
        }
        Ok(m)
    }

    /// As [`KinematicModel::new`], but a beam compliance given for a
    /// translation that is not a beam is only noted in [`KinematicModel::notes`].
    /// For a polygon that passed [`Polygon::validate`] (parsed descriptions
    /// have); user data goes through [`KinematicModel::new`], which checks.
    pub fn from_polygon(polygon: Polygon) -> KinematicModel {
        let mut m = KinematicModel::kinematic(polygon);
        if let Some(e) = m.add_non_geometric() {
            m.notes.push(format!("ignored: {e}"));
        }
        m
    }

    /// Generates the kinematic part of the model from a validated polygon model.
    ///
    /// For each joint `i` with frame `F_i` on its axis, the nominal parameters
    /// are computed so that `F_i · A_i(0)` lies on axis `i+1` at the point given
    /// in the description, with z along that axis (forms (a), (b), (c)).
    fn kinematic(polygon: Polygon) -> KinematicModel {
        let mut b = Builder {
            params: ParamSet::default(),
            elements: Vec::new(),
        };
        // Base correction Tx Ty Tz Rz Ry Rx, nominal zero, around `base_pre`.
        let base_kinds = [
            ("x", Elementary::Trans(Axis::X), Quantity::Length),
            ("y", Elementary::Trans(Axis::Y), Quantity::Length),
            ("z", Elementary::Trans(Axis::Z), Quantity::Length),
            ("rz", Elementary::Rot(Axis::Z), Quantity::Angle),
            ("ry", Elementary::Rot(Axis::Y), Quantity::Angle),
            ("rx", Elementary::Rot(Axis::X), Quantity::Angle),
        ];
        for (n, k, qty) in base_kinds {
            let i = b.param(format!("base.{n}"), Group::Kinematic, qty, 0.0);
            b.params.params[i].registration = true;
            b.elem(k, i, None);
        }
        let js = &polygon.joints;
        let n = js.len();
        let base_post = frame_on_axis(js[0].point, js[0].direction, Vector3::x());
        // Frame of joint i in the robot frame at q = 0.
        let mut f = base_post;
        let mut joints = Vec::with_capacity(n);
        let cos_par = polygon.parallel_threshold.cos();
        for i in 0..n {
            let start = b.elements.len();
            let kind = js[i].kind;
            let form = b.joint_form(i, js, &f, cos_par);
            joints.push(ChainJoint {
                name: js[i].name.clone(),
                kind,
                form,
                elements: start..b.elements.len(),
                limits: js[i].limits,
            });
            for e in &b.elements[start..] {
                let v = b.params.params[e.param].nominal;
                f.apply(e.kind, v);
            }
        }
        let tools = b.tool_points(&polygon, &f);
        let l = characteristic_length(&b.params);
        for p in &mut b.params.params {
            p.scale = match p.quantity {
                Quantity::Length => TCP_SCALE,
                Quantity::Angle => TCP_SCALE / l,
            };
        }
        let chain = Chain {
            base_pre: polygon.base,
            base_elements: 6,
            base_post,
            elements: b.elements,
            joints,
            tools,
            beams: Vec::new(),
        };
        KinematicModel {
            polygon,
            chain,
            params: b.params,
            gear: Gear::default(),
            statics: Statics::default(),
            notes: Vec::new(),
            beam_params: Vec::new(),
        }
    }

    /// Adds the gear model, the static model and the beams (docs/DESIGN.md §2.2–2.4);
    /// returns a message if a given beam compliance names no beam.
    fn add_non_geometric(&mut self) -> Option<String> {
        let n = self.chain.dof();
        let p0 = self.params.nominal();
        let w0 = walk(self, &p0, &vec![0.0; n]);
        let masses = self.mass_points(&w0);
        let typical = self.typical_loads(&w0, &masses);
        let l_char = characteristic_length(&self.params);
        self.gear = self.gear_params(l_char, &typical);
        let (beam_statics, found) = if masses.is_empty() {
            self.chain.beams.clear();
            (Vec::new(), Vec::new())
        } else {
            self.add_beams(&p0, &w0, &masses, l_char)
        };
        let unknown = self.unknown_beam(&found);
        self.beam_params = found.iter().map(|(_, a, b)| (*a, *b)).collect();
        self.statics = Statics {
            gravity: self.polygon.gravity,
            masses,
            beams: beam_statics,
            typical_load: typical,
            backlash_threshold: 0.02,
        };
        unknown
    }

    /// The link and payload masses in their link frames (walk `w0` at q = 0).
    fn mass_points(&self, w0: &Walk) -> Vec<MassPoint> {
        let poly = &self.polygon;
        let n = poly.joints.len();
        let mut masses = Vec::new();
        for (i, j) in poly.joints.iter().enumerate() {
            if let Some(b) = &j.body {
                masses.push(MassPoint {
                    link: i,
                    local: w0.links[i].inverse().transform_point(&b.cog),
                    mass: b.mass,
                });
            }
        }
        if let Some(b) = &poly.payload {
            masses.push(MassPoint {
                link: n - 1,
                local: w0.links[n - 1].inverse().transform_point(&b.cog),
                mass: b.mass,
            });
        }
        masses
    }

    /// Typical loads at the zero position (upper bounds of `|F_i|`):
    /// `Σ m g ‖c − o_i‖` over the masses joint `i` carries (`Σ m g` for a
    /// prismatic joint), 1 where a joint carries none.
    fn typical_loads(&self, w0: &Walk, masses: &[MassPoint]) -> Vec<f64> {
        let poly = &self.polygon;
        let gn = poly.gravity.norm();
        (0..poly.joints.len())
            .map(|i| {
                let (_, o) = w0.axes[i];
                let t: f64 = masses
                    .iter()
                    .filter(|m| m.link >= i)
                    .map(|m| {
                        let c = w0.links[m.link].transform_point(&m.local);
                        match poly.joints[i].kind {
                            JointKind::Revolute => m.mass * gn * (c - o).norm(),
                            JointKind::Prismatic => m.mass * gn,
                        }
                    })
                    .sum();
                if t > 0.0 { t } else { 1.0 }
            })
            .collect()
    }

    /// Adds a non-registration parameter; its index.
    fn push_param(
        &mut self,
        name: String,
        group: Group,
        q: Quantity,
        nominal: f64,
        scale: f64,
    ) -> usize {
        self.params.push(Param {
            name,
            group,
            quantity: q,
            nominal,
            scale,
            registration: false,
        })
    }

    /// The gear parameters of every joint (ratio, couplings, eccentricity,
    /// compliance, backlash), scaled to a TCP effect of one scale unit.
    fn gear_params(&mut self, l_char: f64, typical: &[f64]) -> Gear {
        let poly = self.polygon.clone();
        let h_typ = |j: usize| {
            poly.joints[j]
                .limits
                .map(|[lo, hi]| lo.abs().max(hi.abs()))
                .unwrap_or(match poly.joints[j].kind {
                    JointKind::Revolute => std::f64::consts::PI,
                    JointKind::Prismatic => 1.0,
                })
                .max(1e-3)
        };
        let mut joints = Vec::with_capacity(poly.joints.len());
        for (i, j) in poly.joints.iter().enumerate() {
            let jn = i + 1;
            let rev = j.kind == JointKind::Revolute;
            let (qty, lever) = if rev {
                (Quantity::Angle, l_char)
            } else {
                (Quantity::Length, 1.0)
            };
            let ratio = self.push_param(
                format!("j{jn}.ratio"),
                Group::Transmission,
                qty,
                j.gear.ratio,
                TCP_SCALE / (lever * h_typ(i)),
            );
            let couplings = poly
                .couplings
                .iter()
                .filter(|c| c.joint == i)
                .map(|c| {
                    let k = self.push_param(
                        format!("j{jn}.coupling{}", c.motor + 1),
                        Group::Transmission,
                        qty,
                        c.value,
                        TCP_SCALE / (lever * h_typ(c.motor)),
                    );
                    (c.motor, k)
                })
                .collect();
            let eccentricity = (rev || j.gear.lead.is_some()).then(|| {
                [0, 1].map(|c| {
                    self.push_param(
                        format!("j{jn}.{}", ["ecc_cos", "ecc_sin"][c]),
                        Group::Eccentricity,
                        qty,
                        j.gear.eccentricity[c],
                        TCP_SCALE / lever,
                    )
                })
            });
            let compliance = self.push_param(
                format!("j{jn}.compliance"),
                Group::JointElasticity,
                qty,
                j.gear.compliance,
                TCP_SCALE / (lever * typical[i]),
            );
            let backlash = self.push_param(
                format!("j{jn}.backlash"),
                Group::Backlash,
                qty,
                j.gear.backlash,
                TCP_SCALE / lever,
            );
            let approach = self.push_param(
                format!("j{jn}.approach"),
                Group::Approach,
                qty,
                j.gear.approach,
                TCP_SCALE / lever,
            );
            joints.push(GearJoint {
                kind: j.kind,
                lead: j.gear.lead,
                ratio,
                couplings,
                eccentricity,
                compliance,
                backlash,
                approach,
            });
        }
        Gear { joints }
    }

    /// The beams: clearly non-zero translations of links marked as beams,
    /// with their link and length (m, signed). Sets `chain.beams`.
    fn beam_slots(&mut self, p0: &[f64]) -> Vec<(usize, f64)> {
        let poly = &self.polygon;
        let mut slots = Vec::new();
        let mut at = Vec::new();
        let mut link: Option<usize> = None;
        for (ei, e) in self
            .chain
            .elements
            .iter()
            .enumerate()
            .skip(self.chain.base_elements)
        {
            if let Some(j) = e.joint {
                link = Some(j);
            }
            let (Elementary::Trans(axis), Some(l)) = (e.kind, link) else {
                continue;
            };
            if e.joint.is_some() && self.chain.joints[l].kind == JointKind::Prismatic {
                // The prismatic joint's own travel is not a link.
                continue;
            }
            let len = p0[e.param];
            if len.abs() < poly.beam_min_length || !poly.joints[l].body.is_none_or(|b| b.beam) {
                continue;
            }
            // Beam frame: z along the beam, a cyclic permutation of the axes.
            let sgn = len.signum();
            let (ex, ey, ez) = match axis {
                Axis::X => (Vector3::y() * sgn, Vector3::z(), Vector3::x() * sgn),
                Axis::Y => (Vector3::z() * sgn, Vector3::x(), Vector3::y() * sgn),
                Axis::Z => (Vector3::x() * sgn, Vector3::y(), Vector3::z() * sgn),
            };
            let to_beam = Frame::new(Matrix3::from_columns(&[ex, ey, ez]), Point3::origin());
            slots.push(BeamSlot {
                element: ei,
                to_beam,
            });
            at.push((l, len));
        }
        self.chain.beams = slots;
        at
    }

    /// Adds the beams' compliances (`k_xy`, and `k_z` unless the beam lies
    /// along a rotary axis of its own or the next joint, where torsion is
    /// not separable from that joint's elasticity); their statics and
    /// (name, k_xy, k_z) parameters.
    fn add_beams(
        &mut self,
        p0: &[f64],
        w0: &Walk,
        masses: &[MassPoint],
        l_char: f64,
    ) -> (Vec<BeamStatic>, Vec<BeamParams>) {
        let at = self.beam_slots(p0);
        let n = self.chain.dof();
        let ends = walk(self, p0, &vec![0.0; n]).beam_ends;
        let poly = self.polygon.clone();
        let gn = poly.gravity.norm();
        let mut statics = Vec::new();
        let mut found = Vec::new();
        for (k, &(l, len)) in at.iter().enumerate() {
            let stem = self.params.params[self.chain.elements[self.chain.beams[k].element].param]
                .name
                .clone();
            let dir = ends[k].axis(Axis::Z);
            let start = ends[k].origin - dir * len.abs();
            let collinear = [l, l + 1].into_iter().filter(|&j| j < n).find(|&j| {
                let (z, o) = w0.axes[j];
                let off = start - o;
                poly.joints[j].kind == JointKind::Revolute
                    && 1.0 - z.dot(&dir).abs() < 1e-9
                    && (off - z * off.dot(&z)).norm() < 1e-9
            });
            let half = poly.joints[l].body.map_or(0.0, |b| 0.5 * b.mass);
            let distal: f64 = masses.iter().filter(|m| m.link > l).map(|m| m.mass).sum();
            let f_typ = (gn * (half + distal)).max(1.0);
            let given = poly.beams.iter().find(|b| b.name == stem);
            let l_abs = len.abs();
            let kxy = self.push_param(
                format!("{stem}.k_xy"),
                Group::LinkElasticity,
                Quantity::Length,
                given.map_or(0.0, |b| b.k_xy),
                TCP_SCALE / (f_typ * (l_abs.powi(3) / 3.0 + l_abs * l_abs * l_char / 2.0)),
            );
            let kz = match collinear {
                Some(j) => {
                    self.notes.push(format!(
                        "beam {stem} lies along the rotary axis of joint '{}': its torsion is not separable from that joint's elasticity and is not modelled",
                        poly.joints[j].name
                    ));
                    None
                }
                None => Some(self.push_param(
                    format!("{stem}.k_z"),
                    Group::LinkElasticity,
                    Quantity::Length,
                    given.map_or(0.0, |b| b.k_z),
                    TCP_SCALE / (f_typ * l_char * l_char * l_abs),
                )),
            };
            statics.push(BeamStatic {
                link: l,
                half_mass: half,
            });
            found.push((stem, kxy, kz));
        }
        (statics, found)
    }

    /// The message for a `[[beams]]` entry that names no beam of the robot.
    fn unknown_beam(&self, found: &[BeamParams]) -> Option<String> {
        let poly = &self.polygon;
        let names: Vec<String> = found.iter().map(|f| f.0.clone()).collect();
        poly.beams
            .iter()
            .rfind(|b| !names.contains(&b.name))
            .map(|b| {
                format!(
                    "key 'beams': '{}' is not a beam of this robot (a translation of a loaded link at least beam_min_length = {} m long); beams: {}",
                    b.name,
                    poly.beam_min_length,
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                )
            })
    }
}

impl KinematicModel {
    /// The zero-offset parameter of joint `j` (0-based): `jN.theta` of a
    /// revolute joint, `jN.d` of a prismatic one.
    pub fn offset_parameter(&self, j: usize) -> Option<usize> {
        let name = match self.chain.joints.get(j)?.kind {
            crate::model::polygon::JointKind::Revolute => format!("j{}.theta", j + 1),
            crate::model::polygon::JointKind::Prismatic => format!("j{}.d", j + 1),
        };
        self.params.index_of(&name)
    }

    /// The robot frame in the measuring frame at parameters `p`:
    /// `base_pre · Tx Ty Tz Rz Ry Rx`.
    pub fn robot_frame(&self, p: &[f64]) -> Frame {
        let mut f = self.chain.base_pre;
        for e in &self.chain.elements[..self.chain.base_elements] {
            f.apply(e.kind, p[e.param]);
        }
        f
    }

    /// Per joint, its frame at `q = 0` in the robot frame right after its
    /// joint-variable element (`Rz(θ + q)` of a rotary joint, `Tz(q + d)` of a
    /// prismatic one): its z axis is the joint axis, and the joint moves the
    /// following links by `Rz(q)` (`Tz(q)`) in it. Geometric elements only.
    pub fn joint_frames_at_zero(&self, p: &[f64]) -> Vec<Frame> {
        let chain = &self.chain;
        let mut f = chain.base_post;
        let mut out = Vec::with_capacity(chain.dof());
        for e in &chain.elements[chain.base_elements..] {
            f.apply(e.kind, p[e.param]);
            if e.joint.is_some() {
                out.push(f);
            }
        }
        out
    }

    /// The polygon model of the robot at parameters `p`: joint axes and measured
    /// points at the zero position in the robot frame, and the robot frame as
    /// the base. By the product-of-exponentials form of a serial chain, the
    /// model generated from it has the same forward kinematics for every `q`.
    pub fn to_polygon(&self, p: &[f64]) -> Polygon {
        let robot = self.robot_frame(p);
        let rinv = robot.inverse();
        let q0 = vec![0.0; self.chain.dof()];
        let mut pf = crate::model::chain::PoseFrames::default();
        self.chain.frames_into(p, &q0, &mut pf);
        let mut poly = self.polygon.clone();
        for (j, f) in poly.joints.iter_mut().zip(&pf.joint_frames) {
            let local = rinv.compose(f);
            j.point = local.origin;
            j.direction = local.axis(Axis::Z);
        }
        poly.tools = self
            .chain
            .tools
            .iter()
            .enumerate()
            .map(|(k, t)| crate::model::polygon::PolyTool {
                name: t.name.clone(),
                point: rinv.transform_point(&self.chain.tool_position(&pf, p, k)),
            })
            .collect();
        poly.base = robot;
        // Gear and beam parameters as identified.
        for (j, g) in poly.joints.iter_mut().zip(&self.gear.joints) {
            j.gear.ratio = p[g.ratio];
            if let Some([c, s]) = g.eccentricity {
                j.gear.eccentricity = [p[c], p[s]];
            }
            j.gear.compliance = p[g.compliance];
            j.gear.backlash = p[g.backlash];
            j.gear.approach = p[g.approach];
        }
        for c in &mut poly.couplings {
            if let Some(&(_, k)) = self.gear.joints[c.joint]
                .couplings
                .iter()
                .find(|(m, _)| *m == c.motor)
            {
                c.value = p[k];
            }
        }
        poly.beams = self
            .beam_params
            .iter()
            .filter(|(a, b)| p[*a] != 0.0 || b.is_some_and(|b| p[b] != 0.0))
            .map(|&(a, b)| crate::model::polygon::BeamCompliance {
                name: self.params.params[a]
                    .name
                    .trim_end_matches(".k_xy")
                    .to_string(),
                k_xy: p[a],
                k_z: b.map_or(0.0, |b| p[b]),
            })
            .collect();
        poly
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::chain::PoseFrames;
    use crate::model::robot_toml::parse_toml;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use crate::test_support::{MIXED, RRP, SCARA, SIX_R, scara_masses, six_r_masses};

    /// An empty or invalid polygon is an error, not a panic.
    #[test]
    fn new_refuses_an_empty_polygon() {
        let e = KinematicModel::new(Polygon::default(), "x.toml").unwrap_err();
        assert!(e.to_string().starts_with("x.toml: "), "{e}");
    }

    #[test]
    fn mass_fixtures_parse_and_have_beams() {
        let m = KinematicModel::new(parse_toml(&six_r_masses(), "six.toml").unwrap(), "six.toml")
            .unwrap();
        assert!(!m.chain.beams.is_empty());
        assert_eq!(m.gear.joints[4].couplings.len(), 1);
        assert!(
            m.notes.iter().any(|n| n.contains("along the rotary axis")),
            "{:?}",
            m.notes
        );
        let s = KinematicModel::new(
            parse_toml(&scara_masses(), "scara.toml").unwrap(),
            "scara.toml",
        )
        .unwrap();
        assert!(
            s.gear.joints[2].eccentricity.is_some(),
            "prismatic with a lead"
        );
        assert_eq!(
            s.gear.joints[2].couplings,
            vec![(3, s.params.index_of("j3.coupling4").unwrap())]
        );
    }

    fn model(text: &str) -> KinematicModel {
        KinematicModel::from_polygon(parse_toml(text, "test.toml").unwrap())
    }

    #[test]
    fn forms_follow_the_axis_geometry() {
        let m = model(SIX_R);
        let forms: Vec<JointForm> = m.chain.joints.iter().map(|j| j.form).collect();
        assert_eq!(
            forms,
            vec![
                JointForm::A,
                JointForm::B,
                JointForm::A,
                JointForm::A,
                JointForm::A,
                JointForm::LastRevolute
            ]
        );
        let m = model(MIXED);
        let forms: Vec<JointForm> = m.chain.joints.iter().map(|j| j.form).collect();
        assert_eq!(
            forms,
            vec![
                JointForm::C,
                JointForm::B,
                JointForm::C,
                JointForm::A,
                JointForm::LastRevolute
            ]
        );
    }

    #[test]
    fn nominal_chain_reproduces_the_polygon() {
        for text in [SIX_R, MIXED, SCARA, RRP] {
            let m = model(text);
            let p = m.params.nominal();
            let q0 = vec![0.0; m.chain.dof()];
            let mut pf = PoseFrames::default();
            m.chain.frames_into(&p, &q0, &mut pf);
            for (j, f) in m.polygon.joints.iter().zip(&pf.joint_frames) {
                assert!((f.axis(Axis::Z) - j.direction).norm() < 1e-12, "{}", j.name);
                let off = j.point - f.origin;
                let perp = off - j.direction * off.dot(&j.direction);
                assert!(
                    perp.norm() < 1e-12,
                    "{} off its axis by {}",
                    j.name,
                    perp.norm()
                );
                if j.kind == crate::model::polygon::JointKind::Revolute {
                    assert!(
                        off.norm() < 1e-12,
                        "{}: frame at the physical point",
                        j.name
                    );
                }
            }
            for (k, t) in m.polygon.tools.iter().enumerate() {
                assert!((m.chain.tool_position(&pf, &p, k) - t.point).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn polygon_of_perturbed_parameters_regenerates_the_same_kinematics() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for text in [SIX_R, MIXED, SCARA, RRP] {
            let mut m = model(text);
            m.chain.base_pre = Frame::from_xyz_rpy([2.0, -1.0, 0.3], [0.1, 0.2, 0.6]);
            let mut p = m.params.nominal();
            for (i, v) in p.iter_mut().enumerate() {
                let s = match m.params.params[i].quantity {
                    Quantity::Length => 1e-3,
                    Quantity::Angle => 1e-3,
                };
                *v += rng.random_range(-s..s);
            }
            let poly = m.to_polygon(&p);
            let m2 = KinematicModel::from_polygon(poly);
            let p2 = m2.params.nominal();
            for _ in 0..20 {
                let q: Vec<f64> = (0..m.chain.dof())
                    .map(|_| rng.random_range(-2.0..2.0))
                    .collect();
                for k in 0..m.chain.tools.len() {
                    let a = m.chain.point(&p, &q, k);
                    let b = m2.chain.point(&p2, &q, k);
                    assert!((a - b).norm() < 1e-12, "{} vs {}", a, b);
                }
            }
        }
    }
}
