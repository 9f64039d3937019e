//! The bench: simulate, init, plan, run, merge, study, check, with progress
//! and Ctrl-C through a channel.

use calbench::api::{self, Units};
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{RecvTimeoutError, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::calibration::arrays;
use crate::robot::PyRobot;
use crate::{CalbenchError, files_dict, py_err};

/// `bench simulate`: (nominal robot, q, points, verification flags,
/// dropped-pose messages, seed), the arrays read from the CSV text the
/// command writes.
#[pyfunction]
#[pyo3(signature = (scenario, poses, verif, robot, session, seed))]
#[allow(clippy::type_complexity)]
pub(crate) fn simulate<'py>(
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
pub(crate) fn init_scenario(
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
pub(crate) type CodeRow = (String, f64, [f64; 2], [f64; 2], usize);

/// `bench plan`: the measurement plan of a scenario — its files (name →
/// text, written into `out` when given, all or nothing), the prediction
/// per code, and the travel time of the identification poses against
/// nearest neighbour (s).
#[pyfunction]
#[pyo3(signature = (scenario, out, poses, margin_m, robots, dwell_s, length_unit, angle_unit))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub(crate) fn plan(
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
pub(crate) struct ChannelWatch {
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
pub(crate) fn watched<T: Send + 'static>(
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
pub(crate) struct PyRun {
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
pub(crate) fn run(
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
pub(crate) fn merge(py: Python<'_>, dirs: Vec<PathBuf>, out: Option<PathBuf>) -> PyResult<PyRun> {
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
pub(crate) struct PyStudy {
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
#[pyo3(signature = (scenario, robots, target_mm, threads, use_plan_cache, absorption, progress))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn study(
    py: Python<'_>,
    scenario: PathBuf,
    robots: usize,
    target_mm: Option<f64>,
    threads: Option<usize>,
    use_plan_cache: bool,
    absorption: Option<bool>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyStudy> {
    calbench::plan::cache::enable_from_env(use_plan_cache);
    watched(py, progress, move |watch, note| {
        let threads = api::run::threads(threads, note)?;
        let sc = api::load_scenario(&scenario)?;
        let study = api::study_watched(&sc, robots, target_mm, threads, absorption, watch)?;
        Ok(PyStudy { sc, study })
    })
}

/// Identification poses of a simulation when none are asked for.
#[pyfunction]
pub(crate) fn simulate_default_poses() -> usize {
    api::simulate::DEFAULT_POSES
}

/// The stages of a study, in order.
#[pyfunction]
pub(crate) fn study_stages() -> Vec<&'static str> {
    api::study::STAGES.to_vec()
}

/// The robots of a study when none are asked for.
#[pyfunction]
pub(crate) fn study_default_robots() -> usize {
    api::study::DEFAULT_STUDY_ROBOTS
}

/// `bench check`: (outcome JSON, Markdown table) of the run at `run`
/// against `baseline`.
#[pyfunction]
#[pyo3(signature = (run, baseline, tol_mm, tol_rel, alpha, allow_other_scenario, exact))]
pub(crate) fn check(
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
pub(crate) fn check_defaults() -> (f64, f64, f64) {
    let d = api::CheckSettings::default();
    (d.tol_mm, d.tol_rel, d.alpha)
}
