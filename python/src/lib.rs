//! `calbench._calbench`: the extension module under the `calbench` Python
//! package (`pysrc/calbench/` holds the documented API, checks
//! and converts the arrays, and maps errors). Every call goes through the
//! library's front door (`calbench::api`), the same calls `bench calibrate`
//! makes; long work runs with the GIL released. By object, as the package
//! is: `robot.rs` (`Robot`), `calibration.rs` (calibrate, sessions, verify,
//! measurement files), `bench.rs` (simulate, init, plan, run, merge, study,
//! check); this file the errors, the shared conversions and the module.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;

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

mod bench;
mod calibration;
mod robot;

use bench::*;
use calibration::*;
use robot::*;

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
