//! The output set of `bench calibrate` with several `--data` files (one
//! measuring session each): `report.json` (the [`SessionsReport`]),
//! `report.md` and `calibrated.toml` (the robot, registered in the first
//! session's measuring frame; every group, as for one session).

use crate::error::Result;
use crate::identify::sessions::{SessionCalibration, SessionsReport};
use crate::identify::stats::ErrorStats;
use crate::model::robot_toml::to_toml_string;
use crate::report::table::Table;
use std::fmt::Write;

/// Every file a several-session calibration writes.
pub const SESSIONS_OUTPUTS: [&str; 3] = ["report.json", "report.md", "calibrated.toml"];

/// The output files: (file name, contents).
pub fn render_sessions(
    cal: &SessionCalibration,
    report: &SessionsReport,
    code: &str,
) -> Result<Vec<(String, String)>> {
    let json = crate::helpers::json(report)?;
    let (m, p) = cal.stack.session(0, &cal.fit.gn.p);
    let header = format!(
        "Calibrated by calbench {} (code {code}) on {} sessions.\nUnits: m, rad; joint axes and points at the zero position in the robot frame;\n[base] is the robot frame in the first session's measuring frame ({}).",
        report.version,
        report.sessions.len(),
        report.sessions[0].data
    );
    Ok(vec![
        ("report.json".into(), json),
        ("report.md".into(), markdown(report, code)),
        (
            "calibrated.toml".into(),
            to_toml_string(&m.to_polygon(&p), &header),
        ),
    ])
}

fn cells(label: String, e: &ErrorStats) -> Vec<String> {
    vec![
        label,
        e.poses.to_string(),
        e.points.to_string(),
        format!("{:.4}", e.rms_mm),
        format!("{:.4}", e.mean_mm),
        format!("{:.4}", e.max_mm),
    ]
}

fn markdown(r: &SessionsReport, code: &str) -> String {
    let mut s = format!(
        "# Calibration of {} on {} sessions (code {code})\n\ncalbench {}. The robot's parameters are shared; every session has its own measuring frame (and points, unless `--shared-points`). Rank {}, noise per coordinate {:.4} mm.\n\n",
        r.robot,
        r.sessions.len(),
        r.version,
        r.rank,
        r.sigma_hat_mm
    );
    let mut t = Table::new(&["set (mm)", "poses", "norms", "RMS", "mean", "max"]);
    for (k, e) in r.sessions.iter().enumerate() {
        t.row(cells(
            format!("session {} identification ({})", k + 1, e.data),
            &e.identification,
        ));
        if let Some(v) = &e.verification {
            t.row(cells(format!("session {} verification", k + 1), v));
        }
    }
    if let Some(v) = &r.pooled_verification {
        t.row(cells("verification, sessions pooled".into(), v));
    }
    s.push_str(&t.markdown());
    if !r.unidentifiable.is_empty() {
        let _ = writeln!(s, "\nUnidentifiable: {}.", r.unidentifiable.join(", "));
    }
    if !r.not_significant.is_empty() {
        let _ = writeln!(s, "\nNot significant: {}.", r.not_significant.join(", "));
    }
    s
}
