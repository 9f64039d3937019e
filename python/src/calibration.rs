//! Calibration from arrays: one session, several sessions, another day's
//! verification, and measurement files read into arrays.

use calbench::api::{self, CalibrateSettings, Calibration, Limits, Naming, Robot, Split, Units};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

use crate::robot::PyRobot;
use crate::{CalbenchError, files_dict, py_err};

/// A calibration: its report, its outputs and its calibrated robot.
#[pyclass(name = "Calibration", module = "calbench._calbench", frozen)]
pub(crate) struct PyCalibration {
    inner: Calibration,
    from: Robot,
}

#[pymethods]
impl PyCalibration {
    /// `report.json` as text.
    fn report_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner.report)
            .map_err(|e| CalbenchError::new_err(("error", e.to_string())))
    }

    /// The output set (file name → text), as `bench calibrate` writes it.
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        files_dict(py, api::calibration_outputs(&self.inner, &self.from))
    }

    /// The calibrated robot (registered measuring frame, identified values).
    fn robot(&self) -> PyRobot {
        PyRobot {
            inner: Robot::calibrated(&self.inner, &self.from),
        }
    }

    /// Writes the output set into `dir`, all or nothing.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| api::write_calibration(&self.inner, &self.from, &dir))
            .map_err(py_err)
    }
}

/// The default settings of a calibration (JSON), the command line's.
#[pyfunction]
pub(crate) fn calibrate_defaults() -> PyResult<String> {
    serde_json::to_string(&CalibrateSettings::default())
        .map_err(|e| CalbenchError::new_err(("error", e.to_string())))
}

/// Measurements of arrays: `q` n × dof, `points` n × count × 3, `split`
/// n booleans (true: verification).
pub(crate) fn measurements(
    robot: &Robot,
    q: &PyReadonlyArray2<'_, f64>,
    points: &PyReadonlyArray3<'_, f64>,
    split: Option<&PyReadonlyArray1<'_, bool>>,
) -> PyResult<api::Measurements> {
    let count = points.shape()[1];
    let split: Option<Vec<Split>> = match split {
        Some(s) => Some(
            s.as_slice()?
                .iter()
                .map(|&v| if v { Split::Verif } else { Split::Ident })
                .collect(),
        ),
        None => None,
    };
    api::measurements_from_arrays(
        robot,
        q.as_slice()?,
        points.as_slice()?,
        count,
        split.as_deref(),
    )
    .map_err(py_err)
}

/// The settings JSON of the package (keywords), checked by the library.
pub(crate) fn settings_of(settings: &str) -> PyResult<CalibrateSettings> {
    let mut s: CalibrateSettings = serde_json::from_str(settings)
        .map_err(|e| CalbenchError::new_err(("input", format!("settings: {e}"))))?;
    s.naming = Naming::Keywords;
    Ok(s)
}

/// Calibrates `robot` (the package's `calibrate` documents the arguments).
#[pyfunction]
#[pyo3(signature = (robot, q, points, split, verify_q, verify_points, settings, source, verify_source))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn calibrate<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArray2<'py, f64>,
    points: PyReadonlyArray3<'py, f64>,
    split: Option<PyReadonlyArray1<'py, bool>>,
    verify_q: Option<PyReadonlyArray2<'py, f64>>,
    verify_points: Option<PyReadonlyArray3<'py, f64>>,
    settings: &str,
    source: String,
    verify_source: String,
) -> PyResult<PyCalibration> {
    let s = settings_of(settings)?;
    let units = s.units().map_err(py_err)?;
    let measuring_root = s.measuring_root().map_err(py_err)?;
    let r = &robot.inner;
    let mut data = measurements(r, &q, &points, split.as_ref())?;
    (data.file, data.units) = (source, units);
    let verify = match (&verify_q, &verify_points) {
        (Some(vq), Some(vp)) => {
            let mut v = measurements(r, vq, vp, None)?;
            (v.file, v.units) = (verify_source, units);
            Some(v)
        }
        (None, None) => None,
        _ => {
            return Err(CalbenchError::new_err((
                "input",
                "verify: give both the joint values and the points".to_string(),
            )));
        }
    };
    let inner = py
        .detach(|| api::calibrate(r, &data, verify.as_ref(), &s))
        .map_err(py_err)?;
    Ok(PyCalibration {
        inner,
        from: r.clone().with_urdf_root(measuring_root),
    })
}

/// A several-session calibration: its report and outputs.
#[pyclass(name = "SessionsCalibration", module = "calbench._calbench", frozen)]
pub(crate) struct PySessionsCalibration {
    inner: api::SessionsCalibration,
}

#[pymethods]
impl PySessionsCalibration {
    /// `report.json` as text.
    fn report_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner.report)
            .map_err(|e| CalbenchError::new_err(("error", e.to_string())))
    }

    /// The output set (file name → text), as `bench calibrate` with several
    /// `--data` writes it.
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner;
        files_dict(
            py,
            calbench::report::sessions::render_sessions(&s.cal, &s.report, &s.code),
        )
    }

    /// Writes the output set into `dir`, all or nothing.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| api::write_sessions(&self.inner, &dir))
            .map_err(py_err)
    }
}

/// Calibrates `robot` on several sessions (the package's
/// `calibrate_sessions` documents the arguments): each session `(q, points,
/// split)` named in `names`.
#[pyfunction]
#[pyo3(signature = (robot, sessions, names, settings))]
#[allow(clippy::type_complexity)]
pub(crate) fn calibrate_sessions<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    sessions: Vec<(
        PyReadonlyArray2<'py, f64>,
        PyReadonlyArray3<'py, f64>,
        Option<PyReadonlyArray1<'py, bool>>,
    )>,
    names: Vec<String>,
    settings: &str,
) -> PyResult<PySessionsCalibration> {
    let s = settings_of(settings)?;
    let units = s.units().map_err(py_err)?;
    let r = &robot.inner;
    let mut data = Vec::with_capacity(sessions.len());
    for ((q, p, split), name) in sessions.iter().zip(names) {
        let mut m = measurements(r, q, p, split.as_ref())?;
        (m.file, m.units) = (name, units);
        data.push(m);
    }
    let inner = py
        .detach(|| api::calibrate_sessions(r, &data, &s))
        .map_err(py_err)?;
    Ok(PySessionsCalibration { inner })
}

/// A verification: its report and outputs.
#[pyclass(name = "Verification", module = "calbench._calbench", frozen)]
pub(crate) struct PyVerification {
    inner: api::Verification,
}

#[pymethods]
impl PyVerification {
    /// `report.json` as text.
    fn report_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner.report)
            .map_err(|e| CalbenchError::new_err(("error", e.to_string())))
    }

    /// The output set (file name → text), as `bench verify` writes it.
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        files_dict(
            py,
            calbench::report::verification::render_verification(&self.inner),
        )
    }

    /// Writes the output set into `dir`, all or nothing.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| api::write_verification(&self.inner, &dir))
            .map_err(py_err)
    }
}

/// Verifies a calibrated robot on new measurements (the package's `verify`
/// documents the arguments).
#[pyfunction]
#[pyo3(signature = (calibrated, q, points, nominal, source, allow_outside_limits, length_unit, angle_unit))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn verify<'py>(
    py: Python<'py>,
    calibrated: &PyRobot,
    q: PyReadonlyArray2<'py, f64>,
    points: PyReadonlyArray3<'py, f64>,
    nominal: Option<&PyRobot>,
    source: String,
    allow_outside_limits: bool,
    length_unit: &str,
    angle_unit: &str,
) -> PyResult<PyVerification> {
    let units = Units::parse(length_unit, angle_unit).map_err(py_err)?;
    let r = &calibrated.inner;
    let mut data = measurements(r, &q, &points, None)?;
    (data.file, data.units) = (source.clone(), units);
    let limits = if allow_outside_limits {
        Limits::Allow
    } else {
        Limits::Check
    };
    let inner = py
        .detach(|| api::verify(r, nominal.map(|n| &n.inner), &data, &source, limits))
        .map_err(py_err)?;
    Ok(PyVerification { inner })
}

/// The default settings of a verification (JSON), the command line's.
#[pyfunction]
pub(crate) fn verify_defaults() -> PyResult<String> {
    serde_json::to_string(&api::VerifySettings::default())
        .map_err(|e| CalbenchError::new_err(("error", e.to_string())))
}

/// Reads a measurement CSV: (q n × dof, points n × count × 3 with NaN where
/// not measured, verification flag per row, line per row), SI units.
#[pyfunction]
#[pyo3(signature = (robot, path, length_unit, angle_unit))]
#[allow(clippy::type_complexity)]
pub(crate) fn load_measurements<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    path: PathBuf,
    length_unit: &str,
    angle_unit: &str,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray1<bool>>,
)> {
    let units = Units::parse(length_unit, angle_unit).map_err(py_err)?;
    let m = api::load_measurements(&path, &robot.inner, units).map_err(py_err)?;
    arrays(py, &robot.inner, &m)
}

/// Measurement rows as arrays: (q n × dof, points n × count × 3 with NaN
/// where not measured, verification flag per row).
#[allow(clippy::type_complexity)]
pub(crate) fn arrays<'py>(
    py: Python<'py>,
    robot: &Robot,
    m: &api::Measurements,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray1<bool>>,
)> {
    let (n, dof, count) = (m.rows.len(), robot.dof(), m.points);
    let mut q = Vec::with_capacity(n * dof);
    let mut pts = Vec::with_capacity(n * count * 3);
    let mut split = Vec::with_capacity(n);
    for (s, o) in &m.rows {
        q.extend_from_slice(&o.q);
        for p in &o.points {
            match p {
                Some(x) => pts.extend_from_slice(&[x.x, x.y, x.z]),
                None => pts.extend_from_slice(&[f64::NAN; 3]),
            }
        }
        split.push(*s == Split::Verif);
    }
    Ok((
        PyArray1::from_vec(py, q).reshape([n, dof])?,
        PyArray1::from_vec(py, pts).reshape([n, count, 3])?,
        PyArray1::from_vec(py, split),
    ))
}
