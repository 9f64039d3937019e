//! A robot as the front door holds it: the calibration model, its
//! parameter values (the description's nominal ones or a calibration's) and
//! the URDF it came from — loaded from a polygon-model TOML or a URDF,
//! re-pointed at a data file's measured points, and its forward kinematics.

use crate::error::{Error, Result};
use crate::model::KinematicModel;
use crate::model::approach::sequence_signs;
use crate::model::polygon::{Polygon, measured_points};
use crate::model::robot_toml::{load_robot, to_toml_string};
use crate::model::urdf::to_urdf_string;
use crate::report::calibration::UrdfSource;
use std::path::Path;

use crate::identify::pipeline::Calibration;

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
    /// ([`Measurements::point_numbers`](crate::io::measurements::Measurements::point_numbers)), named by the one rule of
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
    /// [`measurements_from_arrays`](crate::api::measurements_from_arrays) and the CSV reader take them.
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
