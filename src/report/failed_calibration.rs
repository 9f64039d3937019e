//! The report of a calibration that was refused (`bench calibrate` when the
//! identification stops: an implausible correction, no accepted candidate,
//! data in the wrong units): `report.json` marked `"status": "failed"` and
//! `report.md`, saying on what data and with which options it failed and
//! why, with the advice of the refusal — and no calibrated description.

use crate::error::Result;
use crate::helpers::json;
use crate::report::table::Table;
use serde::Serialize;
use std::fmt::Write as _;

/// What a refused calibration was asked to do, and why it stopped.
#[derive(Debug, Clone, Serialize)]
pub struct FailedCalibration {
    /// calbench's version.
    pub version: String,
    /// Always `failed`: nothing was calibrated.
    pub status: &'static str,
    /// The robot description's file.
    pub robot: String,
    /// The identification data's file.
    pub data: String,
    /// The verification data's file, if any.
    pub verify: Option<String>,
    /// Identification poses given.
    pub identification_poses: usize,
    /// Verification poses given.
    pub verification_poses: usize,
    /// The groups asked for (a code, or the candidate codes of the
    /// evidence's choice).
    pub groups: String,
    /// The model selection (`--select`).
    pub select: String,
    /// Why it stopped, with the advice for the parameter's kind.
    pub error: String,
}

/// `report.json` and `report.md` of a refused calibration.
pub fn render(f: &FailedCalibration) -> Result<Vec<(String, String)>> {
    let mut md = String::new();
    let _ = writeln!(md, "# Calibration failed\n");
    let _ = writeln!(
        md,
        "No calibrated description was written: the identification refused.\n"
    );
    let _ = writeln!(md, "**Why:** {}\n", f.error);
    let mut t = Table::new(&["", ""]);
    t.row(vec!["robot".into(), format!("`{}`", f.robot)]);
    t.row(vec![
        "data".into(),
        format!(
            "`{}` ({} identification poses)",
            f.data, f.identification_poses
        ),
    ]);
    t.row(vec![
        "verification".into(),
        match &f.verify {
            Some(v) => format!("`{v}` ({} poses)", f.verification_poses),
            None => format!("{} poses of the data", f.verification_poses),
        },
    ]);
    t.row(vec!["groups".into(), f.groups.clone()]);
    t.row(vec!["selection".into(), f.select.clone()]);
    md.push_str(&t.markdown());
    let _ = writeln!(md, "\ncalbench {}", f.version);
    Ok(vec![
        ("report.json".into(), json(f)?),
        ("report.md".into(), md),
    ])
}
