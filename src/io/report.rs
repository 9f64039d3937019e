//! Writing a calibration's outputs: `report.json`, `report.md`,
//! `calibrated.toml` and (for purely kinematic models) `calibrated.urdf`.
//! Everything is rendered in memory first, so that a failure leaves no
//! partial output.

use crate::calibrate::Calibration;
use crate::error::{Error, Result};
use crate::identify::problem::CalibrationProblem;
use crate::identify::report::Report;
use crate::identify::stats::ErrorStats;
use crate::model::describe::to_toml_string;
use crate::model::urdf::to_urdf_string;
use std::fmt::Write;
use std::path::Path;

/// The rendered output files of a calibration: (file name, contents).
pub fn render(cal: &Calibration) -> Result<Vec<(String, String)>> {
    let json = serde_json::to_string_pretty(&cal.report)
        .map_err(|e| Error::Numerics(format!("cannot serialise the report: {e}")))?;
    let poly = cal.model.to_polygon(&cal.p);
    let header = format!(
        "Calibrated by calbench {} (code {}, groups {}).\nUnits: m, rad; joint axes and points at the zero position in the robot frame;\n[base] is the robot frame in the measuring frame.",
        cal.report.version,
        cal.report.code,
        cal.report.groups.join(", ")
    );
    let mut files = vec![
        ("report.json".to_string(), json + "\n"),
        ("report.md".to_string(), markdown(&cal.report)),
        (
            "calibrated.toml".to_string(),
            to_toml_string(&poly, &header),
        ),
    ];
    files.push(("residuals.csv".to_string(), residuals_csv(cal)));
    // A URDF holds geometry only: written when the model is purely kinematic.
    if cal.report.purely_kinematic {
        files.push((
            "calibrated.urdf".to_string(),
            to_urdf_string(&cal.model, &cal.p),
        ));
    }
    Ok(files)
}

/// Per measured point, the error before and after calibration (mm):
/// `set,line,point,before_mm,after_mm,ex_mm,ey_mm,ez_mm` (e = predicted − measured, after).
pub fn residuals_csv(cal: &Calibration) -> String {
    let mut s = String::from("set,line,point,before_mm,after_mm,ex_mm,ey_mm,ez_mm\n");
    for (set, obs) in [("ident", &cal.ident), ("verif", &cal.verif)] {
        let mut before = Vec::new();
        let mut after = Vec::new();
        // One problem per set: its static loads are computed once for both.
        let pb = CalibrationProblem::new(&cal.model, obs);
        pb.residuals_m(&cal.p_before, &mut before);
        pb.residuals_m(&cal.p, &mut after);
        let mut row = 0;
        for o in obs.iter() {
            for (k, m) in o.points.iter().enumerate() {
                if m.is_none() {
                    continue;
                }
                let b = &before[row..row + 3];
                let a = &after[row..row + 3];
                let norm = |v: &[f64]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() * 1e3;
                let _ = writeln!(
                    s,
                    "{set},{},{},{:.6},{:.6},{:.6},{:.6},{:.6}",
                    o.line,
                    k + 1,
                    norm(b),
                    norm(a),
                    a[0] * 1e3,
                    a[1] * 1e3,
                    a[2] * 1e3
                );
                row += 3;
            }
        }
    }
    s
}

/// Writes rendered files into `dir` (created if needed). Each file is written
/// to a temporary name and renamed, so an interrupted run leaves no
/// half-written result file.
pub fn write_all(dir: &Path, files: &[(String, String)]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display().to_string(), e))?;
    for (name, text) in files {
        let path = dir.join(name);
        let tmp = dir.join(format!(".{name}.tmp"));
        std::fs::write(&tmp, text).map_err(|e| Error::io(tmp.display().to_string(), e))?;
        std::fs::rename(&tmp, &path).map_err(|e| Error::io(path.display().to_string(), e))?;
    }
    Ok(())
}

fn stats_row(s: &mut String, label: &str, e: &ErrorStats) {
    let _ = writeln!(
        s,
        "| {label} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
        e.poses, e.points, e.rms_mm, e.mean_mm, e.std_mm, e.max_mm, e.p95_mm
    );
}

/// The Markdown report.
pub fn markdown(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Calibration report: {}\n", r.robot);
    let _ = writeln!(
        s,
        "calbench {} · code `{}` ({}) · termination `{}` after {} iterations · identification {:.2} ms\n",
        r.version,
        r.code,
        r.groups.join(", "),
        serde_json::to_string(&r.termination)
            .unwrap_or_default()
            .trim_matches('"'),
        r.iterations,
        r.timing.identify_ms
    );
    let _ = writeln!(
        s,
        "## Accuracy (3-D error norm of every measured point, mm)\n"
    );
    let _ = writeln!(s, "| set | poses | points | RMS | mean | std | max | p95 |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    stats_row(&mut s, "identification, before", &r.identification.before);
    let id = &r.identification;
    let _ = writeln!(
        s,
        "| identification, after | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
        id.poses, id.points, id.rms_mm, id.mean_mm, id.std_mm, id.max_mm, id.p95_mm
    );
    if let Some(v) = &r.verification {
        stats_row(&mut s, "verification, before", &v.before);
        stats_row(&mut s, "verification, after", &v.after);
    }
    let _ = writeln!(
        s,
        "\n\"Before\" is the nominal model with only the base frame and the measured points fitted. Estimated measurement noise σ = {:.4} mm per coordinate.\n",
        id.sigma_mm
    );
    let _ = writeln!(s, "## Identifiability\n");
    let _ = writeln!(
        s,
        "Pseudo-rank {} (tolerance {:e} on |R_jj| of the scaled Jacobian); condition number of the scaled Jacobian of the identified parameters {:.1}.\n",
        r.rank, r.rank_tolerance, r.condition_number
    );
    if r.unidentifiable.is_empty() {
        let _ = writeln!(s, "All selected parameters are identifiable.\n");
    } else {
        let _ = writeln!(
            s,
            "Unidentifiable (kept at their start values): {}.\n",
            r.unidentifiable
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if !r.correlations.is_empty() {
        let _ = writeln!(s, "Strongly correlated pairs (|r| > 0.95):\n");
        for c in &r.correlations {
            let _ = writeln!(s, "- `{}` – `{}`: {:.4}", c.a, c.b, c.r);
        }
        let _ = writeln!(s);
    }
    for w in &r.warnings {
        let _ = writeln!(s, "> warning: {w}\n");
    }
    for w in &r.model_notes {
        let _ = writeln!(s, "> model: {w}\n");
    }
    for b in r.backlash_excluded.iter().filter(|b| b.poses > 0) {
        let _ = writeln!(
            s,
            "> backlash: {} of {} identification poses load joint '{}' below the threshold and do not inform its backlash\n",
            b.poses, r.identification.poses, b.joint
        );
    }
    if !r.purely_kinematic {
        let _ = writeln!(
            s,
            "The calibrated model is not purely kinematic: no calibrated.urdf is written (calibrated.toml holds every group).\n"
        );
    }
    let _ = writeln!(s, "## Parameters (m, rad)\n");
    let _ = writeln!(s, "| name | group | nominal | value | std | identified |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for p in &r.parameters {
        let _ = writeln!(
            s,
            "| `{}` | {} | {:.9} | {:.9} | {} | {} |",
            p.name,
            p.group,
            p.nominal,
            p.value,
            p.std
                .map(|v| format!("{v:.3e}"))
                .unwrap_or_else(|| "–".into()),
            if p.identified { "yes" } else { "no" }
        );
    }
    let b = &r.base_frame;
    let _ = writeln!(
        s,
        "\nRobot frame in the measuring frame: xyz = [{:.6}, {:.6}, {:.6}] m, rpy = [{:.6}, {:.6}, {:.6}] rad.",
        b.xyz[0], b.xyz[1], b.xyz[2], b.rpy[0], b.rpy[1], b.rpy[2]
    );
    s
}
