//! calbench, the library: robot calibration after Duelen & Schröer,
//! "Robot calibration — method and results" (1991), and a virtual bench
//! that predicts what a calibration gives before any robot is measured.
//!
//! **The front door is [`api`]**: load a [`api::Robot`] (URDF or
//! polygon-model TOML) and its [`api::Measurements`] (a CSV, text or
//! arrays), calibrate with [`api::CalibrateSettings`] — `bench calibrate`'s
//! settings, their defaults defined once — and write the output set;
//! [`api::calibrate_sessions`], [`api::verify()`], [`api::simulate()`],
//! [`api::run()`], [`api::study()`], [`api::plan::plan()`] and [`api::check()`] are the
//! other commands. The `bench` binary and the Python package are thin
//! front ends over these calls.
//!
//! ```no_run
//! use calbench::api::{self, CalibrateSettings, Robot, Units};
//! use std::path::Path;
//! # fn main() -> calbench::Result<()> {
//! let robot = Robot::load(Path::new("robot.urdf"), None, Some("tool0"))?;
//! let data = api::load_measurements(Path::new("measured.csv"), &robot, Units::default())?;
//! let cal = api::calibrate(&robot, &data, None, &CalibrateSettings::default())?;
//! api::write_calibration(&cal, &robot, Path::new("calibrated"))?;
//! # Ok(()) }
//! ```
//!
//! **Below it, from the ground up** (docs/DESIGN.md §8; a module imports
//! only the layers below it): [`error`]; helpers ([`seeds`], [`student_t`],
//! [`helpers`], [`units`], [`watch`]); [`model`] (the calibration model:
//! chain, parameters, gears, statics, compensation, descriptions);
//! [`identify`] (the least-squares machinery, the model choice, the checks
//! and the calibration procedures), [`truth`] (the simulated true robot,
//! rapier3d-f64) and [`measure`] (the instruments); [`io`] (measurement
//! files, all-or-nothing output sets); [`cell`] (the virtual cell);
//! [`scenario`] (the scenario schema, campaigns); [`plan`] (candidate poses,
//! D-optimal selection, the measurement plan); [`study`], [`bench`](mod@bench) (the
//! Monte-Carlo bench, regression checks) and [`init`] (a scenario for the
//! user's robot); [`report`] (every rendering); [`api`].
//!
//! The user guide is in `docs/guide/`, the reference of every file and key
//! in `docs/reference/`, the method and its equations in `docs/DESIGN.md`.
#![warn(missing_docs)]

pub mod api;
pub mod bench;
pub mod cell;
pub(crate) mod dot;
pub mod error;
pub mod helpers;
pub mod identify;
pub mod init;
pub mod io;
pub mod measure;
pub mod model;
pub mod plan;
pub mod report;
pub mod scenario;
pub mod seeds;
pub mod student_t;
pub mod study;
#[cfg(test)]
pub(crate) mod test_support;
pub mod truth;
pub mod units;
pub mod watch;

pub use api::{Robot, calibrate as calibrate_robot};
pub use error::{Error, Result};

// The documents' code blocks are compiled (and the Rust ones run) as
// doctests: what the README and the guide show builds.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
#[cfg(doctest)]
#[doc = include_str!("../docs/guide/library.md")]
struct LibraryGuideDoctests;
