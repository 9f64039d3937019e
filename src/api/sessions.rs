//! One robot measured in several sessions through the front door (`bench
//! calibrate --data a.csv --data b.csv`, or one file `--split-at` a line):
//! the sessions' data checked and loaded, calibrated at once
//! ([`crate::identify::sessions`]) and the output set written.

use crate::api::{CalibrateSettings, Robot, load_measurements};
use crate::error::{Error, Result};
use crate::identify::options::Select;
use crate::identify::sessions::{Session, SessionCalibration, SessionsReport};
use crate::io::measurements::{Measurements, Split};
use crate::io::output_set::{check_writable, commit};
use crate::report::sessions::{SESSIONS_OUTPUTS, render_sessions};
use std::path::{Path, PathBuf};

/// A several-session calibration with its report and the code it fitted.
#[derive(Debug)]
pub struct SessionsCalibration {
    /// The calibration.
    pub cal: SessionCalibration,
    /// Its report (`report.json`).
    pub report: SessionsReport,
    /// The code identified.
    pub code: String,
}

/// The settings that several sessions cannot follow, refused before any
/// file is read: groups `auto` (the pooled fit's evidence is not
/// computed), `select` cv or map, an extra verification file, outlier
/// rejection, an unknown `per_session`.
pub(crate) fn check_settings(settings: &CalibrateSettings, verify: bool) -> Result<()> {
    let bad = |m: String| Err(Error::Option(m));
    let n = |k: &str| settings.name(k);
    if settings.groups_or_default(true).trim() == "auto" {
        return bad(format!(
            "{g} auto: with several sessions the evidence of the pooled fit is not computed; give a code ({g} 00101), chosen e.g. by `{g} auto` on one session",
            g = n("groups")
        ));
    }
    let opts = settings.options(None, true)?;
    if matches!(opts.select, Select::Cv | Select::Map) {
        return bad(format!(
            "{} {} is not available with several {} files (sessions)",
            n("select"),
            opts.select.name(),
            n("data")
        ));
    }
    if verify {
        return bad(format!(
            "{} with several {} files: give each session's verification poses as rows with split = verif in its file",
            n("verify"),
            n("data")
        ));
    }
    // The outlier analysis of one file is not done across sessions: say so
    // rather than ignore the setting.
    if settings.outliers == "reject" {
        return bad(format!(
            "{} reject is not available with several sessions (the sessions' residuals are not analysed for outliers): calibrate each session's file alone with {} report to find them",
            n("outliers"),
            n("outliers")
        ));
    }
    settings.per_session_offsets()?;
    Ok(())
}

/// The sessions' measurements: one per data file, or the one file split at
/// `settings.split_at` ([`Measurements::split_at`]), checked distinct first. The same file twice
/// (or a copy of it) is refused: every pose would count twice.
pub(crate) fn load_sessions(
    data: &[PathBuf],
    robot: &Robot,
    settings: &CalibrateSettings,
) -> Result<Vec<Measurements>> {
    let units = settings.units()?;
    if let Some(line) = settings.split_at {
        if data.len() != 1 {
            return Err(Error::Option(format!(
                "{} splits one {} file into two sessions: give one file, not {}",
                settings.name("split_at"),
                settings.name("data"),
                data.len()
            )));
        }
        let m = load_measurements(&data[0], robot, units)?;
        return Ok(m.split_at(line, &settings.name("split_at"))?.to_vec());
    }
    data.iter()
        .map(|d| load_measurements(d, robot, units))
        .collect()
}

/// The same data file given twice (or a copy of it): an error naming both
/// sessions.
pub(crate) fn check_distinct(data: &[PathBuf], settings: &CalibrateSettings) -> Result<()> {
    if settings.split_at.is_some() {
        return Ok(());
    }
    let canon = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    let contents: Vec<Option<Vec<u8>>> = data.iter().map(|d| std::fs::read(d).ok()).collect();
    for (i, d) in data.iter().enumerate() {
        if let Some(k) = data[..i].iter().enumerate().position(|(k, e)| {
            canon(e) == canon(d) || (contents[k].is_some() && contents[k] == contents[i])
        }) {
            return Err(Error::Option(format!(
                "{} {}: the same data as session {} (sessions {} and {}): every pose would count twice",
                settings.name("data"),
                d.display(),
                k + 1,
                k + 1,
                i + 1
            )));
        }
    }
    Ok(())
}

/// Identifies one robot on several sessions' measurements at once (each
/// session its own measuring frame, and its own measured points unless
/// `settings.shared_points`), the groups and selection `settings` give
/// (`rank`: every numerically identifiable parameter, `k = 0`), each
/// session verified on its verification rows. Every session's points
/// (after `settings.points`) must be as many as the first's.
pub fn calibrate_sessions(
    robot: &Robot,
    sessions: &[Measurements],
    settings: &CalibrateSettings,
) -> Result<SessionsCalibration> {
    check_settings(settings, false)?;
    let Some(first) = sessions.first() else {
        return Err(Error::Input("no session".into()));
    };
    let opts = settings.options(Some(&robot.joint_names()), true)?;
    let mut picked = Vec::with_capacity(sessions.len());
    let mut points: Option<Vec<usize>> = None;
    for m in sessions {
        let mut m = m.clone();
        if let Some(spec) = &settings.points {
            m.select_points(spec, &settings.name("points"))?;
        }
        match &points {
            None => points = Some(m.point_numbers.clone()),
            Some(n) if n.len() != m.points => {
                return Err(Error::Input(format!(
                    "{}: {} measured points per pose, {} has {}",
                    m.file,
                    m.points,
                    first.file,
                    n.len()
                )));
            }
            _ => {}
        }
        if settings.limits() == crate::api::Limits::Check {
            m.check_limits(&robot.model.polygon)?;
        }
        picked.push(Session {
            ident: m.of(Split::Ident),
            verif: m.of(Split::Verif),
        });
    }
    let names: Vec<String> = sessions.iter().map(|m| m.file.clone()).collect();
    let model = robot
        .with_points(&points.unwrap_or_else(|| vec![1]), &names[0])?
        .model;
    let cal = crate::identify::sessions::calibrate_sessions(
        &model,
        &picked,
        !settings.shared_points,
        settings.per_session_offsets()?,
        opts.groups,
        &opts.gn,
        &opts.supported_significance(),
    )
    .map_err(|e| Error::within(format!("calibrating on {} sessions", picked.len()), e))?;
    let report = cal.report(&names);
    Ok(SessionsCalibration {
        cal,
        report,
        code: opts.groups.code(),
    })
}

/// Writes a several-session calibration's output set (`report.json`,
/// `report.md`, `calibrated.toml`) into `dir`, all or nothing.
pub fn write_sessions(s: &SessionsCalibration, dir: &Path) -> Result<()> {
    check_writable(dir, true)?;
    let files = render_sessions(&s.cal, &s.report, &s.code)?;
    commit(dir, &files, &SESSIONS_OUTPUTS)
}
