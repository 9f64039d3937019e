//! `calbench.Robot`: a robot description with its parameter values.

use calbench::api::{self, Robot};
use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use std::path::PathBuf;

use crate::py_err;

/// A robot description with its parameter values (`calbench.Robot` wraps it).
#[pyclass(name = "Robot", module = "calbench._calbench", frozen)]
pub(crate) struct PyRobot {
    pub(crate) inner: Robot,
}

#[pymethods]
impl PyRobot {
    /// Loads a polygon-model TOML or a URDF (chain `root` → `tip`).
    #[staticmethod]
    #[pyo3(signature = (path, root=None, tip=None))]
    fn load(path: PathBuf, root: Option<String>, tip: Option<String>) -> PyResult<PyRobot> {
        Robot::load(&path, root.as_deref(), tip.as_deref())
            .map(|inner| PyRobot { inner })
            .map_err(py_err)
    }

    /// A calibrated robot: a `bench calibrate` output directory (its
    /// calibrated.toml) or a calibrated.toml (`api::load_calibrated`).
    #[staticmethod]
    fn load_calibrated(path: PathBuf) -> PyResult<PyRobot> {
        api::load_calibrated(&path)
            .map(|(inner, _)| PyRobot { inner })
            .map_err(py_err)
    }

    /// Joint names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names()
    }

    /// Measured-point names.
    #[getter]
    fn point_names(&self) -> Vec<String> {
        self.inner.point_names()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// The robot with `count` measured points (one described point stands
    /// for all).
    fn with_points(&self, count: usize) -> PyResult<PyRobot> {
        let numbers: Vec<usize> = (1..=count).collect();
        self.inner
            .with_points(&numbers, "the arrays")
            .map(|inner| PyRobot { inner })
            .map_err(py_err)
    }

    /// Point positions (m) at the poses `q` (n × dof, rad or m):
    /// n × points × 3; `directions` (n × dof move signs) or from the order.
    #[pyo3(signature = (q, directions=None))]
    fn forward<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        directions: Option<PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let n = q.shape()[0];
        let qs = q.as_slice()?;
        let ds = match &directions {
            Some(d) => Some(d.as_slice()?),
            None => None,
        };
        let out = py.detach(|| self.inner.forward(qs, ds)).map_err(py_err)?;
        let points = self.inner.model.chain.tools.len();
        PyArray1::from_vec(py, out).reshape([n, points, 3])
    }

    /// The polygon-model TOML of the robot.
    fn toml_string(&self) -> String {
        self.inner.toml_string()
    }

    /// A URDF of the robot's geometry at its parameter values, rooted at
    /// `root` (`robot` or `measuring`; default: the robot's own setting).
    #[pyo3(signature = (root=None))]
    fn urdf_string(&self, root: Option<&str>) -> PyResult<String> {
        Ok(match root {
            None => self.inner.urdf_string(),
            Some(r) => {
                let measuring = api::settings::parse_urdf_root(r).map_err(py_err)?;
                self.inner.clone().with_urdf_root(measuring).urdf_string()
            }
        })
    }
}
