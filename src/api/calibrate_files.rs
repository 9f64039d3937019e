//! `bench calibrate`'s whole procedure on files: the settings checked
//! before any file is read, then one session ([`crate::api::calibrate()`])
//! or several ([`crate::api::sessions`]), and the output set written.

use crate::api::calibrate::{
    calibrate_selected, failed_calibration, selected_points, write_calibration,
    write_failed_calibration,
};
use crate::api::sessions::{
    SessionsCalibration, calibrate_sessions, check_distinct, check_settings, load_sessions,
    write_sessions,
};
use crate::api::{CalibrateSettings, Robot, load_measurements};
use crate::error::{Error, Result};
use crate::identify::pipeline::Calibration;
use crate::io::output_set::check_writable;
use std::path::{Path, PathBuf};

/// The input files of `bench calibrate`: the robot description (its URDF
/// chain's `root` and `tip`), one data file per session, and an extra
/// verification file (one session only).
#[derive(Debug, Clone, Copy)]
pub struct CalibrationFiles<'a> {
    /// Robot description: polygon-model TOML or URDF.
    pub robot: &'a Path,
    /// URDF root link of the measured chain.
    pub root: Option<&'a str>,
    /// URDF tip link.
    pub tip: Option<&'a str>,
    /// Measurement CSVs: one per session.
    pub data: &'a [PathBuf],
    /// Extra verification CSV (all its rows are verification poses).
    pub verify: Option<&'a Path>,
}

impl CalibrationFiles<'_> {
    /// Several sessions: several data files, or `settings.split_at`.
    pub fn sessions(&self, settings: &CalibrateSettings) -> bool {
        self.data.len() > 1 || settings.split_at.is_some()
    }
}

/// What [`calibrate_files`] calibrated and wrote.
#[derive(Debug)]
pub enum Calibrated {
    /// One session: the calibration (its report).
    One(Box<Calibration>),
    /// Several sessions.
    Sessions(Box<SessionsCalibration>),
}

/// `bench calibrate` on files: the settings checked before any file is
/// read, the robot and data loaded, calibrated on one session or several
/// ([`crate::api::sessions`]), and the output set written into `out`, all
/// or nothing. A calibration the identification refused writes its report
/// (`report.json` marked failed, `report.md`; [`write_failed_calibration`])
/// and returns the error, whose innermost kind is [`Error::Refused`].
pub fn calibrate_files(
    files: &CalibrationFiles<'_>,
    settings: &CalibrateSettings,
    out: &Path,
) -> Result<Calibrated> {
    if files.sessions(settings) {
        let cal = calibrate_session_files(files, settings, out)?;
        write_sessions(&cal, out)?;
        return Ok(Calibrated::Sessions(Box::new(cal)));
    }
    settings.one_session()?;
    let source = files.data[0].display().to_string();
    settings.options(None, false)?;
    let units = settings.units()?;
    check_writable(out, true)?;
    let robot =
        Robot::load(files.robot, files.root, files.tip)?.with_urdf_root(settings.measuring_root()?);
    let data = load_measurements(&files.data[0], &robot, units)?;
    let verify = files
        .verify
        .map(|v| load_measurements(v, &robot, units))
        .transpose()?;
    let (data, verify) = selected_points(&data, verify.as_ref(), settings)?;
    match calibrate_selected(&robot, &data, verify.as_ref(), settings) {
        Ok(cal) => {
            write_calibration(&cal, &robot, out)?;
            Ok(Calibrated::One(Box::new(cal)))
        }
        Err(e) => {
            // A refused identification still reports, for the diagnosis.
            if matches!(e.innermost(), Error::Refused(_)) {
                let f = failed_calibration(&robot, &data, verify.as_ref(), settings, &e)?;
                write_failed_calibration(&f, out)?;
            }
            Err(Error::within(format!("calibrating on {source}"), e))
        }
    }
}

/// `bench calibrate` on several sessions' files: the settings checked,
/// the robot and the sessions loaded and calibrated
/// ([`calibrate_sessions`]); nothing is written ([`write_sessions`]), but
/// `out` is checked writable first.
fn calibrate_session_files(
    files: &CalibrationFiles<'_>,
    settings: &CalibrateSettings,
    out: &Path,
) -> Result<SessionsCalibration> {
    check_settings(settings, files.verify.is_some())?;
    check_distinct(files.data, settings)?;
    settings.units()?;
    check_writable(out, true)?;
    let robot = Robot::load(files.robot, files.root, files.tip)?;
    let sessions = load_sessions(files.data, &robot, settings)?;
    calibrate_sessions(&robot, &sessions, settings)
}
