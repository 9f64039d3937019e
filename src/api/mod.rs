//! The library's front door: load a robot and its measurements (from files
//! or from arrays), calibrate, predict, write the output set. The `bench
//! calibrate` command and the Python package are thin front-ends over these
//! calls; everything below them (`model`, `identify`, `io`, …) stays
//! reachable for programs that need more.
//!
//! ```no_run
//! use calbench::api::{self, CalibrateOptions, Limits, Robot};
//! # fn main() -> calbench::Result<()> {
//! let robot = Robot::load("robot.urdf".as_ref(), None, None)?;
//! // Two poses of a 6-joint arm (rad) and one measured point each (m).
//! let q = vec![0.0; 12];
//! let points = vec![0.5; 6];
//! let data = api::measurements_from_arrays(&robot, &q, &points, 1, None)?;
//! let cal = api::calibrate(&robot, &data, None, &CalibrateOptions::default(), Limits::Check)?;
//! println!("{:.4} mm", cal.report.identification.rms_mm);
//! api::write_calibration(&cal, &robot, "out".as_ref())?;
//! # Ok(()) }
//! ```

use crate::error::{Error, Result};
use crate::identify::problem::Observation;
use crate::identify::warnings::Warning;
use crate::io::measurements::{check_limits, parse_csv, read_csv};
use crate::io::output_set::{check_writable, commit};
use crate::model::KinematicModel;
use crate::model::approach::sequence_signs;
use crate::model::polygon::{Polygon, measured_points};
use crate::model::robot_toml::{load_robot, to_toml_string};
use crate::model::urdf::{missing_drive, to_urdf_string};
use crate::report::calibration::{CALIBRATE_OUTPUTS, UrdfSource, render};
pub use crate::report::failed_calibration::FailedCalibration;
use nalgebra::Point3;
use std::path::Path;

pub mod check;
pub mod init;
pub mod merge;
pub mod plan;
pub mod run;
pub mod settings;
pub mod simulate;
pub mod study;
pub mod verify;

pub use crate::identify::pipeline::{CalibrateOptions, Calibration, Select};
pub use crate::io::measurements::{Measurements, Split, Units};
pub use crate::plan::preflight::warnings as preflight_warnings;
pub use crate::scenario::{Scenario, load as load_scenario};
pub use crate::watch::{Step, Watch};
pub use check::{CheckSettings, Checked, check};
pub use merge::{merge_shards, run_outputs, write_run};
pub use run::{RunOutcome, RunSettings, run, run_watched};
pub use settings::{CalibrateSettings, Naming};
pub use simulate::{Simulation, simulate};
pub use study::{Study, study, study_outputs, study_watched, write_study};
pub use verify::{Verification, verify, write_verification};

/// A robot: its calibration model and parameter values (the description's
/// nominal values, or a calibration's), and the URDF it came from, if any.
#[derive(Debug, Clone)]
pub struct Robot {
    /// The model (its polygon description included).
    pub model: KinematicModel,
    /// Parameter values (SI; base frame, joints, points).
    pub p: Vec<f64>,
    /// The source URDF (kept for `calibrated.urdf`), if it was one.
    pub urdf: Option<UrdfSource>,
    /// The description's file name (messages).
    pub source: String,
    /// Whether `calibrated.urdf` is rooted at the measuring frame
    /// (`--urdf-root measuring`: a `measuring_frame` link above the robot's
    /// root, the registered base between them) rather than at the robot's
    /// own root (the default; the base is in `calibration.yaml`).
    pub measuring_root: bool,
}

/// Whether joint values outside the description's limits are an error
/// (`bench calibrate` without `--allow-outside-limits`) or accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limits {
    /// A value beyond the limits (and a 2 % margin) is an error naming its line.
    Check,
    /// Accepted.
    Allow,
}

impl Robot {
    /// Loads a robot description: a polygon-model TOML, or a URDF (its chain
    /// from `root`, default its root link, to `tip`, default the only leaf).
    pub fn load(path: &Path, root: Option<&str>, tip: Option<&str>) -> Result<Robot> {
        let source = path.display().to_string();
        let polygon = load_robot(path, root, tip)?;
        // As load_robot reads it.
        let is_urdf = matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("urdf" | "xml")
        );
        let urdf = if is_urdf {
            Some(UrdfSource {
                text: std::fs::read_to_string(path).map_err(|e| Error::io(&source, e))?,
                file: source.clone(),
                root: root.map(str::to_string),
                tip: tip.map(str::to_string),
            })
        } else {
            None
        };
        let model = KinematicModel::new(polygon, &source)?;
        let p = model.params.nominal();
        Ok(Robot {
            model,
            p,
            urdf,
            source,
            measuring_root: false,
        })
    }

    /// The calibrated robot of a calibration (its registered measuring frame,
    /// identified parameters and measured points).
    pub fn calibrated(cal: &Calibration, from: &Robot) -> Robot {
        Robot {
            model: cal.model.clone(),
            p: cal.p.clone(),
            urdf: from.urdf.clone(),
            source: from.source.clone(),
            measuring_root: from.measuring_root,
        }
    }

    /// The robot whose URDFs (`calibrated.urdf`, [`Robot::urdf_string`])
    /// are rooted at the measuring frame (`measuring`) or at its own root
    /// (the default), a URDF's or a TOML's.
    pub fn with_urdf_root(mut self, measuring: bool) -> Robot {
        self.measuring_root = measuring;
        self
    }

    /// The robot measuring the data's points, the file's numbers `numbers`
    /// ([`Measurements::point_numbers`]), named by the one rule of
    /// [`measured_points`]: a TOML's named points kept where the counts
    /// agree; a URDF's, or one point standing for several, `point{k}`. An
    /// error when several points are described and the counts differ.
    pub fn with_points(&self, numbers: &[usize], data: &str) -> Result<Robot> {
        let tools = &self.model.polygon.tools;
        let Some(named) = measured_points(tools, numbers, self.urdf.is_none()) else {
            return Err(Error::Description {
                file: self.source.clone(),
                message: format!(
                    "the robot describes {} measured points (key 'tool'), {data} has {} per pose",
                    tools.len(),
                    numbers.len()
                ),
            });
        };
        if named == *tools {
            return Ok(self.clone());
        }
        let mut poly = self.model.polygon.clone();
        poly.tools = named;
        let model = KinematicModel::new(poly, &self.source)?;
        let p = model.params.nominal();
        Ok(Robot {
            model,
            p,
            urdf: self.urdf.clone(),
            source: self.source.clone(),
            measuring_root: self.measuring_root,
        })
    }

    /// Joint names, base to tip.
    pub fn joint_names(&self) -> Vec<String> {
        self.model
            .chain
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    /// Measured-point names.
    pub fn point_names(&self) -> Vec<String> {
        self.model
            .polygon
            .tools
            .iter()
            .map(|t| t.name.clone())
            .collect()
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.model.chain.dof()
    }

    /// Every point's position (m, in the measuring frame: the description's
    /// base frame, or the calibration's registered one) at each pose of `q`
    /// (row-major, `poses × dof`, rad or m): `poses × points × 3`, row-major.
    /// The non-geometric parameters act as in the identification (loads of
    /// the nominal model); the approach-direction terms on `directions`
    /// (row-major `poses × dof`, each joint's last-move sign −1, 0, +1),
    /// by default the signs of the moves in the rows' order, as
    /// [`measurements_from_arrays`] and the CSV reader take them.
    pub fn forward(&self, q: &[f64], directions: Option<&[f64]>) -> Result<Vec<f64>> {
        let n = self.dof();
        if n == 0 || !q.len().is_multiple_of(n) {
            return Err(Error::Input(format!(
                "q: {} values are not a whole number of poses of {n} joints",
                q.len()
            )));
        }
        if let Some(d) = directions
            && d.len() != q.len()
        {
            return Err(Error::Input(format!(
                "directions: {} values for {} poses of {n} joints",
                d.len(),
                q.len() / n
            )));
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(Error::Input(format!(
                "q: pose {} joint {} is not a finite number",
                i / n,
                i % n
            )));
        }
        let signs: Vec<Vec<f64>> = match directions {
            Some(d) => d.chunks(n).map(<[f64]>::to_vec).collect(),
            None => sequence_signs(q.chunks(n)),
        };
        let mut out = Vec::with_capacity(q.len() / n * self.model.chain.tools.len() * 3);
        for (pose, d) in q.chunks(n).zip(&signs) {
            for x in self.model.points_approached(&self.p, pose, d) {
                out.extend_from_slice(&[x.x, x.y, x.z]);
            }
        }
        Ok(out)
    }

    /// The robot's polygon model at its parameter values: the description
    /// as loaded while they are its nominal values, else the model's
    /// polygon at them (a calibrated robot's `calibrated.toml` geometry).
    pub fn polygon(&self) -> Polygon {
        if self.p == self.model.params.nominal() {
            self.model.polygon.clone()
        } else {
            self.model.to_polygon(&self.p)
        }
    }

    /// The polygon-model TOML of [`Robot::polygon`] (`bench describe`'s
    /// output for a loaded robot).
    pub fn toml_string(&self) -> String {
        let header = format!(
            "Polygon model of {} (calbench {}).\nUnits: m, rad; joint axes and points at the zero position in the robot frame.",
            self.source,
            env!("CARGO_PKG_VERSION")
        );
        to_toml_string(&self.polygon(), &header)
    }

    /// A URDF of the robot's geometry at its parameter values, rooted as
    /// [`Robot::with_urdf_root`] says.
    pub fn urdf_string(&self) -> String {
        to_urdf_string(&self.model, &self.p, self.measuring_root)
    }
}

/// Reads a measurement CSV (README, "Measurements, CSV") in `units`.
pub fn load_measurements(path: &Path, robot: &Robot, units: Units) -> Result<Measurements> {
    read_csv(path, &robot.model.polygon, units)
}

/// Parses measurement CSV text (e.g. a [`Simulation`]'s); `name` names it in
/// messages.
pub fn parse_measurements(
    text: &str,
    name: &str,
    robot: &Robot,
    units: Units,
) -> Result<Measurements> {
    parse_csv(text, name, &robot.model.polygon, units)
}

/// Measurements from arrays in SI units: `q` row-major `poses × dof` (rad,
/// m), `points` row-major `poses × count × 3` (m; a point not measured at a
/// pose is NaN in all three coordinates), `split` per pose (default: all
/// identification). Row `i` is numbered as line `i + 2` of a CSV with a
/// header, so messages and reports match the same data read from a file.
/// Approach directions: the sign of every joint's last move in row order.
pub fn measurements_from_arrays(
    robot: &Robot,
    q: &[f64],
    points: &[f64],
    count: usize,
    split: Option<&[Split]>,
) -> Result<Measurements> {
    let n = robot.dof();
    if count == 0 {
        return Err(Error::Input("points: no measured points per pose".into()));
    }
    if n == 0 || !q.len().is_multiple_of(n) {
        return Err(Error::Input(format!(
            "q: {} values are not a whole number of poses of {n} joints",
            q.len()
        )));
    }
    let poses = q.len() / n;
    if poses == 0 {
        return Err(Error::Input("q: no poses".into()));
    }
    if points.len() != poses * count * 3 {
        return Err(Error::Input(format!(
            "points: {} values, expected {poses} poses × {count} points × 3",
            points.len()
        )));
    }
    if let Some(s) = split
        && s.len() != poses
    {
        return Err(Error::Input(format!(
            "split: {} values for {poses} poses",
            s.len()
        )));
    }
    let mut rows = Vec::with_capacity(poses);
    for i in 0..poses {
        let qi = &q[i * n..(i + 1) * n];
        if let Some(j) = qi.iter().position(|v| !v.is_finite()) {
            return Err(Error::Input(format!(
                "q: pose {i} joint {j} is not a finite number"
            )));
        }
        let mut pts = Vec::with_capacity(count);
        for k in 0..count {
            let c = &points[(i * count + k) * 3..(i * count + k + 1) * 3];
            let nan = c.iter().filter(|v| v.is_nan()).count();
            pts.push(match nan {
                3 => None,
                0 if c.iter().all(|v| v.is_finite()) => Some(Point3::new(c[0], c[1], c[2])),
                _ => {
                    return Err(Error::Input(format!(
                        "points: pose {i} point {k}: all three coordinates finite, or all three NaN (not measured)"
                    )));
                }
            });
        }
        let s = split.map_or(Split::Ident, |s| s[i]);
        rows.push((
            s,
            Observation {
                q: qi.to_vec(),
                points: pts,
                line: i + 2,
                approach: vec![0.0; n],
            },
        ));
    }
    let signs = sequence_signs(rows.iter().map(|(_, o)| o.q.as_slice()));
    for ((_, o), d) in rows.iter_mut().zip(signs) {
        o.approach = d;
    }
    Ok(Measurements {
        rows,
        points: count,
        point_numbers: (1..=count).collect(),
        has_split: split.is_some(),
        file: "arrays".into(),
        units: Units::default(),
    })
}

/// Calibrates `robot` on the identification rows of `data`, verified on its
/// verification rows and on every row of `verify` (same points per pose).
/// The robot's single point stands for all of the data's points
/// ([`Robot::with_points`]); `limits` says whether joint values outside the
/// description's limits are an error. Returns the calibration; nothing is
/// written ([`write_calibration`]).
pub fn calibrate(
    robot: &Robot,
    data: &Measurements,
    verify: Option<&Measurements>,
    opts: &CalibrateOptions,
    limits: Limits,
) -> Result<Calibration> {
    let ident = data.of(Split::Ident);
    let mut verif = data.of(Split::Verif);
    let poly = &robot.model.polygon;
    if limits == Limits::Check {
        let all: Vec<_> = data.rows.iter().map(|r| r.1.clone()).collect();
        check_limits(&all, poly, &opts.source, data.units)?;
    }
    // Where each verification observation came from, in order, and the
    // units the messages quote joint values in.
    let mut opts = opts.clone();
    opts.units = data.units;
    opts.verify_files = vec![(verif.len(), opts.source.clone())];
    if let Some(v) = verify {
        if limits == Limits::Check {
            let all: Vec<_> = v.rows.iter().map(|r| r.1.clone()).collect();
            check_limits(&all, poly, &v.file, v.units)?;
        }
        opts.verify_files.push((v.rows.len(), v.file.clone()));
        if v.points != data.points {
            return Err(Error::Input(format!(
                "the verification data have {} measured points per pose, the identification data {}",
                v.points, data.points
            )));
        }
        verif.extend(v.rows.iter().map(|(_, o)| o.clone()));
    }
    let r = robot.with_points(&data.point_numbers, &opts.source)?;
    let mut cal = crate::identify::pipeline::calibrate(r.model, &ident, &verif, &opts)?;
    cal.point_numbers = data.point_numbers.clone();
    for o in &mut cal.report.outliers {
        o.point = cal
            .point_numbers
            .get(o.point - 1)
            .copied()
            .unwrap_or(o.point);
    }
    // A TOML robot's calibrated.urdf (kinematic codes) writes what the
    // description does not give as 0.
    let missing = missing_drive(&robot.model.polygon);
    if robot.urdf.is_none() && cal.report.purely_kinematic && !missing.is_empty() {
        cal.report.warnings.push(Warning::new(
            "urdf_limits",
            format!(
                "calibrated.urdf: {} has no effort and velocity for joint(s) {}: written as effort=\"0\" velocity=\"0\" (URDF needs both; a planner reads 0 as a joint that cannot move): add 'effort' and 'velocity' to those [[joints]]",
                robot.source,
                missing.join(", ")
            ),
            serde_json::json!({ "joints": missing }),
        ));
    }
    Ok(cal)
}

/// The report of a calibration that `error` refused (README, "What `bench
/// calibrate` does"): the robot, the data and the options it was asked
/// with, and why it stopped.
pub fn failed_calibration(
    robot: &Robot,
    data: &Measurements,
    verify: Option<&Measurements>,
    opts: &CalibrateOptions,
    error: &Error,
) -> FailedCalibration {
    let count = |s: Split| data.rows.iter().filter(|r| r.0 == s).count();
    let groups = if opts.auto_groups.is_empty() {
        opts.groups.code()
    } else {
        let codes: Vec<String> = opts.auto_groups.iter().map(|g| g.code()).collect();
        format!("auto (the evidence's choice among {})", codes.join(", "))
    };
    FailedCalibration {
        version: env!("CARGO_PKG_VERSION").to_string(),
        status: "failed",
        robot: robot.source.clone(),
        data: data.file.clone(),
        verify: verify.map(|v| v.file.clone()),
        identification_poses: count(Split::Ident),
        verification_poses: count(Split::Verif) + verify.map_or(0, |v| v.rows.len()),
        groups,
        select: opts.select.name().to_string(),
        error: error.to_string(),
    }
}

/// Writes a refused calibration's report (`report.json` marked failed,
/// `report.md`) into `dir`, all or nothing; every other file of an earlier
/// calibration there goes, so no calibrated description is left beside it.
pub fn write_failed_calibration(f: &FailedCalibration, dir: &Path) -> Result<()> {
    check_writable(dir, true)?;
    let files = crate::report::failed_calibration::render(f)?;
    commit(dir, &files, &CALIBRATE_OUTPUTS)
}

/// The output files of a calibration (file name, contents; README, "What
/// `bench calibrate` does"), rendered without writing.
pub fn calibration_outputs(cal: &Calibration, robot: &Robot) -> Result<Vec<(String, String)>> {
    render(cal, robot.urdf.as_ref(), robot.measuring_root)
}

/// Writes a calibration's output set into `dir`, all or nothing (a
/// directory of earlier outputs is replaced only once every file is ready).
pub fn write_calibration(cal: &Calibration, robot: &Robot, dir: &Path) -> Result<()> {
    check_writable(dir, true)?;
    let files = calibration_outputs(cal, robot)?;
    commit(dir, &files, &CALIBRATE_OUTPUTS)
}
