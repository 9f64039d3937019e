//! The output set of `bench verify`: `report.json` (the [`VerifyReport`]),
//! `report.md` and `residuals.csv` (per measured point, the calibrated
//! model's error after re-registration and, with a nominal robot, the
//! nominal one's).

use crate::error::Result;
use crate::identify::stats::ErrorStats;
use crate::identify::verify::{Verification, VerifyReport};
use crate::report::table::Table;
use std::fmt::Write;

/// Every file `bench verify` writes.
pub const VERIFY_OUTPUTS: [&str; 3] = ["report.json", "report.md", "residuals.csv"];

/// The output files of a verification: (file name, contents).
pub fn render_verification(v: &Verification) -> Result<Vec<(String, String)>> {
    let json = crate::helpers::json(&v.report)?;
    Ok(vec![
        ("report.json".into(), json),
        ("report.md".into(), markdown(&v.report)),
        ("residuals.csv".into(), residuals_csv(v)),
    ])
}

fn stats_cells(label: &str, e: &ErrorStats) -> Vec<String> {
    vec![
        label.to_string(),
        e.poses.to_string(),
        e.points.to_string(),
        format!("{:.4}", e.rms_mm),
        format!("{:.4}", e.mean_mm),
        format!("{:.4}", e.max_mm),
        format!("{:.4}", e.p95_mm),
    ]
}

/// `report.md`.
fn markdown(r: &VerifyReport) -> String {
    let mut s = format!(
        "# Verification of {} on {}\n\ncalbench {}. The base frame and the measured points are re-registered on these data; nothing else is fitted.\n\n",
        r.robot, r.data, r.version
    );
    let mut t = Table::new(&["model (mm)", "poses", "norms", "RMS", "mean", "max", "p95"]);
    t.row(stats_cells("calibrated, re-registered", &r.calibrated));
    if let Some(c) = &r.without_outliers {
        t.row(stats_cells(
            &format!(
                "calibrated, without the {} flagged point{}",
                r.outliers.len(),
                if r.outliers.len() == 1 { "" } else { "s" }
            ),
            c,
        ));
    }
    if let Some(n) = &r.nominal {
        t.row(stats_cells("nominal, re-registered", n));
    }
    s.push_str(&t.markdown());
    let _ = writeln!(
        s,
        "\nNoise per coordinate of the calibrated fit: {:.4} mm.\n",
        r.sigma_hat_mm
    );
    let _ = writeln!(
        s,
        "## Drift test\n\nEach joint's zero offset identified beside the registration and the offsets flagged before it (forward selection); flagged above |t| = {} (family-wise {}).\n",
        r.drift_threshold
            .map_or("–".to_string(), |t| format!("{t:.2}")),
        r.drift_alpha
    );
    let mut d = Table::new(&["joint", "offset", "change", "std", "t", "flagged"]);
    for x in &r.drift {
        let unit = |v: f64| {
            if x.parameter.ends_with(".d") {
                format!("{:+.4} mm", v * 1e3)
            } else {
                format!("{:+.5}°", v.to_degrees())
            }
        };
        d.row(vec![
            format!("`{}`", x.joint),
            format!("`{}`", x.parameter),
            x.change.map_or_else(
                || match &x.absorbed_by {
                    Some(by) => format!("not testable (absorbed by `{by}`)"),
                    None => "not testable".into(),
                },
                unit,
            ),
            x.std.map_or("–".into(), |v| {
                unit(v).trim_start_matches('+').to_string()
            }),
            x.t.map_or("–".into(), |t| format!("{t:+.2}")),
            if x.flagged { "**yes**" } else { "no" }.to_string(),
        ]);
    }
    s.push_str(&d.markdown());
    if !r.warnings.is_empty() {
        s.push_str("\n## Warnings\n\n");
        for w in &r.warnings {
            let _ = writeln!(s, "- {w}");
        }
    }
    s
}

/// `residuals.csv`: per measured point, the calibrated model's error (norm
/// and components, mm) and the nominal model's norm (empty without one).
fn residuals_csv(v: &Verification) -> String {
    let mut s = String::from("line,point,calibrated_mm,ex_mm,ey_mm,ez_mm,nominal_mm\n");
    for (line, k, e, n) in &v.residuals {
        let norm = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        let _ = writeln!(
            s,
            "{line},{k},{:.6},{:.6},{:.6},{:.6},{}",
            norm * 1e3,
            e[0] * 1e3,
            e[1] * 1e3,
            e[2] * 1e3,
            n.map_or(String::new(), |n| format!("{:.6}", n * 1e3))
        );
    }
    s
}
