//! The `TrueRobot` sampler: from a nominal description and tolerance
//! distributions, the true geometry, gears, elasticity, backlash, friction and
//! masses of one robot. Seeded per (seed, robot, purpose): see [`crate::seeds`].

use crate::model::polygon::{JointKind, Polygon};
use crate::seeds;
use crate::truth::sim::{LinkFlex, SimBody, SimJoint, SimSpec, TrueGear};
use nalgebra::{Point3, Rotation3, Vector3};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, Normal};

/// Tolerance distributions (standard deviations unless said otherwise).
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerances {
    /// Axis positions and tool points, per coordinate (m).
    pub length: f64,
    /// Axis directions, per axis of a small rotation (rad).
    pub angle: f64,
    /// Joint zero offsets (rad; m for prismatic joints: `length`).
    pub offset: f64,
    /// Transmission ratios and couplings, relative.
    pub ratio: f64,
    /// One wrong transmission coefficient: (joint index, relative error).
    pub wrong_ratio: Option<(usize, f64)>,
    /// Eccentricity coefficients (rad; m for screws: `length`).
    pub eccentricity: f64,
    /// Coefficients of the 2nd to [`HIGHEST_HARMONIC`]th harmonics of each
    /// revolute joint's transmission error (rad, σ of each cos and sin
    /// term; 0: none): what no model code fits.
    pub harmonics: f64,
    /// Stiffness, relative to nominal.
    pub stiffness: f64,
    /// Per joint, the true robots' mean stiffness (N·m/rad, N/m) where it
    /// is not the description's (0: the description's, rigid without one):
    /// what the gears have, which the controller's description need not
    /// know (`truth.joint_stiffness`).
    pub joint_stiffness: Vec<f64>,
    /// Backlash half width: uniform in `[0, backlash]` (rad; m for screws: 0.1 × length).
    pub backlash: f64,
    /// Kinetic friction per joint as a fraction of its typical gravity load;
    /// the static friction is `static_ratio` times it.
    pub friction: Vec<f64>,
    /// Static over kinetic friction.
    pub static_ratio: f64,
    /// Link masses, relative.
    pub mass: f64,
    /// Centres of gravity, per coordinate (m).
    pub cog: f64,
    /// Bending rigidity `EI` (N·m²) of the link each joint moves, 0 for a rigid
    /// link; the torsion rigidity is `EI / 1.3` (a solid section, ν = 0.3).
    /// The link runs from its joint's axis point to the next one's (to the
    /// first measured point for the last link).
    pub link_ei: Vec<f64>,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            length: 0.2e-3,
            angle: 0.02f64.to_radians(),
            offset: 0.02f64.to_radians(),
            ratio: 1e-4,
            wrong_ratio: None,
            eccentricity: 0.005f64.to_radians(),
            harmonics: 0.0,
            stiffness: 0.1,
            joint_stiffness: Vec::new(),
            backlash: (1.0f64 / 60.0).to_radians(),
            friction: Vec::new(),
            static_ratio: 1.5,
            mass: 0.05,
            cog: 5e-3,
            link_ei: Vec::new(),
        }
    }
}

/// The highest harmonic of the transmission error the truth draws
/// (`Tolerances::harmonics`: orders 2 to this).
pub const HIGHEST_HARMONIC: usize = 4;

/// One true robot.
#[derive(Debug, Clone, PartialEq)]
pub struct TrueRobot {
    /// True geometry and masses as a polygon model (for reference and tests;
    /// the simulator is built from `spec`).
    pub polygon: Polygon,
    /// What the simulator needs.
    pub spec: SimSpec,
}

/// Simulation settings that are not part of the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSettings {
    /// Time step (s).
    pub dt: f64,
    /// Settled below this joint speed.
    pub settle_speed: f64,
    /// Step cap per settle.
    pub max_steps: usize,
    /// Switch from time stepping to the static equilibrium below this speed
    /// (0: time stepping only; `SimSpec::static_below`).
    pub static_below: f64,
}

/// The static settle's threshold of a truth without stick-slip: any speed
/// the moves reach, so the settle is the static equilibrium right after the
/// move (exact: the settled state of a frictionless truth does not depend
/// on the path; docs/DESIGN.md §4.1).
pub const STATIC_RIGHT_AFTER_MOVE: f64 = 1e9;

/// The static settle's threshold of a truth with stick-slip: time stepping
/// through the ringing after the move until every speed is below 1 mrad/s
/// (where a coasting joint sticks decides where it stays), then the static
/// equilibrium with those friction states (the SCARA's rule, validated with
/// `settle_check`; docs/DESIGN.md §4.1).
pub const STATIC_AFTER_RINGING: f64 = 1e-3;

impl SimSettings {
    /// The validated defaults for a truth with or without stick-slip
    /// (`friction`): dt 10 ms, settled below 1e-9 for 5 steps, at most
    /// 20 000 steps, and the static settle [`STATIC_RIGHT_AFTER_MOVE`]
    /// without friction, [`STATIC_AFTER_RINGING`] with it.
    pub fn for_truth(friction: bool) -> SimSettings {
        SimSettings {
            static_below: if friction {
                STATIC_AFTER_RINGING
            } else {
                STATIC_RIGHT_AFTER_MOVE
            },
            ..SimSettings::default()
        }
    }
}

impl Default for SimSettings {
    /// The defaults of a truth without stick-slip ([`SimSettings::for_truth`]).
    fn default() -> Self {
        SimSettings {
            dt: 0.01,
            settle_speed: 1e-9,
            max_steps: 20_000,
            static_below: STATIC_RIGHT_AFTER_MOVE,
        }
    }
}

/// The default seconds per move (cosine profile in motor space): faster
/// than a real robot's, validated against slower moves on the bundled
/// scenarios (docs/DESIGN.md §4.1).
pub const DEFAULT_MOVE_TIME: f64 = 0.2;

fn gauss(rng: &mut impl Rng, s: f64) -> f64 {
    if s > 0.0 {
        Normal::new(0.0, s).map(|n| n.sample(rng)).unwrap_or(0.0)
    } else {
        0.0
    }
}

/// Draws robot `robot` of a run with seed `seed`: geometry from the stream
/// `truth.geometry`, gear from `truth.gear`, masses from `truth.mass`.
pub fn sample(
    nominal: &Polygon,
    tol: &Tolerances,
    settings: &SimSettings,
    seed: u64,
    robot: u64,
) -> TrueRobot {
    let mut t = nominal.clone();
    perturb_geometry(&mut t, tol, &mut seeds::rng(seed, robot, "truth.geometry"));
    let mut gear_rng = seeds::rng(seed, robot, "truth.gear");
    let mut gear = true_gear(nominal, tol, &mut gear_rng);
    if tol.harmonics > 0.0 {
        gear.harmonics = harmonics(
            nominal,
            tol,
            &mut seeds::rng(seed, robot, "truth.harmonics"),
        );
    }
    let n = t.joints.len();
    let prism = |i: usize| nominal.joints[i].kind == JointKind::Prismatic;
    let backlash: Vec<f64> = (0..n)
        .map(|i| {
            gear_rng.random_range(0.0..1.0)
                * if prism(i) {
                    0.1 * tol.length
                } else {
                    tol.backlash
                }
        })
        .collect();
    let stiffness: Vec<f64> = nominal
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let k = match tol.joint_stiffness.get(i) {
                Some(k) if *k > 0.0 => *k,
                _ if j.gear.compliance > 0.0 => 1.0 / j.gear.compliance,
                _ => 1e8,
            };
            k * (1.0 + gauss(&mut gear_rng, tol.stiffness)).max(0.2)
        })
        .collect();
    perturb_masses(&mut t, tol, &mut seeds::rng(seed, robot, "truth.mass"));
    let bodies = sim_bodies(&t);
    let friction = friction_levels(&t, &bodies, tol);
    let joints = (0..n)
        .map(|i| SimJoint {
            kind: t.joints[i].kind,
            point: t.joints[i].point,
            direction: t.joints[i].direction,
            stiffness: stiffness[i],
            backlash: backlash[i],
            static_friction: friction[i].0,
            kinetic_friction: friction[i].1,
        })
        .collect();
    let spec = SimSpec {
        flex: link_flex(&t, tol),
        gear,
        joints,
        bodies,
        tools: t.tools.iter().map(|p| p.point).collect(),
        gravity: t.gravity,
        dt: settings.dt,
        settle_speed: settings.settle_speed,
        max_steps: settings.max_steps,
        static_below: settings.static_below,
    };
    TrueRobot { polygon: t, spec }
}

/// Axis positions and directions, and the measured points, as machined
/// and assembled.
fn perturb_geometry(t: &mut Polygon, tol: &Tolerances, geo: &mut impl Rng) {
    for j in &mut t.joints {
        for c in 0..3 {
            j.point[c] += gauss(geo, tol.length);
        }
        let r = Rotation3::from_scaled_axis(Vector3::new(
            gauss(geo, tol.angle),
            gauss(geo, tol.angle),
            gauss(geo, tol.angle),
        ));
        j.direction = (r * j.direction).normalize();
    }
    for tp in &mut t.tools {
        for c in 0..3 {
            tp.point[c] += gauss(geo, tol.length);
        }
    }
}

/// The true gear matrix, zero offsets and eccentricity.
fn true_gear(nominal: &Polygon, tol: &Tolerances, gear_rng: &mut impl Rng) -> TrueGear {
    let n = nominal.joints.len();
    let mut c = vec![vec![0.0; n]; n];
    for (i, j) in nominal.joints.iter().enumerate() {
        c[i][i] = j.gear.ratio * (1.0 + gauss(gear_rng, tol.ratio));
    }
    for cp in &nominal.couplings {
        c[cp.joint][cp.motor] = cp.value * (1.0 + gauss(gear_rng, tol.ratio));
    }
    if let Some((j, e)) = tol.wrong_ratio
        && j < n
    {
        c[j][j] *= 1.0 + e;
    }
    let prism = |i: usize| nominal.joints[i].kind == JointKind::Prismatic;
    let offset: Vec<f64> = (0..n)
        .map(|i| gauss(gear_rng, if prism(i) { tol.length } else { tol.offset }))
        .collect();
    let eccentricity: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let s = if prism(i) {
                if nominal.joints[i].gear.lead.is_some() {
                    tol.length * 0.05
                } else {
                    0.0
                }
            } else {
                tol.eccentricity
            };
            [gauss(gear_rng, s), gauss(gear_rng, s)]
        })
        .collect();
    TrueGear {
        c,
        offset,
        eccentricity,
        lead: nominal.joints.iter().map(|j| j.gear.lead).collect(),
        harmonics: vec![Vec::new(); n],
    }
}

/// The higher harmonics of the revolute joints' transmission error, from
/// their own stream (a truth without them draws nothing: the other streams,
/// and the tables, stay as they were).
fn harmonics(nominal: &Polygon, tol: &Tolerances, rng: &mut impl Rng) -> Vec<Vec<[f64; 2]>> {
    nominal
        .joints
        .iter()
        .map(|j| {
            if tol.harmonics > 0.0 && j.kind == JointKind::Revolute {
                (2..=HIGHEST_HARMONIC)
                    .map(|_| [gauss(rng, tol.harmonics), gauss(rng, tol.harmonics)])
                    .collect()
            } else {
                Vec::new()
            }
        })
        .collect()
}

/// Link masses and centres of gravity.
fn perturb_masses(t: &mut Polygon, tol: &Tolerances, mass_rng: &mut impl Rng) {
    for j in &mut t.joints {
        if let Some(b) = &mut j.body {
            b.mass *= (1.0 + gauss(mass_rng, tol.mass)).max(0.1);
            for k in 0..3 {
                b.cog[k] += gauss(mass_rng, tol.cog);
            }
        }
    }
}

/// Bodies for the simulator: the payload merged into the last one.
fn sim_bodies(t: &Polygon) -> Vec<SimBody> {
    let mut bodies: Vec<SimBody> = t
        .joints
        .iter()
        .map(|j| match j.body {
            Some(b) => SimBody {
                mass: b.mass,
                cog: b.cog,
                inertia: inertia_of(b.mass, &b.inertia),
            },
            None => SimBody {
                mass: 0.01,
                cog: j.point,
                inertia: Vector3::repeat(1e-5),
            },
        })
        .collect();
    if let (Some(p), Some(last)) = (t.payload, bodies.last_mut()) {
        let m = last.mass + p.mass;
        let cog = Point3::from((last.cog.coords * last.mass + p.cog.coords * p.mass) / m);
        let shift = |mm: f64, c: &Point3<f64>| {
            let d = c - cog;
            Vector3::new(
                d.y * d.y + d.z * d.z,
                d.x * d.x + d.z * d.z,
                d.x * d.x + d.y * d.y,
            ) * mm
        };
        last.inertia = last.inertia
            + inertia_of(p.mass, &p.inertia)
            + shift(last.mass, &last.cog)
            + shift(p.mass, &p.cog);
        last.mass = m;
        last.cog = cog;
    }
    bodies
}

/// Static and kinetic friction per joint: the tolerances' fractions of the
/// joint's typical gravity load `Σ m g ‖c − o‖` over the bodies it carries
/// at the zero position (`Σ m g` for a prismatic joint).
fn friction_levels(t: &Polygon, bodies: &[SimBody], tol: &Tolerances) -> Vec<(f64, f64)> {
    let n = t.joints.len();
    let prism = |i: usize| t.joints[i].kind == JointKind::Prismatic;
    let g = t.gravity.norm();
    (0..n)
        .map(|i| {
            let f = tol.friction.get(i).copied().unwrap_or(0.0);
            if f <= 0.0 {
                return (0.0, 0.0);
            }
            let load: f64 = bodies[i..]
                .iter()
                .map(|b| {
                    if prism(i) {
                        b.mass * g
                    } else {
                        b.mass * g * (b.cog - t.joints[i].point).norm()
                    }
                })
                .sum();
            (f * load * tol.static_ratio, f * load)
        })
        .collect()
}

/// The compliant links: a hinge at the middle of each link with a bending
/// rigidity, from its joint's point to the next one's (the first measured
/// point for the last link).
fn link_flex(t: &Polygon, tol: &Tolerances) -> Vec<Option<LinkFlex>> {
    let n = t.joints.len();
    (0..n)
        .map(|i| {
            let ei = tol.link_ei.get(i).copied().unwrap_or(0.0);
            let end = if i + 1 < n {
                Some(t.joints[i + 1].point)
            } else {
                t.tools.first().map(|p| p.point)
            };
            match end {
                Some(e) if ei > 0.0 && (e - t.joints[i].point).norm() > 1e-3 => {
                    Some(LinkFlex::beam(t.joints[i].point, e, ei, ei / 1.3))
                }
                _ => None,
            }
        })
        .collect()
}

/// Principal inertia from a description's `[ixx, iyy, izz, …]`, or a compact
/// body's (a 0.1 m radius sphere) when none is given.
fn inertia_of(mass: f64, i: &[f64; 6]) -> Vector3<f64> {
    if i[..3].iter().any(|v| *v > 0.0) {
        Vector3::new(i[0], i[1], i[2])
    } else {
        Vector3::repeat(0.4 * mass * 0.01)
    }
}
