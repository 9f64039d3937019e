//! The library's front door: load a robot and its measurements (from files
//! or from arrays), calibrate, predict, write the output set. The `bench
//! calibrate` command and the Python package are thin front-ends over these
//! calls; everything below them (`model`, `identify`, `io`, …) stays
//! reachable for programs that need more.
//!
//! ```no_run
//! use calbench::api::{self, CalibrateSettings, Robot};
//! # fn main() -> calbench::Result<()> {
//! let robot = Robot::load("robot.urdf".as_ref(), None, None)?;
//! // Two poses of a 6-joint arm (rad) and one measured point each (m).
//! let q = vec![0.0; 12];
//! let points = vec![0.5; 6];
//! let data = api::measurements_from_arrays(&robot, &q, &points, 1, None)?;
//! // `bench calibrate`'s defaults: groups chosen by the evidence, …
//! let cal = api::calibrate(&robot, &data, None, &CalibrateSettings::default())?;
//! println!("{:.4} mm", cal.report.identification.rms_mm);
//! api::write_calibration(&cal, &robot, "out".as_ref())?;
//! # Ok(()) }
//! ```

pub mod calibrate;
pub mod calibrate_files;
pub mod check;
pub mod data;
pub mod init;
pub mod merge;
pub mod plan;
pub mod robot;
pub mod run;
pub mod sessions;
pub mod settings;
pub mod simulate;
pub mod study;
pub mod verify;

pub use crate::identify::options::{CalibrateOptions, Select};
pub use crate::identify::pipeline::Calibration;
pub use crate::io::measurements::{Measurements, Split, Units};
pub use crate::plan::preflight::warnings as preflight_warnings;
pub use crate::scenario::{Scenario, load as load_scenario};
pub use crate::watch::{Step, Watch};
pub use calibrate::{
    FailedCalibration, calibrate, calibrate_with, calibration_outputs, failed_calibration,
    write_calibration, write_failed_calibration,
};
pub use calibrate_files::{Calibrated, CalibrationFiles, calibrate_files};
pub use check::{CheckSettings, Checked, check};
pub use data::{load_measurements, measurements_from_arrays, parse_measurements};
pub use merge::{merge_shards, run_outputs, write_run};
pub use robot::Robot;
pub use run::{RunOutcome, RunSettings, run, run_watched};
pub use sessions::{SessionsCalibration, calibrate_sessions, write_sessions};
pub use settings::{CalibrateSettings, Limits, Naming};
pub use simulate::{Simulation, simulate};
pub use study::{Study, study, study_outputs, study_watched, write_study};
pub use verify::{
    Verification, VerificationFiles, VerifySettings, load_calibrated, verify, verify_files,
    write_verification,
};
