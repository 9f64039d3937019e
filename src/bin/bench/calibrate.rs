//! `bench calibrate`: flags into the library's settings, one session.

use crate::calibrate_summary::{print_calibration, print_sessions};
use crate::common::RobotArgs;
use anyhow::Result;
use calbench::api::{self, CalibrateSettings, Calibrated, CalibrationFiles, Naming};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct CalibrateArgs {
    #[command(flatten)]
    pub(crate) robot: RobotArgs,
    /// Measurement CSV (rows with split = verif are verification poses).
    /// Given several times: one measuring session per file (the robot
    /// shared, each session with its own measuring frame and points).
    #[arg(long, required = true)]
    pub(crate) data: Vec<PathBuf>,
    /// With several --data: the measured points are the same in every
    /// session (markers not re-mounted); default: each session its own.
    #[arg(long)]
    pub(crate) shared_points: bool,
    /// Split the one --data file at this line into two sessions (lines
    /// count from the header's, 1): the rows before it and the rows from it
    /// on, each with its own base frame and points (a step the report
    /// names, the robot bumped or the instrument moved, then fits as two
    /// set-ups).
    #[arg(long)]
    pub(crate) split_at: Option<usize>,
    /// With sessions: `offsets` gives every session beyond the first its
    /// own joint zero offsets (`s2.j3.theta`: a joint re-homed between the
    /// sessions), identified with the shared parameters.
    #[arg(long)]
    pub(crate) per_session: Option<String>,
    /// Extra verification CSV (all its rows are verification poses).
    #[arg(long)]
    pub(crate) verify: Option<PathBuf>,
    /// Groups to identify: names (kinematic,joint_elasticity), a bit code
    /// (00001), or auto: the code among --auto-groups with the highest
    /// evidence of the identification data (ties within 1 nat to the
    /// smaller model). Default: auto; kinematic with several sessions.
    #[arg(long)]
    pub(crate) groups: Option<String>,
    /// Codes among which `--groups auto` chooses, comma-separated.
    #[arg(long, default_value_t = CalibrateSettings::default().auto_groups)]
    pub(crate) auto_groups: String,
    /// Root of calibrated.urdf (URDF input): robot (the file's own root
    /// link, so the file drops into a TF tree; the registered base is in
    /// calibration.yaml) or measuring (a measuring_frame link above it).
    #[arg(long, default_value_t = CalibrateSettings::default().urdf_root)]
    pub(crate) urdf_root: String,
    /// Length unit of the CSV files: m or mm.
    #[arg(long, default_value_t = CalibrateSettings::default().length_unit)]
    pub(crate) length_unit: String,
    /// Angle unit of the CSV files: rad or deg.
    #[arg(long, default_value_t = CalibrateSettings::default().angle_unit)]
    pub(crate) angle_unit: String,
    /// Pseudo-rank tolerance on |R_jj| of the scaled Jacobian (µm per scale unit).
    #[arg(long, default_value_t = CalibrateSettings::default().rank_tolerance)]
    pub(crate) rank_tolerance: f64,
    /// Model selection: rank (numerical only), significance (statistically
    /// supported rank), cv (cross-validated choice of groups and k) or map
    /// (prior-informed, the prior's weight from the evidence).
    #[arg(long, default_value_t = CalibrateSettings::default().select)]
    pub(crate) select: String,
    /// Significance factor k of `--select significance`: keep a parameter if
    /// a tolerance-sized error of it moves the residuals by k σ.
    #[arg(long, default_value_t = CalibrateSettings::default().significance)]
    pub(crate) significance: f64,
    /// Known noise of one measured coordinate (mm); default: estimated.
    #[arg(long)]
    pub(crate) sigma_mm: Option<f64>,
    /// Cross-validation folds (`--select cv`).
    #[arg(long, default_value_t = CalibrateSettings::default().folds)]
    pub(crate) folds: usize,
    /// Codes among which `--select cv` chooses, comma-separated (default:
    /// --groups, which may itself be such a list with --select cv).
    #[arg(long)]
    pub(crate) cv_groups: Option<String>,
    /// Approach-direction (lost-motion) terms `q += h·d`, `d` the sign of the
    /// joint's last move (from the rows' order, or `dir_<joint>` columns):
    /// auto (joints chosen by a t test on the identification data), off,
    /// all, or joint names joined by commas.
    #[arg(long, default_value_t = CalibrateSettings::default().approach)]
    pub(crate) approach: String,
    /// Measured points to use, 1-based, comma-separated (e.g. `1,3`);
    /// default: every point of the file.
    #[arg(long)]
    pub(crate) points: Option<String>,
    /// Gross errors: report, reject or off.
    #[arg(long, default_value_t = CalibrateSettings::default().outliers)]
    pub(crate) outliers: String,
    /// Studentized-residual threshold of the outlier analysis.
    #[arg(long, default_value_t = CalibrateSettings::default().outlier_threshold)]
    pub(crate) outlier_threshold: f64,
    /// Accept joint values outside the description's limits.
    #[arg(long)]
    pub(crate) allow_outside_limits: bool,
    /// Largest plausible angular correction (deg): significance δ and warnings.
    #[arg(long, default_value_t = CalibrateSettings::default().plausible_deg)]
    pub(crate) plausible_deg: f64,
    /// Largest plausible length correction (mm): significance δ and warnings.
    #[arg(long, default_value_t = CalibrateSettings::default().plausible_mm)]
    pub(crate) plausible_mm: f64,
    /// Output directory.
    #[arg(long)]
    pub(crate) out: PathBuf,
}

impl CalibrateArgs {
    /// The settings as given, checked by the library.
    fn settings(&self) -> CalibrateSettings {
        CalibrateSettings {
            groups: self.groups.clone(),
            auto_groups: self.auto_groups.clone(),
            select: self.select.clone(),
            significance: self.significance,
            sigma_mm: self.sigma_mm,
            folds: self.folds,
            cv_groups: self.cv_groups.clone(),
            approach: self.approach.clone(),
            outliers: self.outliers.clone(),
            outlier_threshold: self.outlier_threshold,
            plausible_deg: self.plausible_deg,
            plausible_mm: self.plausible_mm,
            rank_tolerance: self.rank_tolerance,
            length_unit: self.length_unit.clone(),
            angle_unit: self.angle_unit.clone(),
            urdf_root: self.urdf_root.clone(),
            allow_outside_limits: self.allow_outside_limits,
            points: self.points.clone(),
            shared_points: self.shared_points,
            per_session: self.per_session.clone(),
            split_at: self.split_at,
            naming: Naming::Flags,
        }
    }
}

/// `bench calibrate`: flags → settings → [`api::calibrate_files()`] → the
/// summary on stdout, the warnings on stderr.
pub(crate) fn run_calibrate(a: &CalibrateArgs) -> Result<()> {
    let files = CalibrationFiles {
        robot: &a.robot.robot,
        root: a.robot.root.as_deref(),
        tip: a.robot.tip.as_deref(),
        data: &a.data,
        verify: a.verify.as_deref(),
    };
    match api::calibrate_files(&files, &a.settings(), &a.out) {
        Ok(Calibrated::One(cal)) => print_calibration(&cal.report)?,
        Ok(Calibrated::Sessions(s)) => print_sessions(&s),
        Err(e) => {
            if matches!(e.innermost(), calbench::Error::Refused(_)) {
                eprintln!(
                    "calibration failed: wrote {} (report.json marked failed, report.md; no calibrated description)",
                    a.out.display()
                );
            }
            return Err(e.into());
        }
    }
    out!("wrote {}", a.out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        a: CalibrateArgs,
    }

    /// `bench calibrate`'s flags left out are the library's defaults
    /// (what `--help` shows and the Python keywords read).
    #[test]
    fn the_flags_defaults_are_the_settings_defaults() {
        let cli = Cli::parse_from(["calibrate", "--robot", "r", "--data", "d", "--out", "o"]);
        assert_eq!(cli.a.settings(), CalibrateSettings::default());
    }
}
