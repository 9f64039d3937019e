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
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{RecvTimeoutError, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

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
        E::Identification(_) | E::Refused(_) => "calibration",
        E::Cancelled(_) => "cancelled",
        _ => "error",
    };
    CalbenchError::new_err((kind, e.to_string()))
}

/// An output set (file name, text) as a dict.
fn files_dict<'py>(
    py: Python<'py>,
    files: calbench::Result<Vec<(String, String)>>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, text) in files.map_err(py_err)? {
        d.set_item(name, text)?;
    }
    Ok(d)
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

/// The settings JSON of the package (keywords), checked by the library.
fn settings_of(settings: &str) -> PyResult<CalibrateSettings> {
    let mut s: CalibrateSettings = serde_json::from_str(settings)
        .map_err(|e| CalbenchError::new_err(("input", format!("settings: {e}"))))?;
    s.naming = Naming::Keywords;
    Ok(s)
}

/// Calibrates `robot` (the package's `calibrate` documents the arguments).
#[pyfunction]
#[pyo3(signature = (robot, q, points, split, verify_q, verify_points, settings, source, verify_source))]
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
struct PySessionsCalibration {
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
fn calibrate_sessions<'py>(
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
struct PyVerification {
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
fn verify<'py>(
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
fn verify_defaults() -> PyResult<String> {
    serde_json::to_string(&api::VerifySettings::default())
        .map_err(|e| CalbenchError::new_err(("error", e.to_string())))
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

/// `bench init`: writes a scenario for a robot description into `out`;
/// returns the files written, the notes and the preflight warnings.
#[pyfunction]
#[pyo3(signature = (robot, out, root, tip, instrument, noise, tool, payload_kg, truth_from))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn init_scenario(
    py: Python<'_>,
    robot: PathBuf,
    out: PathBuf,
    root: Option<String>,
    tip: Option<String>,
    instrument: &str,
    noise: Option<f64>,
    tool: Option<[f64; 3]>,
    payload_kg: Option<f64>,
    truth_from: Option<PathBuf>,
) -> PyResult<(Vec<String>, Vec<String>, Vec<String>)> {
    let o = calbench::init::InitOptions {
        robot,
        root,
        tip,
        instrument: calbench::init::Instrument::parse(instrument).map_err(py_err)?,
        noise,
        tool,
        payload_kg,
        truth_from,
    };
    let r = py
        .detach(|| api::init::init_scenario(&o, &out))
        .map_err(py_err)?;
    Ok((
        r.files.into_iter().map(|f| f.0).collect(),
        r.design.notes,
        r.warnings,
    ))
}

/// One code's prediction: (code, mean, 95 % interval, another sample's
/// interval, robots), mm.
type CodeRow = (String, f64, [f64; 2], [f64; 2], usize);

/// `bench plan`: the measurement plan of a scenario — its files (name →
/// text, written into `out` when given, all or nothing), the prediction
/// per code, and the travel time of the identification poses against
/// nearest neighbour (s).
#[pyfunction]
#[pyo3(signature = (scenario, out, poses, margin_m, robots, dwell_s, length_unit, angle_unit))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn plan(
    py: Python<'_>,
    scenario: PathBuf,
    out: Option<PathBuf>,
    poses: Option<usize>,
    margin_m: f64,
    robots: usize,
    dwell_s: Option<f64>,
    length_unit: &str,
    angle_unit: &str,
) -> PyResult<(Vec<(String, String)>, Vec<CodeRow>, f64, f64)> {
    let units =
        calbench::io::measurements::Units::parse(length_unit, angle_unit).map_err(py_err)?;
    let o = calbench::plan::measurement::PlanOptions {
        poses,
        margin_m,
        robots,
        dwell_s,
    };
    let (files, p) = py
        .detach(|| -> calbench::Result<_> {
            if let Some(dir) = &out {
                calbench::io::output_set::check_writable(dir, true)?;
            }
            let (sc, p) = api::plan::plan(&scenario, &o)?;
            let command = api::plan::plan_command(&scenario, &o);
            let files = api::plan::plan_outputs(&sc, &p, units, &command)?;
            if let Some(dir) = &out {
                api::plan::write_plan(&sc, &p, units, &command, dir)?;
            }
            Ok((files, p))
        })
        .map_err(py_err)?;
    let codes = p
        .codes
        .iter()
        .map(|c| {
            (
                c.code.code(),
                c.mean_mm,
                c.ci95_mm,
                c.next_sample95_mm,
                c.robots,
            )
        })
        .collect();
    Ok((files, codes, p.travel_ident_s, p.travel_nearest_s))
}

/// What the work thread of a watched call tells the Python thread.
enum Event {
    /// A finished unit of work: (job, stage, done, total).
    Step(String, String, usize, usize),
    /// A line worth telling the user (capped threads, discarded progress).
    Note(String),
    /// Answer once every earlier event is handled ([`api::Watch::flush`]).
    Flush(std::sync::mpsc::Sender<()>),
}

/// The [`api::Watch`] of a watched call: sends every step to the Python
/// thread, stops when that thread says so.
struct ChannelWatch {
    tx: Sender<Event>,
    cancel: Arc<AtomicBool>,
}

impl api::Watch for ChannelWatch {
    fn step(&self, s: api::Step<'_>) {
        let _ = self.tx.send(Event::Step(
            s.job.to_string(),
            s.stage.to_string(),
            s.done,
            s.total,
        ));
    }
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
    fn flush(&self) {
        let (ack, heard) = channel();
        if self.tx.send(Event::Flush(ack)).is_ok() {
            // The watching thread answers after the earlier events (or is
            // gone: then nothing is left to hear).
            let _ = heard.recv();
        }
    }
}

/// Runs `work` on its own thread while this (Python) thread, holding the
/// GIL only between waits, passes each step to `progress(job, stage, done,
/// total)`, writes notes to `sys.stderr` and checks for signals. Ctrl-C
/// (`KeyboardInterrupt`) or an exception from `progress` asks the work to
/// stop between two units; the work then returns `Cancelled` having written
/// nothing, and the exception is raised.
fn watched<T: Send + 'static>(
    py: Python<'_>,
    progress: Option<Py<PyAny>>,
    work: impl FnOnce(&dyn api::Watch, &(dyn Fn(String) + Sync)) -> calbench::Result<T> + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = channel();
    // Receiver is not Sync: the wait without the GIL borrows it through a lock.
    let rx = Mutex::new(rx);
    let cancel = Arc::new(AtomicBool::new(false));
    let watch = ChannelWatch {
        tx: tx.clone(),
        cancel: cancel.clone(),
    };
    let handle = std::thread::spawn(move || {
        let note = move |line: String| {
            let _ = tx.send(Event::Note(line));
        };
        work(&watch, &note)
    });
    let mut stop: Option<PyErr> = None;
    loop {
        let event = py.detach(|| match rx.lock() {
            Ok(rx) => rx.recv_timeout(Duration::from_millis(50)),
            Err(_) => Err(RecvTimeoutError::Disconnected),
        });
        let outcome = match event {
            Ok(Event::Step(job, stage, done, total)) => match (&progress, &stop) {
                (Some(f), None) => f.call1(py, (job, stage, done, total)).map(|_| ()),
                _ => Ok(()),
            },
            Ok(Event::Flush(ack)) => {
                let _ = ack.send(());
                Ok(())
            }
            Ok(Event::Note(line)) => py
                .import("sys")
                .and_then(|sys| sys.getattr("stderr"))
                .and_then(|err| err.call_method1("write", (format!("{line}\n"),)))
                .map(|_| ()),
            Err(RecvTimeoutError::Timeout) => Ok(()),
            Err(RecvTimeoutError::Disconnected) => break,
        };
        let outcome = outcome.and_then(|_| py.check_signals());
        if let (Err(e), None) = (outcome, &stop) {
            cancel.store(true, Ordering::Relaxed);
            stop = Some(e);
        }
    }
    let result = py
        .detach(|| handle.join())
        .map_err(|_| CalbenchError::new_err(("error", "the work thread panicked".to_string())))?;
    match stop {
        Some(e) => Err(e),
        None => result.map_err(py_err),
    }
}

/// A finished run of one scenario (`bench run`, or `bench merge` of its
/// shards): its scenario and results, rendered or written on demand.
#[pyclass(name = "Run", module = "calbench._calbench", frozen)]
struct PyRun {
    sc: api::Scenario,
    run: calbench::bench::run::Run,
    out: Option<PathBuf>,
}

#[pymethods]
impl PyRun {
    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> String {
        self.sc.name.clone()
    }

    /// The directory the outputs were written into (`None`: not written).
    #[getter]
    fn out(&self) -> Option<String> {
        self.out.as_ref().map(|p| p.display().to_string())
    }

    /// `summary.json` as text.
    fn summary_json(&self) -> PyResult<String> {
        calbench::helpers::json(&self.run.summary).map_err(py_err)
    }

    /// The run's files (file name → text), as `bench run` writes them.
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        files_dict(py, api::run_outputs(&self.sc, &self.run))
    }

    /// Writes the run's files into `dir`, all or nothing.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| api::write_run(&self.sc, &self.run, &dir))
            .map_err(py_err)
    }
}

/// `bench run` (quiet): every scenario or campaign file of `scenarios` on
/// one pool, each job's outputs written into its directory; returns a
/// `Run` per job (none for a shard, which writes its raw rows for
/// `merge`). Runs on its own thread without the GIL; `progress`
/// hears each finished robot, Ctrl-C stops it between robots (nothing
/// written).
#[pyfunction]
#[pyo3(signature = (scenarios, robots, plans, threads, out, select, shard, resume, use_plan_cache, progress))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    scenarios: Vec<PathBuf>,
    robots: Option<usize>,
    plans: Option<usize>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    select: Option<String>,
    shard: Option<String>,
    resume: bool,
    use_plan_cache: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<Vec<PyRun>> {
    let shard = shard
        .as_deref()
        .map(calbench::bench::shard::Shard::parse)
        .transpose()
        .map_err(py_err)?;
    let settings = api::RunSettings {
        shard,
        robots,
        plans,
        threads,
        out,
        quiet: true,
        select,
        resume,
    };
    calbench::plan::cache::enable_from_env(use_plan_cache);
    let r = watched(py, progress, move |watch, note| {
        api::run_watched(&scenarios, &settings, note, watch)
    })?;
    let mut v = Vec::with_capacity(r.jobs.len());
    for (job, d) in r.jobs.into_iter().zip(r.done) {
        if let calbench::bench::jobs::Done::Run(run) = d {
            v.push(PyRun {
                sc: job.sc,
                run: *run,
                out: Some(job.out),
            });
        }
    }
    Ok(v)
}

/// `bench merge` of one scenario's shard directories: the merged `Run`,
/// written into `out` when given.
#[pyfunction]
#[pyo3(signature = (dirs, out))]
fn merge(py: Python<'_>, dirs: Vec<PathBuf>, out: Option<PathBuf>) -> PyResult<PyRun> {
    py.detach(|| {
        let (sc, run) = api::merge_shards(&dirs)?;
        if let Some(o) = &out {
            api::write_run(&sc, &run, o)?;
        }
        Ok(PyRun { sc, run, out })
    })
    .map_err(py_err)
}

/// A study of a scenario (`bench study`), rendered or written on demand.
#[pyclass(name = "Study", module = "calbench._calbench", frozen)]
struct PyStudy {
    sc: api::Scenario,
    study: api::Study,
}

#[pymethods]
impl PyStudy {
    /// The study's files (file name → text), as `bench study` writes them.
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        files_dict(py, api::study_outputs(&self.sc, &self.study))
    }

    /// Writes the study's files into `dir`, all or nothing.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| api::write_study(&self.sc, &self.study, &dir))
            .map_err(py_err)
    }
}

/// `bench study` of `scenario` with `robots` robots: computed on its own
/// thread without the GIL (`progress` hears each stage and simulated robot,
/// Ctrl-C stops it between them), nothing written.
#[pyfunction]
#[pyo3(signature = (scenario, robots, target_mm, threads, use_plan_cache, progress))]
fn study(
    py: Python<'_>,
    scenario: PathBuf,
    robots: usize,
    target_mm: Option<f64>,
    threads: Option<usize>,
    use_plan_cache: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyStudy> {
    calbench::plan::cache::enable_from_env(use_plan_cache);
    watched(py, progress, move |watch, note| {
        let threads = api::run::threads(threads, note)?;
        let sc = api::load_scenario(&scenario)?;
        let study = api::study_watched(&sc, robots, target_mm, threads, watch)?;
        Ok(PyStudy { sc, study })
    })
}

/// Identification poses of a simulation when none are asked for.
#[pyfunction]
fn simulate_default_poses() -> usize {
    api::simulate::DEFAULT_POSES
}

/// The stages of a study, in order.
#[pyfunction]
fn study_stages() -> Vec<&'static str> {
    api::study::STAGES.to_vec()
}

/// The robots of a study when none are asked for.
#[pyfunction]
fn study_default_robots() -> usize {
    api::study::DEFAULT_STUDY_ROBOTS
}

/// `bench check`: (outcome JSON, Markdown table) of the run at `run`
/// against `baseline`.
#[pyfunction]
#[pyo3(signature = (run, baseline, tol_mm, tol_rel, alpha, allow_other_scenario, exact))]
fn check(
    run: PathBuf,
    baseline: PathBuf,
    tol_mm: f64,
    tol_rel: f64,
    alpha: f64,
    allow_other_scenario: bool,
    exact: bool,
) -> PyResult<(String, String)> {
    let settings = api::CheckSettings {
        tol_mm,
        tol_rel,
        alpha,
        allow_other_scenario,
        exact,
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
    m.add_class::<PySessionsCalibration>()?;
    m.add_class::<PyVerification>()?;
    m.add_class::<PyRun>()?;
    m.add_class::<PyStudy>()?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_sessions, m)?)?;
    m.add_function(wrap_pyfunction!(verify, m)?)?;
    m.add_function(wrap_pyfunction!(verify_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(load_measurements, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(init_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(study, m)?)?;
    m.add_function(wrap_pyfunction!(study_stages, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_default_poses, m)?)?;
    m.add_function(wrap_pyfunction!(study_default_robots, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(check_defaults, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
