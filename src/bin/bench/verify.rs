//! `bench verify`: a calibrated robot checked on new data (another day,
//! the instrument set up anew): base frame and points re-registered,
//! nothing else fitted, and the drift test of every joint's zero offset
//! (`calbench::identify::verify`).

use anyhow::Result;
use calbench::api::{self, Naming, VerificationFiles, VerifySettings};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct VerifyArgs {
    /// Output directory of `bench calibrate` (its calibrated.toml, the full
    /// calibrated model, is read), or a calibrated.toml itself.
    #[arg(long)]
    calibrated: PathBuf,
    /// The new measurements (every row is used, whatever its `split`).
    #[arg(long)]
    data: PathBuf,
    /// The nominal description, to compare with (optional).
    #[arg(long)]
    nominal: Option<PathBuf>,
    /// URDF root link of the nominal's measured chain.
    #[arg(long)]
    root: Option<String>,
    /// URDF tip link of the nominal's measured chain.
    #[arg(long)]
    tip: Option<String>,
    /// Length unit of the CSV file: m or mm.
    #[arg(long, default_value_t = VerifySettings::default().length_unit)]
    length_unit: String,
    /// Angle unit of the CSV file: rad or deg.
    #[arg(long, default_value_t = VerifySettings::default().angle_unit)]
    angle_unit: String,
    /// Measured points to use, 1-based, comma-separated; default: all.
    #[arg(long)]
    points: Option<String>,
    /// Accept joint values outside the description's limits.
    #[arg(long)]
    allow_outside_limits: bool,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// `bench verify`: flags → settings → [`api::verify_files`] → the summary.
pub(crate) fn run_verify(a: &VerifyArgs) -> Result<()> {
    let files = VerificationFiles {
        calibrated: &a.calibrated,
        data: &a.data,
        nominal: a.nominal.as_deref(),
        root: a.root.as_deref(),
        tip: a.tip.as_deref(),
    };
    let settings = VerifySettings {
        length_unit: a.length_unit.clone(),
        angle_unit: a.angle_unit.clone(),
        points: a.points.clone(),
        allow_outside_limits: a.allow_outside_limits,
        naming: Naming::Flags,
    };
    let v = api::verify_files(&files, &settings, &a.out)?;
    let r = &v.report;
    let c = &r.calibrated;
    out!(
        "verify: {} poses, {} points; calibrated, re-registered: RMS {:.4} mm, mean {:.4}, max {:.4}",
        c.poses,
        c.points,
        c.rms_mm,
        c.mean_mm,
        c.max_mm
    );
    if let Some(n) = &r.nominal {
        out!(
            "        nominal, re-registered:    RMS {:.4} mm, mean {:.4}, max {:.4}",
            n.rms_mm,
            n.mean_mm,
            n.max_mm
        );
    }
    let flagged: Vec<&str> = r
        .drift
        .iter()
        .filter(|d| d.flagged)
        .map(|d| d.joint.as_str())
        .collect();
    out!(
        "drift test: {}",
        if flagged.is_empty() {
            "no joint offset moved".to_string()
        } else {
            flagged.join(", ")
        }
    );
    for w in &r.warnings {
        say!("warning: {w}");
    }
    out!("wrote {}", a.out.display());
    Ok(())
}
