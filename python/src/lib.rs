//! `calbench._calbench`: the extension module under the `calbench` Python
//! package (`pysrc/calbench/__init__.py` holds the documented API, checks
//! and converts the arrays, and maps errors). Every call goes through the
//! library's front door (`calbench::api`), the same calls `bench calibrate`
//! makes; long work runs with the GIL released.

use calbench::api::{self, CalibrateSettings, Calibration, Limits, Naming, Robot, Split, Units};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

create_exception!(
    _calbench,
    CalbenchError,
    PyException,
    "A calbench error: args are (kind, message); the package maps it to its own classes."
);

/// The library error as `CalbenchError(kind, message)`: `input` (a
/// description, data file, setting or array that is wrong), `missing_file`,
/// `io`, `calibration` (the identification refused), `error` (the rest).
fn py_err(e: calbench::Error) -> PyErr {
    use calbench::Error as E;
    let kind = match e.innermost() {
        E::Description { .. } | E::Data { .. } | E::Option(_) | E::Input(_) => "input",
        E::Io { error, .. } if error.kind() == std::io::ErrorKind::NotFound => "missing_file",
        E::Io { .. } => "io",
        E::Identification(_) => "calibration",
        _ => "error",
    };
    CalbenchError::new_err((kind, e.to_string()))
}

/// A robot description with its parameter values (`calbench.Robot` wraps it).
#[pyclass(name = "Robot", module = "calbench._calbench", frozen)]
struct PyRobot {
    inner: Robot,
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
        self.inner
            .with_points(count, "the arrays")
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

    /// A URDF of the robot's geometry at its parameter values.
    fn urdf_string(&self) -> String {
        self.inner.urdf_string()
    }
}

/// A calibration: its report, its outputs and its calibrated robot.
#[pyclass(name = "Calibration", module = "calbench._calbench", frozen)]
struct PyCalibration {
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
        let files = api::calibration_outputs(&self.inner, &self.from).map_err(py_err)?;
        let d = PyDict::new(py);
        for (name, text) in files {
            d.set_item(name, text)?;
        }
        Ok(d)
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
fn calibrate_defaults() -> PyResult<String> {
    serde_json::to_string(&CalibrateSettings::default())
        .map_err(|e| CalbenchError::new_err(("error", e.to_string())))
}

/// Measurements of arrays: `q` n × dof, `points` n × count × 3, `split`
/// n booleans (true: verification).
fn measurements(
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

/// Calibrates `robot` (the package's `calibrate` documents the arguments).
#[pyfunction]
#[pyo3(signature = (robot, q, points, split, verify_q, verify_points, settings, allow_outside_limits, source))]
#[allow(clippy::too_many_arguments)]
fn calibrate<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArray2<'py, f64>,
    points: PyReadonlyArray3<'py, f64>,
    split: Option<PyReadonlyArray1<'py, bool>>,
    verify_q: Option<PyReadonlyArray2<'py, f64>>,
    verify_points: Option<PyReadonlyArray3<'py, f64>>,
    settings: &str,
    allow_outside_limits: bool,
    source: String,
) -> PyResult<PyCalibration> {
    let mut s: CalibrateSettings = serde_json::from_str(settings)
        .map_err(|e| CalbenchError::new_err(("input", format!("settings: {e}"))))?;
    s.naming = Naming::Keywords;
    let r = &robot.inner;
    let opts = s
        .options(Some(&r.joint_names()), &source, false)
        .map_err(py_err)?;
    let data = measurements(r, &q, &points, split.as_ref())?;
    let verify = match (&verify_q, &verify_points) {
        (Some(vq), Some(vp)) => Some(measurements(r, vq, vp, None)?),
        (None, None) => None,
        _ => {
            return Err(CalbenchError::new_err((
                "input",
                "verify: give both the joint values and the points".to_string(),
            )));
        }
    };
    let limits = if allow_outside_limits {
        Limits::Allow
    } else {
        Limits::Check
    };
    let inner = py
        .detach(|| api::calibrate(r, &data, verify.as_ref(), &opts, limits))
        .map_err(py_err)?;
    Ok(PyCalibration {
        inner,
        from: r.clone(),
    })
}

/// Reads a measurement CSV: (q n × dof, points n × count × 3 with NaN where
/// not measured, verification flag per row, line per row), SI units.
#[pyfunction]
#[pyo3(signature = (robot, path, length_unit, angle_unit))]
#[allow(clippy::type_complexity)]
fn load_measurements<'py>(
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
fn arrays<'py>(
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

/// `bench simulate`: (nominal robot, q, points, verification flags,
/// dropped-pose messages, seed), the arrays read from the CSV text the
/// command writes.
#[pyfunction]
#[pyo3(signature = (scenario, poses, verif, robot, session, seed))]
#[allow(clippy::type_complexity)]
fn simulate<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    poses: usize,
    verif: usize,
    robot: u64,
    session: u32,
    seed: Option<u64>,
) -> PyResult<(
    PyRobot,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray1<bool>>,
    Vec<String>,
    u64,
)> {
    let sim = py
        .detach(|| api::simulate(&scenario, poses, verif, robot, session, seed))
        .map_err(py_err)?;
    let name = scenario.display().to_string();
    let m =
        api::parse_measurements(&sim.csv, &name, &sim.robot, Units::default()).map_err(py_err)?;
    let (q, p, s) = arrays(py, &sim.robot, &m)?;
    Ok((PyRobot { inner: sim.robot }, q, p, s, sim.dropped, sim.seed))
}

/// `bench run` (quiet): every scenario or campaign file of `scenarios` on
/// one pool, each job's outputs written into its directory; returns per job
/// (scenario name, output directory, `summary.json` text). Runs without the
/// GIL.
#[pyfunction]
#[pyo3(signature = (scenarios, robots, plans, threads, out, select))]
fn run(
    py: Python<'_>,
    scenarios: Vec<PathBuf>,
    robots: Option<usize>,
    plans: Option<usize>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    select: Option<String>,
) -> PyResult<Vec<(String, String, String)>> {
    let settings = api::RunSettings {
        robots,
        plans,
        threads,
        out,
        quiet: true,
        select,
        ..api::RunSettings::default()
    };
    let r = py
        .detach(|| api::run(&scenarios, &settings, &|_| ()))
        .map_err(py_err)?;
    let mut v = Vec::with_capacity(r.jobs.len());
    for (job, d) in r.jobs.iter().zip(&r.done) {
        if let calbench::bench::jobs::Done::Run(run) = d {
            let json = calbench::helpers::json(&run.summary).map_err(py_err)?;
            v.push((job.sc.name.clone(), job.out.display().to_string(), json));
        }
    }
    Ok(v)
}

/// `bench check`: (outcome JSON, Markdown table) of the run at `run`
/// against `baseline`.
#[pyfunction]
#[pyo3(signature = (run, baseline, tol_mm, tol_rel, alpha, allow_other_scenario))]
fn check(
    run: PathBuf,
    baseline: PathBuf,
    tol_mm: f64,
    tol_rel: f64,
    alpha: f64,
    allow_other_scenario: bool,
) -> PyResult<(String, String)> {
    let settings = api::CheckSettings {
        tol_mm,
        tol_rel,
        alpha,
        allow_other_scenario,
    };
    let c = api::check(&run, &baseline, &settings).map_err(py_err)?;
    let json = calbench::helpers::json(&c.outcome).map_err(py_err)?;
    Ok((json, calbench::report::check_table::markdown(&c.outcome)))
}

/// The default settings of a check (JSON).
#[pyfunction]
fn check_defaults() -> (f64, f64, f64) {
    let d = api::CheckSettings::default();
    (d.tol_mm, d.tol_rel, d.alpha)
}

/// The extension module.
#[pymodule]
fn _calbench(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CalbenchError", m.py().get_type::<CalbenchError>())?;
    m.add_class::<PyRobot>()?;
    m.add_class::<PyCalibration>()?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(load_measurements, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(check_defaults, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
