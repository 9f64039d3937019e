//! Calibration through the front door: one session's data (a file, or
//! arrays) calibrated as the [`CalibrateSettings`] say, a refused one's
//! report, and the output set written all or nothing; `bench calibrate`'s
//! whole procedure on files is [`crate::api::calibrate_files()`].

use crate::api::{CalibrateSettings, Limits, Robot};
use crate::error::{Error, Result};
use crate::identify::checks::warnings::Warning;
use crate::identify::options::{CalibrateOptions, DataOrigin};
use crate::identify::pipeline::{Calibration, calibrate_from};
use crate::io::measurements::{Measurements, Split};
use crate::io::output_set::{check_writable, commit};
use crate::model::urdf::missing_drive;
use crate::report::calibration::{CALIBRATE_OUTPUTS, render};
pub use crate::report::failed_calibration::FailedCalibration;
use std::path::Path;

/// Calibrates `robot` on the identification rows of `data`, verified on its
/// verification rows and on every row of `verify` (same points per pose),
/// as `settings` say ([`CalibrateSettings`]: one session; its `points`
/// choose the data's measured points, its limits setting whether joint
/// values outside the description's limits are an error). The robot's
/// single point stands for all of the data's points
/// ([`Robot::with_points`]). Returns the calibration; nothing is written
/// ([`write_calibration`]).
pub fn calibrate(
    robot: &Robot,
    data: &Measurements,
    verify: Option<&Measurements>,
    settings: &CalibrateSettings,
) -> Result<Calibration> {
    let (data, verify) = selected_points(data, verify, settings)?;
    calibrate_selected(robot, &data, verify.as_ref(), settings)
}

/// [`calibrate`] on data whose points are chosen already.
pub(crate) fn calibrate_selected(
    robot: &Robot,
    data: &Measurements,
    verify: Option<&Measurements>,
    settings: &CalibrateSettings,
) -> Result<Calibration> {
    settings.one_session()?;
    let opts = settings.options(Some(&robot.joint_names()), false)?;
    calibrate_with(robot, data, verify, &opts, settings.limits())
}

/// The data and verification data with the measured points `settings`
/// choose (all without a `points` setting).
pub(crate) fn selected_points(
    data: &Measurements,
    verify: Option<&Measurements>,
    settings: &CalibrateSettings,
) -> Result<(Measurements, Option<Measurements>)> {
    let mut data = data.clone();
    let mut verify = verify.cloned();
    if let Some(spec) = &settings.points {
        let option = settings.name("points");
        data.select_points(spec, &option)?;
        if let Some(v) = &mut verify {
            v.select_points(spec, &option)?;
        }
    }
    Ok((data, verify))
}

/// [`calibrate`] with the procedure's options as they are (a program that
/// sets what the settings do not: the fold seed, the k grid, no
/// diagnostics); the data name themselves ([`DataOrigin`]).
pub fn calibrate_with(
    robot: &Robot,
    data: &Measurements,
    verify: Option<&Measurements>,
    opts: &CalibrateOptions,
    limits: Limits,
) -> Result<Calibration> {
    let ident = data.of(Split::Ident);
    let mut verif = data.of(Split::Verif);
    let poly = &robot.model.polygon;
    if limits == Limits::Check {
        data.check_limits(poly)?;
    }
    // Where each verification observation came from, in order, and the
    // units the messages quote joint values in.
    let mut origin = DataOrigin {
        source: data.file.clone(),
        verify_files: vec![(verif.len(), data.file.clone())],
        units: data.units,
    };
    if let Some(v) = verify {
        if limits == Limits::Check {
            v.check_limits(poly)?;
        }
        origin.verify_files.push((v.rows.len(), v.file.clone()));
        if v.points != data.points {
            return Err(Error::Input(format!(
                "{}: {} measured points per pose, {} has {}",
                v.file, v.points, data.file, data.points
            )));
        }
        verif.extend(v.rows.iter().map(|(_, o)| o.clone()));
    }
    let r = robot.with_points(&data.point_numbers, &data.file)?;
    let mut cal = calibrate_from(r.model, &ident, &verif, opts, &origin)?;
    cal.point_numbers = data.point_numbers.clone();
    for o in &mut cal.report.outliers {
        o.point = cal
            .point_numbers
            .get(o.point - 1)
            .copied()
            .unwrap_or(o.point);
    }
    // A TOML robot's calibrated.urdf (kinematic codes) writes what the
    // description does not give as 0.
    let missing = missing_drive(&robot.model.polygon);
    if robot.urdf.is_none() && cal.report.purely_kinematic && !missing.is_empty() {
        cal.report.warnings.push(Warning::new(
            "urdf_limits",
            format!(
                "calibrated.urdf: {} has no effort and velocity for joint(s) {}: written as effort=\"0\" velocity=\"0\" (URDF needs both; a planner reads 0 as a joint that cannot move): add 'effort' and 'velocity' to those [[joints]]",
                robot.source,
                missing.join(", ")
            ),
            serde_json::json!({ "joints": missing }),
        ));
    }
    Ok(cal)
}

/// The report of a calibration that `error` refused (docs/guide/calibrate.md, "What `bench
/// calibrate` does"): the robot, the data and the options it was asked
/// with, and why it stopped.
pub fn failed_calibration(
    robot: &Robot,
    data: &Measurements,
    verify: Option<&Measurements>,
    settings: &CalibrateSettings,
    error: &Error,
) -> Result<FailedCalibration> {
    let opts = settings.options(Some(&robot.joint_names()), false)?;
    let count = |s: Split| data.rows.iter().filter(|r| r.0 == s).count();
    let groups = if opts.auto_groups.is_empty() {
        opts.groups.code()
    } else {
        let codes: Vec<String> = opts.auto_groups.iter().map(|g| g.code()).collect();
        format!("auto (the evidence's choice among {})", codes.join(", "))
    };
    Ok(FailedCalibration {
        version: env!("CARGO_PKG_VERSION").to_string(),
        status: "failed",
        robot: robot.source.clone(),
        data: data.file.clone(),
        verify: verify.map(|v| v.file.clone()),
        identification_poses: count(Split::Ident),
        verification_poses: count(Split::Verif) + verify.map_or(0, |v| v.rows.len()),
        groups,
        select: opts.select.name().to_string(),
        error: error.to_string(),
    })
}

/// Writes a refused calibration's report (`report.json` marked failed,
/// `report.md`) into `dir`, all or nothing; every other file of an earlier
/// calibration there goes, so no calibrated description is left beside it.
pub fn write_failed_calibration(f: &FailedCalibration, dir: &Path) -> Result<()> {
    check_writable(dir, true)?;
    let files = crate::report::failed_calibration::render(f)?;
    commit(dir, &files, &CALIBRATE_OUTPUTS)
}

/// The output files of a calibration (file name, contents; docs/guide/calibrate.md, "What
/// `bench calibrate` does"), rendered without writing.
pub fn calibration_outputs(cal: &Calibration, robot: &Robot) -> Result<Vec<(String, String)>> {
    render(cal, robot.urdf.as_ref(), robot.measuring_root)
}

/// Writes a calibration's output set into `dir`, all or nothing (a
/// directory of earlier outputs is replaced only once every file is ready).
pub fn write_calibration(cal: &Calibration, robot: &Robot, dir: &Path) -> Result<()> {
    check_writable(dir, true)?;
    let files = calibration_outputs(cal, robot)?;
    commit(dir, &files, &CALIBRATE_OUTPUTS)
}
