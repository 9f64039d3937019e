//! What `bench calibrate` prints: the calibration's summary on stdout,
//! its warnings on stderr.

use anyhow::Result;

/// The calibration's summary on stdout and its warnings on stderr.
pub(crate) fn print_calibration(r: &calbench::identify::report::Report) -> Result<()> {
    let not_significant = r
        .parameters
        .iter()
        .filter(|p| p.dropped == Some("not_significant"))
        .count();
    out!(
        "{}: code {} — rank {} of {} selected, {} unidentifiable, {} not significant, condition {:.1}, {} after {} iterations ({:.2} ms)",
        r.robot,
        r.code,
        r.rank,
        r.rank + r.unidentifiable.len() + not_significant,
        r.unidentifiable.len(),
        not_significant,
        r.condition_number,
        serde_json::to_string(&r.termination)?.trim_matches('"'),
        r.iterations,
        r.timing.identify_ms
    );
    out!(
        "identification: {} poses, RMS {:.4} mm (before {:.4} mm)",
        r.identification.poses,
        r.identification.rms_mm,
        r.identification.before.rms_mm
    );
    if let Some(v) = &r.verification {
        out!(
            "verification:   {} poses, RMS {:.4} mm, mean {:.4}, max {:.4} (before: RMS {:.4}, mean {:.4}, max {:.4})",
            v.after.poses,
            v.after.rms_mm,
            v.after.mean_mm,
            v.after.max_mm,
            v.before.rms_mm,
            v.before.mean_mm,
            v.before.max_mm
        );
    }
    out!(
        "selection: {} chose {} — {}",
        r.selection.method,
        r.selection.chosen,
        r.selection.reason
    );
    let a = &r.approach;
    let terms: Vec<String> = a
        .chosen
        .iter()
        .map(|j| {
            let t = a.tests.iter().find(|t| &t.joint == j);
            match t.and_then(|t| t.t) {
                Some(t) => format!("{j} (t = {t:.1})"),
                None => j.clone(),
            }
        })
        .collect();
    out!(
        "approach ({}): {}",
        a.mode,
        if terms.is_empty() {
            "no joint".to_string()
        } else {
            terms.join(", ")
        }
    );
    for w in &r.warnings {
        say!("warning ({}): {}", w.kind, w.message);
    }
    if !r.converged {
        say!(
            "warning: the identification did not converge ({:?})",
            r.termination
        );
    }
    Ok(())
}

/// A several-session calibration's summary on stdout.
pub(crate) fn print_sessions(s: &calbench::api::SessionsCalibration) {
    let report = &s.report;
    out!(
        "{}: code {} on {} sessions — rank {}, noise {:.4} mm",
        report.robot,
        s.code,
        report.sessions.len(),
        report.rank,
        report.sigma_hat_mm
    );
    for (k, e) in report.sessions.iter().enumerate() {
        let v = e.verification.map_or(String::new(), |v| {
            format!(", verification RMS {:.4} mm ({} poses)", v.rms_mm, v.poses)
        });
        out!(
            "session {} ({}): identification RMS {:.4} mm ({} poses){v}",
            k + 1,
            e.data,
            e.identification.rms_mm,
            e.identification.poses
        );
    }
    if let Some(v) = report.pooled_verification {
        out!(
            "verification, sessions pooled: RMS {:.4} mm, max {:.4}",
            v.rms_mm,
            v.max_mm
        );
    }
}
