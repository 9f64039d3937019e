//! `bench simulate`: measurements of one simulated true robot in the
//! `bench calibrate` CSV format, from a minimal scenario file (the bench's
//! full scenario schema extends it).
//!
//! ```toml
//! robot = "robots/six_axis.toml"   # nominal description, relative to this file
//! seed = 1991
//! robot_index = 0                  # which Monte-Carlo robot of the seed
//! [truth]                          # tolerances (all optional)
//! length_mm = 0.2                  # axis positions, tool points (σ per coordinate)
//! angle_deg = 0.02                 # axis directions (σ)
//! offset_deg = 0.02                # joint zero offsets (σ)
//! ratio = 1e-4                     # transmission and coupling (relative σ)
//! wrong_ratio = { joint = "a2", relative = 1e-3 }   # one wrong transmission coefficient
//! eccentricity_deg = 0.005
//! stiffness = 0.1                  # relative σ
//! backlash_arcmin = 1.0            # uniform in [0, value]
//! friction = { a2 = 0.02 }         # kinetic friction, fraction of the joint's typical load
//! static_ratio = 1.5
//! mass = 0.05                      # relative σ
//! cog_mm = 5.0
//! link_ei = { a2 = 2e7 }           # bending rigidity EI (N·m²) of the link a joint moves: lumped compliance
//! [simulation]
//! dt = 0.001                       # s
//! settle_speed = 1e-10             # rad/s or m/s
//! max_steps = 100000
//! static_below = 0.0               # rad/s: below it, finish the settle by the static equilibrium (0: off)
//! move_time = 1.0                  # s per move
//! encoder_resolution = 0.0         # encoder quantum in joint units (0: none)
//! [measurement]
//! sigma_arcsec = 0.5               # angle noise per reading
//! setup_error_mm = 0.02            # station survey error (σ per coordinate)
//! setup_error_arcsec = 1.0         # station orientation error (σ)
//! link_radius = 0.12               # links as capsules blocking the sight lines (m), where the
//!                                  # description gives no `body.radius`
//! base = { xyz = [0, 0, 0], rpy_deg = [0, 0, 0] }   # robot base in the measuring frame
//! [[measurement.stations]]
//! position = [4.0, -3.0, 1.5]      # m, measuring frame
//! yaw_deg = 140.0                  # direction of the horizontal circle's zero
//! # or, instead of the stations, a laser tracker (angles with sigma_arcsec):
//! # tracker = { position = [4.0, 0.0, 1.0], yaw_deg = 180.0, sigma_distance_mm = 0.01 }
//! ```

use crate::error::{Error, Result};
use crate::measure::theodolite::{Station, TheodoliteSystem};
use crate::measure::tracker::LaserTracker;
use crate::measure::{Capsule, blocked};
use crate::model::describe::{load_robot, toml_error};
use crate::model::polygon::Polygon;
use crate::model::transform::Frame;
use crate::seeds;
use crate::truth::sampler::{SimSettings, Tolerances, TrueRobot, sample};
use crate::truth::sim::SimRobot;
use nalgebra::{DMatrix, DVector, Point3, Rotation3};
use rand_distr::{Distribution, Normal};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// A wrong transmission coefficient.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WrongRatio {
    /// Joint name.
    pub joint: String,
    /// Relative error of its coefficient.
    pub relative: f64,
}

/// `[truth]` of a scenario.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TruthToml {
    length_mm: Option<f64>,
    angle_deg: Option<f64>,
    offset_deg: Option<f64>,
    ratio: Option<f64>,
    wrong_ratio: Option<WrongRatio>,
    eccentricity_deg: Option<f64>,
    stiffness: Option<f64>,
    backlash_arcmin: Option<f64>,
    #[serde(default)]
    friction: BTreeMap<String, f64>,
    static_ratio: Option<f64>,
    mass: Option<f64>,
    cog_mm: Option<f64>,
    #[serde(default)]
    link_ei: BTreeMap<String, f64>,
}

/// `[simulation]` of a scenario.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SimulationToml {
    dt: Option<f64>,
    settle_speed: Option<f64>,
    max_steps: Option<usize>,
    static_below: Option<f64>,
    move_time: Option<f64>,
    encoder_resolution: Option<f64>,
}

/// A theodolite station of a scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StationToml {
    pub(crate) position: [f64; 3],
    #[serde(default)]
    pub(crate) yaw_deg: f64,
}

/// The robot base in the measuring frame.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseToml {
    xyz: [f64; 3],
    #[serde(default)]
    rpy_deg: [f64; 3],
}

/// `[measurement]` of a scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementToml {
    pub(crate) sigma_arcsec: f64,
    #[serde(default)]
    pub(crate) setup_error_mm: f64,
    #[serde(default)]
    pub(crate) setup_error_arcsec: f64,
    pub(crate) link_radius: Option<f64>,
    pub(crate) base: Option<BaseToml>,
    #[serde(default)]
    pub(crate) stations: Vec<StationToml>,
    /// A laser tracker instead of the theodolites.
    pub(crate) tracker: Option<TrackerToml>,
}

/// A laser tracker of a scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackerToml {
    pub(crate) position: [f64; 3],
    #[serde(default)]
    pub(crate) yaw_deg: f64,
    pub(crate) sigma_distance_mm: f64,
}

/// A minimal simulation scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationScenario {
    robot: PathBuf,
    seed: u64,
    #[serde(default)]
    robot_index: u64,
    #[serde(default)]
    truth: TruthToml,
    #[serde(default)]
    simulation: SimulationToml,
    measurement: MeasurementToml,
}

/// A loaded scenario: nominal robot, truth distribution, measuring system.
pub struct Loaded {
    /// The nominal description.
    pub nominal: Polygon,
    /// The run's seed.
    pub seed: u64,
    /// Which Monte-Carlo robot `bench simulate` draws.
    pub robot_index: u64,
    /// The measuring system.
    pub measurement: MeasurementToml,
    /// Tolerances.
    pub tolerances: Tolerances,
    /// Simulation settings.
    pub settings: SimSettings,
    /// Seconds per move.
    pub move_time: f64,
    /// Encoder quantum (joint units per count), 0 for none.
    pub encoder_resolution: f64,
}

/// A finite number ≥ 0, or an error naming the file and key.
pub fn positive(file: &str, key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(Error::description(
            file,
            format!("key '{key}': must be a finite number ≥ 0, got {v}"),
        ))
    }
}

impl Loaded {
    /// The scenario's seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }
}

/// The parts a simulation scenario and a bench scenario share.
pub struct Parts<'a> {
    /// The scenario file (for messages) and its directory (for relative paths).
    pub file: &'a Path,
    /// Nominal description, relative to the scenario's directory.
    pub robot: &'a Path,
    /// Seed.
    pub seed: u64,
    /// Robot index (`bench simulate`).
    pub robot_index: u64,
    /// `[truth]`.
    pub truth: &'a TruthToml,
    /// `[simulation]`.
    pub simulation: &'a SimulationToml,
    /// `[measurement]`.
    pub measurement: &'a MeasurementToml,
}

/// Reads and validates a scenario file.
pub fn load(path: &Path) -> Result<Loaded> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(&file, e))?;
    let scenario: SimulationScenario =
        toml::from_str(&text).map_err(|e| toml_error(&text, &file, &e))?;
    load_parts(&Parts {
        file: path,
        robot: &scenario.robot,
        seed: scenario.seed,
        robot_index: scenario.robot_index,
        truth: &scenario.truth,
        simulation: &scenario.simulation,
        measurement: &scenario.measurement,
    })
}

/// Validates the shared parts of a scenario (the nominal robot is read here).
pub fn load_parts(parts: &Parts<'_>) -> Result<Loaded> {
    let file = parts.file.display().to_string();
    let robot_path = parts
        .file
        .parent()
        .unwrap_or(Path::new("."))
        .join(parts.robot);
    let nominal = load_robot(&robot_path, None, None)?;
    let t = parts.truth;
    let d = Tolerances::default();
    let joint = |name: &str, key: &str| {
        nominal.joint_index(name).ok_or_else(|| {
            Error::description(&file, format!("key '{key}': unknown joint '{name}'"))
        })
    };
    let mut friction = vec![0.0; nominal.joints.len()];
    for (name, f) in &t.friction {
        friction[joint(name, "truth.friction")?] = positive(&file, "truth.friction", *f)?;
    }
    let mut link_ei = vec![0.0; nominal.joints.len()];
    for (name, v) in &t.link_ei {
        link_ei[joint(name, "truth.link_ei")?] = positive(&file, "truth.link_ei", *v)?;
    }
    let tolerances = Tolerances {
        link_ei,
        length: positive(
            &file,
            "truth.length_mm",
            t.length_mm.map_or(d.length, |v| v * 1e-3),
        )?,
        angle: positive(
            &file,
            "truth.angle_deg",
            t.angle_deg.map_or(d.angle, f64::to_radians),
        )?,
        offset: positive(
            &file,
            "truth.offset_deg",
            t.offset_deg.map_or(d.offset, f64::to_radians),
        )?,
        ratio: positive(&file, "truth.ratio", t.ratio.unwrap_or(d.ratio))?,
        wrong_ratio: match &t.wrong_ratio {
            Some(w) => Some((joint(&w.joint, "truth.wrong_ratio.joint")?, w.relative)),
            None => None,
        },
        eccentricity: positive(
            &file,
            "truth.eccentricity_deg",
            t.eccentricity_deg.map_or(d.eccentricity, f64::to_radians),
        )?,
        stiffness: positive(&file, "truth.stiffness", t.stiffness.unwrap_or(d.stiffness))?,
        backlash: positive(
            &file,
            "truth.backlash_arcmin",
            t.backlash_arcmin
                .map_or(d.backlash, |v| (v / 60.0).to_radians()),
        )?,
        friction,
        static_ratio: positive(
            &file,
            "truth.static_ratio",
            t.static_ratio.unwrap_or(d.static_ratio),
        )?,
        mass: positive(&file, "truth.mass", t.mass.unwrap_or(d.mass))?,
        cog: positive(&file, "truth.cog_mm", t.cog_mm.map_or(d.cog, |v| v * 1e-3))?,
    };
    let s = parts.simulation;
    let ds = SimSettings::default();
    let settings = SimSettings {
        dt: positive(&file, "simulation.dt", s.dt.unwrap_or(ds.dt))?,
        settle_speed: match s.settle_speed.unwrap_or(ds.settle_speed) {
            // 0 would never be reached: every pose would run to max_steps.
            v if v.is_finite() && v > 0.0 => v,
            v => {
                return Err(Error::description(
                    &file,
                    format!("key 'simulation.settle_speed': must be a finite number > 0, got {v}"),
                ));
            }
        },
        max_steps: match s.max_steps.unwrap_or(ds.max_steps) {
            0 => {
                return Err(Error::description(
                    &file,
                    "key 'simulation.max_steps': at least 1 step",
                ));
            }
            v => v,
        },
        static_below: match s.static_below {
            Some(v) if !(v.is_finite() && v >= 0.0) => {
                return Err(Error::description(
                    &file,
                    format!(
                        "simulation.static_below: must be ≥ 0 (0: time stepping only), got {v}"
                    ),
                ));
            }
            Some(v) => v,
            None => ds.static_below,
        },
    };
    if settings.dt <= 0.0 || settings.dt > 0.01 {
        return Err(Error::description(
            &file,
            "key 'simulation.dt': must be in (0, 0.01] s",
        ));
    }
    let move_time = positive(&file, "simulation.move_time", s.move_time.unwrap_or(1.0))?;
    let m = parts.measurement;
    positive(&file, "measurement.sigma_arcsec", m.sigma_arcsec)?;
    match (&m.tracker, m.stations.len()) {
        (Some(t), 0) => {
            positive(
                &file,
                "measurement.tracker.sigma_distance_mm",
                t.sigma_distance_mm,
            )?;
        }
        (Some(_), _) => {
            return Err(Error::description(
                &file,
                "keys 'measurement.tracker' and 'measurement.stations': give one measuring system",
            ));
        }
        (None, s) if s < 2 => {
            return Err(Error::description(
                &file,
                "key 'measurement.stations': at least two theodolite stations are needed",
            ));
        }
        _ => {}
    }
    let encoder_resolution = positive(
        &file,
        "simulation.encoder_resolution",
        s.encoder_resolution.unwrap_or(0.0),
    )?;
    Ok(Loaded {
        nominal,
        seed: parts.seed,
        robot_index: parts.robot_index,
        measurement: m.clone(),
        tolerances,
        settings,
        move_time,
        encoder_resolution,
    })
}

/// The theodolite system of a scenario for robot `robot`'s campaign, with the
/// set-up error drawn once per campaign.
pub fn theodolites(l: &Loaded, robot: u64) -> TheodoliteSystem {
    let m = &l.measurement;
    let mut rng = seeds::rng(l.seed, robot, "measure.setup");
    let nl = Normal::new(0.0, (m.setup_error_mm * 1e-3).max(1e-300)).ok();
    let na = Normal::new(
        0.0,
        (m.setup_error_arcsec / 3600.0).to_radians().max(1e-300),
    )
    .ok();
    let stations = m
        .stations
        .iter()
        .map(|s| {
            let rot = *Rotation3::from_euler_angles(0.0, 0.0, s.yaw_deg.to_radians()).matrix();
            let p = Point3::from(s.position);
            let mut dl = || nl.map_or(0.0, |n| n.sample(&mut rng));
            let err_p = nalgebra::Vector3::new(dl(), dl(), dl());
            let mut da = || na.map_or(0.0, |n| n.sample(&mut rng));
            let err_r = Rotation3::from_scaled_axis(nalgebra::Vector3::new(da(), da(), da()));
            Station {
                position: p + err_p,
                rotation: err_r.matrix() * rot,
                surveyed_position: p,
                surveyed_rotation: rot,
            }
        })
        .collect();
    TheodoliteSystem {
        stations,
        sigma_angle: (m.sigma_arcsec / 3600.0).to_radians(),
    }
}

/// One measuring campaign of one robot: the instrument (with its set-up
/// error), the robot's base in the measuring frame and the link radii that
/// block the sight lines.
pub struct Campaign {
    /// The theodolites (unused with a tracker).
    pub system: TheodoliteSystem,
    /// The laser tracker, if the scenario measures with one.
    pub tracker: Option<LaserTracker>,
    /// Robot base in the measuring frame.
    pub base: Frame,
    /// Capsule radius per link (m).
    pub radii: Vec<f64>,
}

impl Campaign {
    /// The campaign of robot `robot`.
    pub fn new(l: &Loaded, robot: u64) -> Campaign {
        let m = &l.measurement;
        let radius = m.link_radius.unwrap_or(0.1);
        Campaign {
            system: theodolites(l, robot),
            tracker: m.tracker.as_ref().map(|t| LaserTracker {
                position: Point3::from(t.position),
                rotation: *Rotation3::from_euler_angles(0.0, 0.0, t.yaw_deg.to_radians()).matrix(),
                sigma_distance: t.sigma_distance_mm * 1e-3,
                sigma_angle: (m.sigma_arcsec / 3600.0).to_radians(),
            }),
            base: m
                .base
                .as_ref()
                .map(|b| Frame::from_xyz_rpy(b.xyz, b.rpy_deg.map(f64::to_radians)))
                .unwrap_or_default(),
            radii: l
                .nominal
                .joints
                .iter()
                .map(|j| j.body.and_then(|b| b.radius).unwrap_or(radius))
                .collect(),
        }
    }

    /// Measures the settled robot's points (robot frame → measuring frame),
    /// the links (capsules between the true joint axis points) blocking the
    /// sight lines; `None` for a point not measured.
    pub fn measure(
        &self,
        sim: &SimRobot,
        tools: &[Point3<f64>],
        rng: &mut impl rand::Rng,
    ) -> Vec<Option<Point3<f64>>> {
        self.measure_points(&sim.link_points(), tools, rng)
    }

    /// [`Campaign::measure`] from a stored state: the true joint axis points
    /// `links` and measured points `tools` (robot frame), so one simulated
    /// pose can be measured by several instruments.
    pub fn measure_points(
        &self,
        links: &[Point3<f64>],
        tools: &[Point3<f64>],
        rng: &mut impl rand::Rng,
    ) -> Vec<Option<Point3<f64>>> {
        let obstacles: Vec<Capsule> = links
            .windows(2)
            .enumerate()
            .map(|(i, w)| Capsule {
                a: self.base.transform_point(&w[0]),
                b: self.base.transform_point(&w[1]),
                radius: self.radii[i],
            })
            .collect();
        tools
            .iter()
            .map(|x| {
                let x = self.base.transform_point(x);
                match &self.tracker {
                    Some(t) => t.measure(&x, &obstacles, rng),
                    None => self.system.measure(&x, &obstacles, rng),
                }
            })
            .collect()
    }

    /// Stations (surveyed poses) with a free line of sight to `x`, given in
    /// the robot frame with obstacles in the robot frame: the planner's view.
    pub fn seen_by(&self, x: &Point3<f64>, obstacles: &[Capsule]) -> Vec<usize> {
        let xw = self.base.transform_point(x);
        let obs: Vec<Capsule> = obstacles
            .iter()
            .map(|c| Capsule {
                a: self.base.transform_point(&c.a),
                b: self.base.transform_point(&c.b),
                radius: c.radius,
            })
            .collect();
        match &self.tracker {
            Some(t) => {
                if blocked(&t.position, &xw, &obs) {
                    vec![]
                } else {
                    vec![0]
                }
            }
            None => self
                .system
                .stations
                .iter()
                .enumerate()
                .filter(|(_, s)| !blocked(&s.surveyed_position, &xw, &obs))
                .map(|(i, _)| i)
                .collect(),
        }
    }

    /// Whether the instrument would measure `x` (robot frame): two stations,
    /// or the tracker.
    pub fn visible(&self, x: &Point3<f64>, obstacles: &[Capsule]) -> bool {
        let need = if self.tracker.is_some() { 1 } else { 2 };
        self.seen_by(x, obstacles).len() >= need
    }
}

/// Motor encoder values the controller commands for joint targets `q`
/// (`h = C⁻¹ q` with the nominal gear), in whole encoder counts when the
/// scenario gives a resolution.
pub fn command(
    l: &Loaded,
    lu: &nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    q: &[f64],
) -> Result<Vec<f64>> {
    let mut h = lu
        .solve(&DVector::from_column_slice(q))
        .ok_or_else(|| Error::Simulation("the nominal gear matrix is singular".into()))?;
    quantise(l, h.as_mut_slice());
    Ok(h.as_slice().to_vec())
}

/// Rounds motor values to whole encoder counts (the servo holds counts).
pub fn quantise(l: &Loaded, h: &mut [f64]) {
    if l.encoder_resolution > 0.0 {
        for v in h {
            *v = (*v / l.encoder_resolution).round() * l.encoder_resolution;
        }
    }
}

/// The LU factors of the nominal gear matrix `C` (`q = C h`).
pub fn nominal_gear(nominal: &Polygon) -> nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn> {
    let n = nominal.joints.len();
    let mut c = DMatrix::<f64>::zeros(n, n);
    for (i, j) in nominal.joints.iter().enumerate() {
        c[(i, i)] = j.gear.ratio;
    }
    for cp in &nominal.couplings {
        c[(cp.joint, cp.motor)] = cp.value;
    }
    c.lu()
}

/// Simulated measurements: the CSV text, and the number of poses that failed
/// (diverged, did not settle, or not measured by two stations).
pub struct Simulated {
    /// `bench calibrate` CSV.
    pub csv: String,
    /// Poses written.
    pub poses: usize,
    /// Poses dropped, with the reason.
    pub dropped: Vec<String>,
}

/// Simulates `poses` identification and `verif` verification poses (random
/// within the joint limits) of robot `robot_index` of the scenario.
pub fn simulate(l: &Loaded, poses: usize, verif: usize) -> Result<Simulated> {
    let robot = l.robot_index;
    let truth: TrueRobot = sample(&l.nominal, &l.tolerances, &l.settings, l.seed, robot);
    let mut sim = SimRobot::new(truth.spec.clone())?;
    let campaign = Campaign::new(l, robot);
    let lu = nominal_gear(&l.nominal);
    let mut pose_rng = seeds::rng(l.seed, robot, "poses");
    let mut noise_rng = seeds::rng(l.seed, robot, "measure.noise");
    let k = truth.spec.tools.len();
    let mut csv = String::new();
    for j in &l.nominal.joints {
        let _ = write!(csv, "{},", j.name);
    }
    for t in 1..=k {
        let _ = write!(csv, "x{t},y{t},z{t},");
    }
    csv.push_str("split\n");
    let mut written = 0;
    let mut dropped = Vec::new();
    for p in 0..poses + verif {
        let q = crate::plan::candidates::random_configuration(
            l.nominal.joints.iter().map(|j| j.limits),
            &mut pose_rng,
        );
        let h = command(l, &lu, &q)?;
        let settled = match sim.move_and_settle(&h, l.move_time) {
            Ok(s) => s,
            Err(e) => {
                dropped.push(format!("pose {}: {e}", p + 1));
                continue;
            }
        };
        let measured = campaign.measure(&sim, &settled.tools, &mut noise_rng);
        if measured.iter().all(|m| m.is_none()) {
            dropped.push(format!(
                "pose {}: no point measured (hidden from the instrument)",
                p + 1
            ));
            continue;
        }
        for v in &h {
            let _ = write!(csv, "{v:.12},");
        }
        for m in &measured {
            match m {
                Some(x) => {
                    let _ = write!(csv, "{:.9},{:.9},{:.9},", x.x, x.y, x.z);
                }
                None => csv.push_str(",,,"),
            }
        }
        csv.push_str(if p < poses { "ident\n" } else { "verif\n" });
        written += 1;
    }
    Ok(Simulated {
        csv,
        poses: written,
        dropped,
    })
}
