//! `bench verify`: a calibrated robot checked on new data (another day,
//! the instrument set up anew): base frame and points re-registered,
//! nothing else fitted, and the drift test of every joint's zero offset
//! (`calbench::identify::verify`).

use crate::common::{RobotArgs, point_selection};
use anyhow::{Context, Result, bail};
use calbench::identify::gauss_newton::GnOptions;
use calbench::identify::verify::verify;
use calbench::io::measurements::{Units, check_limits, read_csv};
use calbench::io::output_set::{check_writable, commit};
use calbench::model::KinematicModel;
use calbench::model::robot_toml::load_robot;
use calbench::report::verification::{VERIFY_OUTPUTS, render_verification};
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
    #[arg(long, default_value = "m")]
    length_unit: String,
    /// Angle unit of the CSV file: rad or deg.
    #[arg(long, default_value = "rad")]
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

pub(crate) fn run_verify(a: &VerifyArgs) -> Result<()> {
    let units = Units::parse(&a.length_unit, &a.angle_unit)?;
    check_writable(&a.out, true)?;
    let cal_file = if a.calibrated.is_dir() {
        a.calibrated.join("calibrated.toml")
    } else {
        a.calibrated.clone()
    };
    let poly = load_robot(&cal_file, None, None)?;
    let mut data = read_csv(&a.data, &poly, units)?;
    let file = a.data.display().to_string();
    if let Some(s) = &a.points {
        data.keep_points(&point_selection(s, data.points, &file)?);
    }
    if data.points != poly.tools.len() {
        bail!(
            "{file}: {} measured points per pose, {} describes {} (choose them with --points)",
            data.points,
            cal_file.display(),
            poly.tools.len()
        );
    }
    let obs: Vec<_> = data.rows.into_iter().map(|r| r.1).collect();
    if !a.allow_outside_limits {
        check_limits(&obs, &poly, &file)?;
    }
    let model = KinematicModel::new(poly, &cal_file.display().to_string())?;
    let nominal = match &a.nominal {
        Some(n) => {
            let mut np = RobotArgs {
                robot: n.clone(),
                root: a.root.clone(),
                tip: a.tip.clone(),
            }
            .load()?;
            let names = |p: &calbench::model::polygon::Polygon| -> Vec<String> {
                p.joints.iter().map(|j| j.name.clone()).collect()
            };
            if names(&np) != names(&model.polygon) {
                bail!(
                    "{}: joints {:?}, the calibrated robot has {:?}",
                    n.display(),
                    names(&np),
                    names(&model.polygon)
                );
            }
            if np.tools.len() == 1 && data.points > 1 {
                np.tools = model.polygon.tools.clone();
            }
            Some(KinematicModel::new(np, &n.display().to_string())?)
        }
        None => None,
    };
    let v = verify(&model, nominal.as_ref(), &obs, &file, &GnOptions::default())
        .with_context(|| format!("verifying {}", cal_file.display()))?;
    let files = render_verification(&v)?;
    commit(&a.out, &files, &VERIFY_OUTPUTS)?;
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
