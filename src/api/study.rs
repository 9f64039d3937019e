//! `bench study` as a library call: the study of a scenario as data, and
//! its files rendered or written as a separate step.

use crate::error::{Error, Result};
use crate::io::output_set::{check_writable, commit};
use crate::report::study_files;
use crate::scenario::Scenario;
pub use crate::study::run::{STAGES, Study};
use crate::watch::{Unwatched, Watch};

/// Robots of a study's sweeps when none are asked for (`bench study
/// --robots`).
pub const DEFAULT_STUDY_ROBOTS: usize = 4;

/// Studies `sc` before measuring (identifiability of every code, the pose
/// and noise sweeps, plan sensitivity, the spread diagnosis) with `robots`
/// Monte-Carlo robots on `threads` threads; `target_mm` is the mean
/// verification error the recommended pose count must reach (default:
/// within 10 % of the best the sweep reaches); `absorption` runs or skips
/// the absorption analysis (`None`: with at least
/// [`crate::study::absorption::MIN_ROBOTS`] robots, where it can decide).
/// Nothing is written.
pub fn study(
    sc: &Scenario,
    robots: usize,
    target_mm: Option<f64>,
    threads: usize,
    absorption: Option<bool>,
) -> Result<Study> {
    study_watched(sc, robots, target_mm, threads, absorption, &Unwatched)
}

/// [`study`] with `watch` hearing each stage ([`STAGES`]) and each
/// simulated robot; when it asks to stop (between stages and before each
/// robot), the study returns [`Error::Cancelled`].
pub fn study_watched(
    sc: &Scenario,
    robots: usize,
    target_mm: Option<f64>,
    threads: usize,
    absorption: Option<bool>,
    watch: &dyn Watch,
) -> Result<Study> {
    check_target(target_mm)?;
    let robots = crate::api::run::robots(Some(robots), DEFAULT_STUDY_ROBOTS)?;
    crate::study::run::study(sc, robots, target_mm, threads, absorption, watch)
}

/// A study's target mean error (mm), if given, is a positive number.
pub fn check_target(target_mm: Option<f64>) -> Result<()> {
    match target_mm {
        Some(t) if !(t.is_finite() && t > 0.0) => Err(Error::Option(
            "--target-mm must be a positive number of millimetres".into(),
        )),
        _ => Ok(()),
    }
}

/// The study's files (`study.md`, `study.json`, the CSV tables, the SVG
/// figures), rendered without writing.
pub fn study_outputs(sc: &Scenario, s: &Study) -> Result<Vec<(String, String)>> {
    study_files::render(sc, s)
}

/// Writes the study's files into `dir`, all or nothing.
pub fn write_study(sc: &Scenario, s: &Study, dir: &std::path::Path) -> Result<()> {
    check_writable(dir, true)?;
    let files = study_outputs(sc, s)?;
    commit(dir, &files, &study_files::OUTPUTS)
}
